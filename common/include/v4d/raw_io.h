// Raw voxels + a JSON sidecar, for data that is not NIfTI.
//
// The sidecar NAME.json describes the voxels in NAME.raw (or the file its "data" field names,
// relative to the sidecar): every step, x fastest, then y, z, t; little-endian. Example:
//   {"format": "v4d-raw", "version": 1, "data": "scan.raw",
//    "dims": [128, 96, 24], "steps": 2, "voxel_type": "i16", "byte_order": "little",
//    "spacing": [2, 2, 2.2], "spatial_unit": "mm", "time_step": 2, "time_unit": "s",
//    "voxel_to_world": [[2,0,0,0],[0,2,0,0],[0,0,2.2,0],[0,0,0,1]], "metadata": {}}
// Required: format, dims, steps, voxel_type. Everything else has the VolumeInfo default.
#ifndef V4D_RAW_IO_H_
#define V4D_RAW_IO_H_

#include <filesystem>
#include <memory>

#include "v4d/status.h"
#include "v4d/volume_sequence.h"

namespace v4d {

// Opens NAME.json (the sidecar) and its raw voxel file for streaming reads.
Result<std::unique_ptr<VolumeSequence>> open_raw(const std::filesystem::path& sidecar_path,
                                                 const ReadOptions& options = {});

// Writes NAME.raw beside `sidecar_path` (NAME.json), then the sidecar, each atomically.
Status write_raw(VolumeSequence& sequence, const std::filesystem::path& sidecar_path);

}  // namespace v4d

#endif  // V4D_RAW_IO_H_

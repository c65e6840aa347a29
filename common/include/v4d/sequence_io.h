// Opens and writes sequences by file name: NIfTI (.nii, .nii.gz, .hdr) or raw + JSON (.json).
#ifndef V4D_SEQUENCE_IO_H_
#define V4D_SEQUENCE_IO_H_

#include <filesystem>
#include <memory>

#include "v4d/status.h"
#include "v4d/volume_sequence.h"

namespace v4d {

enum class SequenceFileFormat { kNifti, kRawJson };

// By extension: .nii, .nii.gz, .hdr, .img → NIfTI; .json → raw + sidecar. Anything else is
// kInvalidArgument.
Result<SequenceFileFormat> sequence_file_format(const std::filesystem::path& path);

Result<std::unique_ptr<VolumeSequence>> open_sequence(const std::filesystem::path& path,
                                                      const ReadOptions& options = {});
Status write_sequence(VolumeSequence& sequence, const std::filesystem::path& path);

}  // namespace v4d

#endif  // V4D_SEQUENCE_IO_H_

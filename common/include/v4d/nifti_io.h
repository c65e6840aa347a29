// NIfTI-1 and NIfTI-2 (.nii, .nii.gz, .hdr/.img), 3D and 4D, through libnifti2.
//
// Reading streams one volume at a time. The header is parsed by libnifti; v4d validates what it
// reports (dims, datatype, sizes) before allocating anything. Supported datatypes: UINT8, INT16,
// UINT16, FLOAT32; others are kUnsupported. Byte order is converted to native on read.
//
// Header fields with no place in VolumeInfo (qform parameters, intent, descrip, slice timing ...)
// travel in VolumeInfo::metadata under "nifti." keys, so a sequence read from NIfTI and written
// back reproduces the header geometry and the voxels bit-exactly.
#ifndef V4D_NIFTI_IO_H_
#define V4D_NIFTI_IO_H_

#include <filesystem>
#include <memory>

#include "v4d/status.h"
#include "v4d/volume_sequence.h"

namespace v4d {

// Opens a NIfTI file for streaming reads of its time steps.
Result<std::unique_ptr<VolumeSequence>> open_nifti(const std::filesystem::path& path,
                                                   const ReadOptions& options = {});

struct NiftiWriteOptions {
  // 1 or 2; 0 = the version recorded in metadata ("nifti.version"), else 1, or 2 when a dim
  // exceeds NIfTI-1's 32767.
  int version = 0;
};

// Writes `sequence` to `path` (.nii or .nii.gz, gzip chosen by the extension), atomically,
// reading one step at a time. Little-endian.
Status write_nifti(VolumeSequence& sequence, const std::filesystem::path& path,
                   const NiftiWriteOptions& options = {});

}  // namespace v4d

#endif  // V4D_NIFTI_IO_H_

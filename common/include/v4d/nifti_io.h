// NIfTI-1 and NIfTI-2 (.nii, .nii.gz, .hdr/.img), 3D and 4D, through libnifti2.
//
// Reading streams one volume at a time. The header is parsed by libnifti; v4d validates what it
// reports (dims, datatype, sizes) before allocating anything. Supported datatypes: UINT8, INT16,
// UINT16, FLOAT32; others are kUnsupported. Byte order is converted to native on read.
//
// Header fields with no place in VolumeInfo (qform parameters, intent, descrip, slice timing ...)
// travel in VolumeInfo::metadata under "nifti." keys, so a sequence read from NIfTI and written
// back reproduces the header geometry and the voxels bit-exactly. They are read from the header
// as stored, not as libnifti interprets it: the qform parameters even when qform_code is 0, and
// the fixed-size strings (descrip, aux_file, intent_name; NIfTI-1's data_type, db_name) byte for
// byte: as "nifti.NAME" text when printable ASCII up to a NUL with only NULs after it, otherwise
// as "nifti.NAME.hex" (lowercase hex of the bytes up to the last non-NUL one).
//
// Refused, with the reason named: CIFTI-2 files (intent codes 3000..3099), datatypes other than
// the four above (the message names the type), dims 5..7 above 1, a .hdr whose .img is missing.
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
// reading one step at a time. Little-endian. "-" is standard output, as an uncompressed .nii
// stream (v4d/atomic_file.h says how devices, FIFOs and links are written).
Status write_nifti(VolumeSequence& sequence, const std::filesystem::path& path,
                   const NiftiWriteOptions& options = {});

}  // namespace v4d

#endif  // V4D_NIFTI_IO_H_

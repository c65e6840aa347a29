#include "v4d/sequence_io.h"

#include <string>

#include "v4d/nifti_io.h"
#include "v4d/raw_io.h"

namespace v4d {
Result<SequenceFileFormat> sequence_file_format(const std::filesystem::path& path) {
  const std::string name = path.filename().string();
  for (const char* ext : {".nii", ".nii.gz", ".hdr", ".img", ".hdr.gz", ".img.gz"}) {
    if (name.ends_with(ext)) return SequenceFileFormat::kNifti;
  }
  if (name.ends_with(".json")) return SequenceFileFormat::kRawJson;
  return Status(ErrorCode::kInvalidArgument,
                "cannot tell the format of '" + path.string() +
                    "': use .nii, .nii.gz (NIfTI) or .json (raw voxels + sidecar)");
}

Result<std::unique_ptr<VolumeSequence>> open_sequence(const std::filesystem::path& path,
                                                      const ReadOptions& options) {
  V4D_ASSIGN_OR_RETURN(SequenceFileFormat format, sequence_file_format(path));
  return format == SequenceFileFormat::kNifti ? open_nifti(path, options) : open_raw(path, options);
}

Status write_sequence(VolumeSequence& sequence, const std::filesystem::path& path) {
  V4D_ASSIGN_OR_RETURN(SequenceFileFormat format, sequence_file_format(path));
  return format == SequenceFileFormat::kNifti ? write_nifti(sequence, path)
                                              : write_raw(sequence, path);
}

}  // namespace v4d

// Opening the input of a tool command: a NIfTI or raw + JSON file, an MVD or DLLO file, or a built-in
// phantom by name ("vessels", "heart", "abdomen", optionally sized with "--size X,Y,Z,T").
#ifndef V4D_TOOLS_SEQUENCE_INPUT_H_
#define V4D_TOOLS_SEQUENCE_INPUT_H_

#include <memory>
#include <optional>
#include <string>

#include "v4d/status.h"
#include "v4d/volume_sequence.h"

namespace v4d::cli {

bool is_mvd_path(const std::string& path);
bool is_dllo_path(const std::string& path);

// An .mvd or .dllo file as a sequence (a path ending otherwise is taken as DLLO). strict: a damaged
// footer or GOV index is an error instead of a scan for the GOVs.
Result<std::unique_ptr<VolumeSequence>> open_coded(const std::string& path, uint64_t max_volume_bytes = 0,
                                                   bool strict = false);

// `size` is the --size value for phantoms (X,Y,Z,T), if given.
Result<std::unique_ptr<VolumeSequence>> open_input(const std::string& input,
                                                   const std::optional<std::string>& size = std::nullopt,
                                                   const ReadOptions& options = {});

}  // namespace v4d::cli

#endif  // V4D_TOOLS_SEQUENCE_INPUT_H_

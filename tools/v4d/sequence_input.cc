#include "sequence_input.h"

#include <filesystem>

#include "args.h"
#include "dllo/reader.h"
#include "mvd/reader.h"
#include "v4d/phantom.h"
#include "v4d/sequence_io.h"

namespace v4d::cli {

bool is_mvd_path(const std::string& path) {
  return path.size() > 4 && path.ends_with(".mvd");
}

bool is_dllo_path(const std::string& path) {
  return path.size() > 5 && path.ends_with(".dllo");
}

Result<std::unique_ptr<VolumeSequence>> open_coded(const std::string& path, uint64_t max_volume_bytes, bool strict) {
  if (is_mvd_path(path)) {
    mvd::ReaderOptions options;
    options.max_volume_bytes = max_volume_bytes;
    options.strict = strict;
    return mvd::open_sequence(path, options);
  }
  dllo::ReaderOptions options;
  options.max_volume_bytes = max_volume_bytes;
  options.strict = strict;
  return dllo::open_sequence(path, options);
}

Result<std::unique_ptr<VolumeSequence>> open_input(const std::string& input,
                                                   const std::optional<std::string>& size,
                                                   const ReadOptions& options) {
  if (is_mvd_path(input) || is_dllo_path(input)) return open_coded(input, options.max_volume_bytes);
  std::error_code ec;
  if (!std::filesystem::exists(input, ec)) {
    if (auto kind = parse_phantom_kind(input); kind.ok()) {
      PhantomOptions p;
      p.kind = *kind;
      if (size) {
        V4D_ASSIGN_OR_RETURN(auto list, parse_uint_list(*size, "--size"));
        V4D_RETURN_ERROR_IF(list.size() != 4, ErrorCode::kInvalidArgument, "--size takes X,Y,Z,T");
        p.dims = Dims{list[0], list[1], list[2]};
        p.steps = list[3];
      }
      return make_phantom(p);
    }
  }
  return open_sequence(input, options);
}

}  // namespace v4d::cli

// The encoder driver: reads the input one GOV at a time, encodes each GOV (enc_gov.cc) and
// writes header, GOVs, index and footer in file order, so a file cut short keeps every
// complete GOV.
#include <cmath>
#include <cstring>
#include <string>

#include "enc_gov.h"
#include "format.h"
#include "mvd/encoder.h"
#include "v4d/output_sink.h"

namespace mvd {

using v4d::ErrorCode;
using v4d::Status;

namespace {

Status validate(const EncoderOptions& o) {
  V4D_RETURN_ERROR_IF(static_cast<uint8_t>(o.mode) > 2, ErrorCode::kInvalidArgument, "unknown error mode");
  V4D_RETURN_ERROR_IF(!std::isfinite(o.error_bound) || o.error_bound < 0, ErrorCode::kInvalidArgument,
                      "the error bound must be finite and ≥ 0");
  for (uint32_t e : {o.block.x, o.block.y, o.block.z}) {
    V4D_RETURN_ERROR_IF(e < 1 || e > format::kMaxBlockEdge, ErrorCode::kInvalidArgument,
                        "block edges must be 1..1024");
  }
  V4D_RETURN_ERROR_IF(o.gov_length < 1, ErrorCode::kInvalidArgument, "GOV length must be at least 1");
  V4D_RETURN_ERROR_IF(!(o.quantizer_share <= 1) || std::isnan(o.quantizer_share), ErrorCode::kInvalidArgument,
                      "quantizer share must be in 0..1 (or < 0 for automatic)");
  V4D_RETURN_ERROR_IF(o.deflate_level < 1 || o.deflate_level > 9, ErrorCode::kInvalidArgument,
                      "deflate level must be 1..9");
  const v4d::EntropyOptions& e = o.payload_entropy;
  const bool zstd = e.coder == v4d::EntropyCoder::kZstd;
  V4D_RETURN_ERROR_IF(e.level != -1 && (e.level < (zstd ? 1 : 0) || e.level > (zstd ? 19 : 9)),
                      ErrorCode::kInvalidArgument, "payload entropy level must be 1..19 for zstd, 0..9 for deflate");
  return v4d::ok_status();
}

Status encode_into(v4d::VolumeSequence& input, const EncoderOptions& options, EncodeStats* stats,
                   const v4d::OutputSink& sink) {
  V4D_RETURN_IF_ERROR(validate(options));
  const v4d::VolumeInfo& info = input.info();
  V4D_RETURN_IF_ERROR(info.validate());
  const uint32_t steps = input.step_count();
  V4D_RETURN_ERROR_IF(steps == 0, ErrorCode::kInvalidArgument, "cannot encode an empty sequence");
  if (options.mode == ErrorMode::kNed) V4D_RETURN_IF_ERROR(v4d::check_ned_voxel_type(info.type));
  EncoderOptions effective = options;
  if (options.mode == ErrorMode::kLossless) effective.error_bound = 0;
  v4d::ThreadPool& pool = options.pool ? *options.pool : v4d::default_thread_pool();

  format::FileHeader header;
  header.info = info;
  header.step_count = steps;
  header.error_mode = effective.mode;
  header.error_bound = effective.error_bound;
  header.block = effective.block;
  header.gov_length = std::min(effective.gov_length, steps);
  header.version_minor = format::minor_version_for(options.payload_entropy.coder, effective.mode, info.type);
  v4d::gov::Writer out(format::kMagics, sink);
  V4D_RETURN_IF_ERROR(out.write_file_header(format::write_file_header(header)));

  EncodeStats local;
  const format::BlockGrid grid(info.dims, effective.block);
  enc::GovBlocks gov(grid, info.type);
  gov.reserve(header.gov_length);
  v4d::Volume step;
  for (uint32_t first = 0; first < steps; first += header.gov_length) {
    const uint32_t count = std::min(header.gov_length, steps - first);
    gov.clear();
    for (uint32_t t = first; t < first + count; ++t) {
      V4D_RETURN_IF_ERROR(input.read_step(t, step));
      V4D_RETURN_ERROR_IF(step.dims() != info.dims || step.type() != info.type, ErrorCode::kInvalidArgument,
                          "step " + std::to_string(t) + " does not match the sequence geometry");
      gov.add_step(step, pool);
      if (options.progress) options.progress(t + 1, steps);
    }
    // The input volume is not needed while the GOV is encoded: give its memory back.
    step = v4d::Volume();
    V4D_ASSIGN_OR_RETURN(enc::GovResult r, enc::encode_gov(gov, first, effective, pool, out));
    local.empty_blocks += r.empty_blocks;
    local.homogeneous_keyblocks += r.homogeneous;
    local.voxel_keyblocks += r.voxel_keyblocks;
    local.max_abs_error = std::max(local.max_abs_error, r.max_abs_error);
    local.max_ned = std::max(local.max_ned, r.max_ned);
  }
  V4D_RETURN_IF_ERROR(out.finish());
  local.govs = out.gov_count();
  local.blocks = grid.block_count() * steps;
  local.input_bytes = info.volume_bytes() * steps;
  local.output_bytes = out.size();
  if (stats) *stats = local;
  return v4d::ok_status();
}

}  // namespace

Status encode(v4d::VolumeSequence& input, const std::filesystem::path& path, const EncoderOptions& options,
              EncodeStats* stats) {
  return v4d::produce_file(path, [&](const v4d::OutputSink& sink) { return encode_into(input, options, stats, sink); });
}

v4d::Result<std::vector<uint8_t>> encode_to_memory(v4d::VolumeSequence& input, const EncoderOptions& options,
                                                   EncodeStats* stats) {
  return v4d::produce_in_memory([&](const v4d::OutputSink& sink) { return encode_into(input, options, stats, sink); });
}

}  // namespace mvd

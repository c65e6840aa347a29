#include "dllo/encoder.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "dllo/forest.h"
#include "dllo/llo.h"
#include "dllo/working_tree.h"
#include "format.h"
#include "v4d/output_sink.h"
#include "v4d/gov_container.h"
#include "v4d/metrics.h"

namespace dllo {

using v4d::ErrorCode;
using v4d::Status;

namespace {

uint8_t default_root_level(v4d::Dims dims, uint8_t min_leaf_level) {
  const uint32_t largest = std::max({dims.x, dims.y, dims.z});
  uint8_t level = 0;
  while (level < 10 && (uint32_t{1} << level) < largest) ++level;
  return std::max(level, min_leaf_level);
}

// One octant record before serialization, with its coded payload.
// The informative mean and variance as f32: an f64 leaf's beyond float's range become ±inf
// (a plain cast out of range is undefined behaviour).
float informative_f32(double v) {
  if (std::fabs(v) > std::numeric_limits<float>::max()) return std::copysign(std::numeric_limits<float>::infinity(), v);
  return static_cast<float>(v);
}

struct Coded {
  format::OctantRecord record;
  std::vector<uint8_t> payload;
};

// The max-abs bound a voxel leaf of `voxels` voxels is coded within: the file's max-abs bound, or
// under NED the largest that keeps the leaf's NED within it (|e| ≤ q gives NED ≤ q / sqrt(n)).
struct VoxelBound {
  double max_abs = 0, ned = 0;
  v4d::VoxelType type = v4d::VoxelType::kU8;
  double for_leaf(uint64_t voxels) const {
    if (ned <= 0) return max_abs;
    const double q = ned * std::sqrt(static_cast<double>(voxels)) * (1 - 1e-9);
    return v4d::is_integer_voxel_type(type) ? std::floor(q) : q;
  }
};

// Codes the voxels of the voxel leaves among `leaves` (in parallel) and replaces them by what a
// decoder will get back, so that the working tree holds decoded voxels.
Status code_voxels(std::vector<Leaf*>& leaves, v4d::VoxelType type, const Forest& forest, const VoxelBound& bound,
                   const v4d::EntropyOptions& entropy, v4d::ThreadPool& pool, std::vector<Coded>& out) {
  out.assign(leaves.size(), {});
  std::vector<Status> status(leaves.size());
  pool.parallel_for(leaves.size(), [&](size_t i) {
    Leaf& leaf = *leaves[i];
    Coded& c = out[i];
    c.record.key = leaf.key;
    if (leaf.kind == LeafKind::kHomogeneous) {
      c.record.kind = format::RecordKind::kHomogeneous;
      c.record.value = leaf.value;
      c.record.mean = informative_f32(leaf.mean);
      c.record.variance = informative_f32(leaf.variance);
      return;
    }
    const Box box = forest.box(leaf.key);
    auto coded = v4d::encode_block_auto(type, box.extent, leaf.voxels, bound.for_leaf(box.voxel_count()), entropy);
    if (!coded.ok()) {
      status[i] = coded.status();
      return;
    }
    c.record.kind = format::RecordKind::kVoxels;
    c.record.coding = coded->coding;
    c.payload = std::move(coded->block.payload);
    leaf.voxels = std::move(coded->block.reconstruction);
  });
  for (const Status& s : status) V4D_RETURN_IF_ERROR(s);
  return v4d::ok_status();
}

std::vector<uint8_t> serialize(std::vector<Coded>& records, v4d::VoxelType type) {
  v4d::ByteWriter w;
  uint32_t previous_root = 0;
  for (Coded& c : records) {
    c.record.payload = c.payload;
    format::write_octant_record(w, c.record, previous_root, type);
    previous_root = c.record.key.root;
  }
  return w.take();
}

Status encode_into(v4d::VolumeSequence& input, const EncoderOptions& o, EncodeStats* stats,
                   const v4d::OutputSink& sink) {
  const v4d::VolumeInfo& info = input.info();
  V4D_RETURN_IF_ERROR(info.validate());
  const uint32_t steps = input.step_count();
  V4D_RETURN_ERROR_IF(steps == 0, ErrorCode::kInvalidArgument, "the sequence has no steps");
  V4D_RETURN_ERROR_IF(o.mode != ErrorMode::kLossless && (!std::isfinite(o.error_bound) || o.error_bound < 0),
                      ErrorCode::kInvalidArgument, "the error bound must be finite and ≥ 0");
  V4D_RETURN_ERROR_IF(o.gov_length < 1, ErrorCode::kInvalidArgument, "gov_length must be ≥ 1");
  if (o.mode == ErrorMode::kNed) V4D_RETURN_IF_ERROR(v4d::check_ned_voxel_type(info.type));
  V4D_RETURN_ERROR_IF(!v4d::is_voxel_value(o.background, info.type), ErrorCode::kInvalidArgument,
                      "the background must be a value of the voxel type");
  double bound = o.mode == ErrorMode::kMaxAbs ? o.error_bound : 0;
  if (v4d::is_integer_voxel_type(info.type)) bound = std::floor(bound);
  const double ned = o.mode == ErrorMode::kNed ? o.error_bound : 0;
  const VoxelBound voxel_bound{bound, ned, info.type};
  const uint8_t root_level = o.root_level ? o.root_level : default_root_level(info.dims, o.min_leaf_level);
  V4D_ASSIGN_OR_RETURN(Forest forest, Forest::make(info.dims, root_level, o.min_leaf_level));
  v4d::ThreadPool& pool = o.pool ? *o.pool : v4d::default_thread_pool();

  format::FileHeader header;
  header.info = info;
  header.step_count = steps;
  header.error_mode = o.mode;
  header.root_level = root_level;
  header.min_leaf_level = o.min_leaf_level;
  header.gov_length = std::min(o.gov_length, steps);
  header.background = o.background;
  header.error_bound = o.mode == ErrorMode::kNed ? ned : bound;
  header.variance_threshold = o.variance_threshold;
  v4d::gov::Writer out(format::kMagics, sink);
  V4D_RETURN_IF_ERROR(out.write_file_header(format::write_file_header(header)));

  BuildOptions build;
  build.max_error = bound;
  build.ned = ned;
  build.variance_threshold = o.variance_threshold;
  build.background = o.background;
  EncodeStats local;
  v4d::Volume next, decoded;
  WorkingTree state(forest, info.type, o.background);
  v4d::ErrorAccumulator error;
  for (uint32_t first = 0; first < steps; first += header.gov_length) {
    const uint32_t count = std::min(header.gov_length, steps - first);
    V4D_RETURN_IF_ERROR(out.begin_gov(first));
    uint32_t gov_octants = 0;
    for (uint32_t t = first; t < first + count; ++t) {
      V4D_RETURN_IF_ERROR(input.read_step(t, next));
      V4D_RETURN_ERROR_IF(next.dims() != info.dims || next.type() != info.type, ErrorCode::kInvalidArgument,
                          "step " + std::to_string(t) + " does not match the sequence geometry");
      V4D_ASSIGN_OR_RETURN(std::vector<Leaf> llo, build_llo(next, forest, build, &pool));
      std::vector<Box> leaf_boxes;  // NED mode: the octants whose NED the stats report
      if (ned > 0) {
        for (const Leaf& l : llo) leaf_boxes.push_back(forest.box(l.key));
      }
      std::vector<Coded> coded;
      format::StepRecordHeader record;
      record.step = t;
      if (t == first) {
        // Key frame: the whole LLO.
        std::vector<Leaf*> all;
        for (Leaf& l : llo) all.push_back(&l);
        V4D_RETURN_IF_ERROR(code_voxels(all, info.type, forest, voxel_bound, o.payload_entropy, pool, coded));
        record.kind = StepKind::kKeyFrame;
        V4D_RETURN_IF_ERROR(state.reset(std::move(llo)));
        V4D_RETURN_IF_ERROR(state.reconstruct(decoded));
      } else {
        V4D_ASSIGN_OR_RETURN(std::vector<Change> changes, diff_llo(llo, next, bound, state, decoded, ned));
        std::vector<Leaf*> leaves;
        for (Change& c : changes) {
          if (!c.pseudo_empty) leaves.push_back(&c.leaf);
        }
        std::vector<Coded> coded_leaves;
        V4D_RETURN_IF_ERROR(code_voxels(leaves, info.type, forest, voxel_bound, o.payload_entropy, pool, coded_leaves));
        size_t next_leaf = 0;
        for (Change& c : changes) {
          if (c.pseudo_empty) {
            Coded e;
            e.record.key = c.key;
            e.record.kind = format::RecordKind::kPseudoEmpty;
            coded.push_back(std::move(e));
            ++local.pseudo_empty;
            continue;
          }
          coded.push_back(std::move(coded_leaves[next_leaf++]));
          if (c.leaf.kind == LeafKind::kVoxels && (bound > 0 || ned > 0)) {
            // diff_llo applied the input's voxels: the decoder gets the coded ones.
            V4D_RETURN_IF_ERROR(state.apply(c));
            paint_leaf(forest, c.leaf, decoded);
          }
        }
        record.kind = StepKind::kDelta;
      }
      std::vector<uint8_t> body = serialize(coded, info.type);
      record.record_count = static_cast<uint32_t>(coded.size());
      if (body.size() >= next.byte_size()) {
        // Octant records larger than the raw volume (noise, lossless): a dense step instead.
        body.assign(next.bytes().begin(), next.bytes().end());
        record.kind = StepKind::kDense;
        record.record_count = 0;
        V4D_RETURN_IF_ERROR(state.reset(dense_llo(next, forest)));
        decoded = next;
        ++local.dense_steps;
      } else {
        (record.kind == StepKind::kKeyFrame ? local.key_frame_octants : local.delta_octants) += coded.size();
      }
      gov_octants += record.record_count;
      V4D_RETURN_IF_ERROR(out.append(format::write_step_record_header(record, body)));
      V4D_RETURN_IF_ERROR(out.append(body));
      V4D_RETURN_IF_ERROR(error.add(next, decoded));
      for (const Box& b : leaf_boxes) local.max_ned = std::max(local.max_ned, box_ned(decoded, next, b));
      if (o.progress) o.progress(t + 1, steps);
    }
    V4D_RETURN_IF_ERROR(out.end_gov(count, gov_octants));
  }
  V4D_RETURN_IF_ERROR(out.finish());
  local.govs = out.gov_count();
  local.input_bytes = info.volume_bytes() * steps;
  local.output_bytes = out.size();
  local.max_abs_error = error.stats().max_abs_error;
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

}  // namespace dllo

#include "conformance/features.h"

#include <cstring>
#include <vector>

#include "v4d/byte_io.h"
#include "v4d/deflate.h"
#include "v4d/volume.h"

namespace conformance {
namespace {

using Features = std::set<std::string>;

const char* mode_name(uint8_t mode) {
  switch (mode) {
    case 0: return "lossless";
    case 1: return "max-abs";
    case 2: return "ned";
  }
  return "invalid";
}

uint32_t ceil_div(uint32_t a, uint32_t b) { return (a + b - 1) / b; }

// The fields both headers share (spacing .. metadata), from `r` at their start.
void scan_volume_info(v4d::ByteReader& r, Features& f) {
  r.skip(24 + 2 + 6, "spacing, units");
  bool oblique = false;
  for (int i = 0; i < 16; ++i) {
    const double v = r.f64("voxel_to_world");
    const int row = i / 4, col = i % 4;
    if (row < 3 && col < 3 && row != col && v != 0) oblique = true;
  }
  if (oblique) f.insert("affine:oblique");
  r.skip(16, "time_step, time_offset");
  if (r.f64("scale_slope") != 0) f.insert("scaling");
  r.skip(8, "scale_intercept");
  if (r.u32("metadata_count") > 0) f.insert("metadata");
}

// FileHeader bytes 0..33, which both formats share.
struct HeaderStart {
  uint16_t minor;
  uint32_t header_size;
  v4d::Dims dims;
  uint8_t type, mode;
};
HeaderStart read_header_start(v4d::ByteReader& h) {
  HeaderStart s{};
  h.skip(10, "magic, version_major");
  s.minor = h.u16("version_minor");
  s.header_size = h.u32("header_size");
  s.dims = {h.u32("dims_x"), h.u32("dims_y"), h.u32("dims_z")};
  h.skip(4, "step_count");
  s.type = h.u8("voxel_type");
  s.mode = h.u8("error_mode");
  return s;
}

void scan_common(const v4d::Dims& dims, uint8_t type, uint8_t mode, uint32_t govs, bool partial_last,
                 uint16_t minor, Features& f) {
  f.insert(std::string("voxel-type:") + v4d::voxel_type_name(static_cast<v4d::VoxelType>(type)));
  f.insert(std::string("mode:") + mode_name(mode));
  f.insert(govs > 1 ? "govs:several" : "govs:one");
  if (partial_last) f.insert("gov:partial-last");
  f.insert("version-minor:" + std::to_string(minor));
  if (dims.x != dims.y || dims.y != dims.z) f.insert("dims:anisotropic");
}

v4d::Result<Features> scan_mvd(std::span<const uint8_t> file) {
  Features f;
  v4d::ByteReader h(file);
  const auto [minor, header_size, dims, type, mode] = read_header_start(h);
  const v4d::Dims block{h.u16("block_x"), h.u16("block_y"), h.u16("block_z")};
  const uint32_t gov_length = h.u32("gov_length");
  h.skip(12, "reserved0, error_bound");
  scan_volume_info(h, f);
  if (!h.ok()) return h.status();
  if (block.x != block.y || block.y != block.z) f.insert("blocks:non-cubic");
  if (dims.x % block.x || dims.y % block.y || dims.z % block.z) f.insert("blocks:partial-edge");
  const uint64_t nb = uint64_t{ceil_div(dims.x, block.x)} * ceil_div(dims.y, block.y) * ceil_div(dims.z, block.z);

  v4d::ByteReader r(file.subspan(header_size), header_size);
  uint32_t govs = 0, last_gov_steps = 0;
  while (r.remaining() >= 48) {
    if (r.u32("gov_magic") != 0x564F474D) break;
    ++govs;
    r.skip(4, "gov_index");
    const uint32_t first = r.u32("first_step"), steps = r.u32("step_count");
    r.skip(32, "gov header");
    last_gov_steps = steps;
    std::vector<uint32_t> entries(nb), previous(nb);
    for (uint32_t s = 0; s < steps && r.ok(); ++s) {
      const uint32_t step = r.u32("step");
      const uint32_t new_kb = r.u32("new_keyblock_count");
      const uint8_t coding = r.u8("table_coding");
      r.skip(3, "reserved");
      const uint32_t table_size = r.u32("table_size");
      r.skip(12, "keyblocks_size, crc");
      f.insert("table-coding:" + std::to_string(coding));
      auto table = r.bytes(table_size, "table");
      if (!r.ok()) break;
      std::vector<uint8_t> raw(4 * nb);
      if (coding == 0) {
        std::memcpy(raw.data(), table.data(), std::min(raw.size(), table.size()));
      } else {
        V4D_RETURN_IF_ERROR(v4d::inflate_exact(table, raw));
      }
      for (uint64_t b = 0; b < nb; ++b) {
        uint32_t e;
        std::memcpy(&e, raw.data() + 4 * b, 4);
        entries[b] = coding == 2 ? e + previous[b] : e;
        if (entries[b] == 0xFFFFFFFF) f.insert("keyblock:empty");
      }
      previous = entries;
      for (uint32_t k = 0; k < new_kb && r.ok(); ++k) {
        const uint8_t kind = r.u8("kind"), kb_coding = r.u8("coding");
        r.skip(10, "reserved, shape");
        const uint32_t lvn = r.u32("last_volume_number");
        if (lvn > step) f.insert("keyblock:reused");
        if (lvn < first + steps - 1) f.insert("lvn:release-mid-gov");
        if (kind == 1) {
          f.insert("keyblock:homogeneous");
          r.skip(8, "value");
        } else {
          f.insert("keyblock:voxels");
          f.insert("coding:" + std::to_string(kb_coding));
          r.skip(r.u64("payload_size"), "payload");
        }
      }
    }
  }
  if (!r.ok()) return r.status();
  scan_common(dims, type, mode, govs, last_gov_steps < gov_length, minor, f);
  return f;
}

v4d::Result<Features> scan_dllo(std::span<const uint8_t> file) {
  Features f;
  v4d::ByteReader h(file);
  const auto [minor, header_size, dims, type, mode] = read_header_start(h);
  const uint8_t n = h.u8("root_level"), l = h.u8("min_leaf_level");
  const uint32_t gov_length = h.u32("gov_length");
  if (h.f64("background") != 0) f.insert("background:non-zero");
  h.skip(16, "error_bound, variance_threshold");
  scan_volume_info(h, f);
  if (!h.ok()) return h.status();
  const uint32_t edge = 1u << n;
  if (ceil_div(dims.x, edge) * ceil_div(dims.y, edge) * ceil_div(dims.z, edge) > 1) f.insert("forest:several-roots");
  if (dims.x % edge || dims.y % edge || dims.z % edge) f.insert("forest:clipped-roots");
  f.insert("min-leaf-level:" + std::to_string(l));
  const size_t value_size = v4d::voxel_size(static_cast<v4d::VoxelType>(type));

  v4d::ByteReader r(file.subspan(header_size), header_size);
  uint32_t govs = 0, last_gov_steps = 0;
  while (r.remaining() >= 48) {
    if (r.u32("gov_magic") != 0x564F4744) break;
    ++govs;
    r.skip(8, "gov_index, first_step");
    const uint32_t steps = r.u32("step_count");
    r.skip(32, "gov header");
    last_gov_steps = steps;
    uint32_t key_records = 0;
    for (uint32_t s = 0; s < steps && r.ok(); ++s) {
      r.skip(4, "step");
      const uint8_t kind = r.u8("step_kind");
      r.skip(3, "reserved");
      const uint32_t records = r.u32("record_count");
      const uint64_t body_size = r.u64("body_size");
      r.skip(4, "record_crc32");
      if (kind == 0) key_records = records, f.insert("step:key-frame");
      if (kind == 2) f.insert("step:dense");
      if (kind == 1) {
        f.insert("step:delta");
        if (records == 0) f.insert("delta:unchanged");
        if (records < key_records) f.insert("delta:crop");
      }
      v4d::ByteReader body(r.bytes(body_size, "body"), r.offset());
      for (uint32_t i = 0; i < records && body.ok(); ++i) {
        body.varint("root_delta");
        const size_t before = body.position();
        const uint64_t code = body.varint("octant_key");
        f.insert("code-bytes:" + std::to_string(body.position() - before));
        int depth = 0;
        while (code >> (3 * (depth + 1))) ++depth;
        f.insert("code-depth:" + std::to_string(depth));
        const uint8_t okind = body.u8("octant_kind");
        if (okind == 0) f.insert("octant:pseudo-empty");
        if (okind == 1) {
          f.insert("octant:homogeneous");
          if (kind == 1) f.insert("delta:replace");
          body.skip(value_size + 8, "value, mean, variance");
        }
        if (okind == 2) {
          f.insert("octant:voxels");
          if (kind == 1) f.insert("delta:replace");
          f.insert("coding:" + std::to_string(body.u8("coding")));
          body.skip(body.varint("payload_size"), "payload");
        }
      }
      if (!body.ok()) return body.status();
    }
  }
  if (!r.ok()) return r.status();
  scan_common(dims, type, mode, govs, last_gov_steps < gov_length, minor, f);
  return f;
}

}  // namespace

v4d::Result<std::set<std::string>> scan_features(std::span<const uint8_t> file) {
  if (file.size() < 8) return v4d::Status(v4d::ErrorCode::kTruncated, "not an MVD or DLLO file");
  if (file[1] == 'M') return scan_mvd(file);
  if (file[1] == 'D') return scan_dllo(file);
  return v4d::Status(v4d::ErrorCode::kCorrupt, "not an MVD or DLLO file", 0, "magic");
}

}  // namespace conformance

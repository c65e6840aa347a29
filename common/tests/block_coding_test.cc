#include "v4d/block_coding.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "v4d/byte_io.h"
#include "v4d/metrics.h"
#include "v4d/zstd_frame.h"

namespace v4d {
namespace {

// A smooth field with noise, in the range of each type.
std::vector<uint8_t> sample_block(VoxelType type, Dims s, uint32_t seed) {
  Volume v(s, type);
  uint32_t h = seed * 2654435761u + 1;
  for (uint64_t i = 0; i < v.voxel_count(); ++i) {
    h = h * 1103515245u + 12345u;
    const double x = double(i % s.x), y = double((i / s.x) % s.y), z = double(i / (uint64_t{s.x} * s.y));
    const double smooth = 0.5 + 0.3 * std::sin(0.3 * x + 0.2 * y) * std::cos(0.25 * z);
    const double noise = ((h >> 8) % 1000) / 1000.0 * 0.04 - 0.02;
    const double f = std::clamp(smooth + noise, 0.0, 1.0);
    visit_voxel_type(type, [&](auto tag) {
      using T = decltype(tag);
      if constexpr (std::is_floating_point_v<T>) {
        v.voxels<T>()[i] = static_cast<T>(f * 100.0 - 20.0);
      } else if constexpr (std::is_same_v<T, int32_t>) {
        v.voxels<T>()[i] = static_cast<int32_t>(std::lround(f * 4e9 - 2e9));
      } else if constexpr (std::is_same_v<T, int16_t>) {
        v.voxels<T>()[i] = static_cast<int16_t>(std::lround(f * 60000.0 - 30000.0));
      } else {
        v.voxels<T>()[i] = static_cast<T>(std::lround(f * std::numeric_limits<T>::max()));
      }
    });
  }
  return {v.bytes().begin(), v.bytes().end()};
}

double max_abs_diff(VoxelType type, std::span<const uint8_t> a, std::span<const uint8_t> b) {
  return visit_voxel_type(type, [&](auto tag) {
    using T = decltype(tag);
    const size_t n = a.size() / sizeof(T);
    ErrorAccumulator acc;
    acc.add<T>({reinterpret_cast<const T*>(a.data()), n}, {reinterpret_cast<const T*>(b.data()), n});
    return acc.stats().max_abs_error;
  });
}

const auto& kTypes = kAllVoxelTypes;
const Dims kShapes[] = {{1, 1, 1}, {5, 3, 2}, {16, 16, 16}, {7, 1, 9}};

constexpr BlockCoding kAllCodings[] = {BlockCoding::kRaw,         BlockCoding::kPredictDeflate,
                                       BlockCoding::kQuantized,   BlockCoding::kPredictZstd,
                                       BlockCoding::kQuantizedZstd, BlockCoding::kPrequantizedZstd};

// Whether `coding` can encode voxels of `type` within `bound` (coding 5 is for integer voxels
// only; codings 2, 4 and 5 need a bound ≥ 1 for i32 and u32).
bool encodes(BlockCoding coding, VoxelType type, double bound = 2.0) {
  const bool quantized = coding == BlockCoding::kQuantized || coding == BlockCoding::kQuantizedZstd ||
                         coding == BlockCoding::kPrequantizedZstd;
  if (quantized && voxel_size(type) == 4 && is_integer_voxel_type(type) && bound < 1) return false;
  return coding != BlockCoding::kPrequantizedZstd || is_integer_voxel_type(type);
}

TEST(BlockCoding, given_lossless_codings_expect_bit_exact_round_trip) {
  for (VoxelType type : kTypes) {
    for (Dims s : kShapes) {
      const auto voxels = sample_block(type, s, 3);
      for (BlockCoding c : {BlockCoding::kRaw, BlockCoding::kPredictDeflate, BlockCoding::kPredictZstd}) {
        auto enc = encode_block(c, type, s, voxels);
        ASSERT_TRUE(enc.ok()) << enc.status().to_string();
        EXPECT_EQ(enc->reconstruction, voxels);
        std::vector<uint8_t> out(voxels.size());
        ASSERT_TRUE(decode_block(c, type, s, enc->payload, out).ok());
        EXPECT_EQ(out, voxels) << block_coding_name(c) << " " << voxel_type_name(type) << " " << to_string(s);
      }
    }
  }
}

TEST(BlockCoding, given_nan_and_infinity_expect_lossless_codings_keep_bits) {
  std::vector<float> f = {1.0f, std::nanf("7"), -INFINITY, 0.0f, -0.0f, 3.5f, INFINITY, 1e-40f};
  std::vector<uint8_t> bytes(f.size() * 4);
  std::memcpy(bytes.data(), f.data(), bytes.size());
  auto enc = encode_block(BlockCoding::kPredictDeflate, VoxelType::kF32, {2, 2, 2}, bytes);
  ASSERT_TRUE(enc.ok());
  std::vector<uint8_t> out(bytes.size());
  ASSERT_TRUE(decode_block(BlockCoding::kPredictDeflate, VoxelType::kF32, {2, 2, 2}, enc->payload, out).ok());
  EXPECT_EQ(out, bytes);
  EXPECT_EQ(encode_block(BlockCoding::kQuantized, VoxelType::kF32, {2, 2, 2}, bytes, 0.1).status().code(),
            ErrorCode::kInvalidArgument);
}

TEST(BlockCoding, given_smooth_data_expect_prediction_to_beat_raw) {
  const Dims s{16, 16, 16};
  Volume ramp(s, VoxelType::kU16);  // a linear ramp: Lorenzo predicts it exactly
  for (uint32_t z = 0; z < s.z; ++z)
    for (uint32_t y = 0; y < s.y; ++y)
      for (uint32_t x = 0; x < s.x; ++x) ramp.voxels<uint16_t>()[ramp.index(x, y, z)] = 1000 + 7 * x + 3 * y + 11 * z;
  auto enc = encode_block(BlockCoding::kPredictDeflate, VoxelType::kU16, s, ramp.bytes());
  ASSERT_TRUE(enc.ok());
  EXPECT_LT(enc->payload.size(), ramp.byte_size() / 20);
  const auto noisy = sample_block(VoxelType::kU16, s, 1);
  EXPECT_LT(encode_block(BlockCoding::kPredictDeflate, VoxelType::kU16, s, noisy)->payload.size(),
            noisy.size());
}

TEST(BlockCoding, given_quantized_expect_every_voxel_within_the_bound) {
  for (VoxelType type : kTypes) {
    for (Dims s : kShapes) {
      for (double bound : {0.0, 0.5, 1.0, 3.0, 40.0, 1000.0}) {
       for (BlockCoding c : {BlockCoding::kQuantized, BlockCoding::kQuantizedZstd, BlockCoding::kPrequantizedZstd}) {
        if (!encodes(c, type, bound)) continue;
        const auto voxels = sample_block(type, s, 11);
        auto enc = encode_block(c, type, s, voxels, bound);
        ASSERT_TRUE(enc.ok()) << enc.status().to_string();
        std::vector<uint8_t> out(voxels.size());
        Status st = decode_block(c, type, s, enc->payload, out);
        ASSERT_TRUE(st.ok()) << st.to_string();
        EXPECT_EQ(out, enc->reconstruction) << "the encoder's reconstruction is what a decoder gets";
        const double effective = is_integer_voxel_type(type) ? std::floor(bound) : bound;
        EXPECT_LE(max_abs_diff(type, voxels, out), effective)
            << voxel_type_name(type) << " " << to_string(s) << " bound " << bound << " " << block_coding_name(c);
       }
      }
    }
  }
}

TEST(BlockCoding, given_larger_bound_expect_smaller_payload) {
  const Dims s{16, 16, 16};
  const auto voxels = sample_block(VoxelType::kU16, s, 5);
  const size_t lossless = encode_block(BlockCoding::kPredictDeflate, VoxelType::kU16, s, voxels)->payload.size();
  const size_t q100 = encode_block(BlockCoding::kQuantized, VoxelType::kU16, s, voxels, 100)->payload.size();
  const size_t q1000 = encode_block(BlockCoding::kQuantized, VoxelType::kU16, s, voxels, 1000)->payload.size();
  EXPECT_LT(q100, lossless);
  EXPECT_LT(q1000, q100);
}

TEST(BlockCoding, given_damaged_payloads_expect_errors_never_crashes) {
  const Dims s{6, 5, 4};
  for (VoxelType type : kTypes) {
    const auto voxels = sample_block(type, s, 2);
    for (BlockCoding c : kAllCodings) {
      if (!encodes(c, type)) continue;
      const auto payload = encode_block(c, type, s, voxels, 2.0)->payload;
      std::vector<uint8_t> out(voxels.size());
      for (size_t cut = 0; cut < payload.size(); ++cut) {
        EXPECT_FALSE(decode_block(c, type, s, std::span(payload).first(cut), out).ok())
            << block_coding_name(c) << " cut at " << cut;
      }
      for (size_t i = 0; i < payload.size(); ++i) {
        auto damaged = payload;
        damaged[i] ^= 0xA5;
        (void)decode_block(c, type, s, damaged, out);  // may decode other voxels, must not crash
      }
    }
  }
  std::vector<uint8_t> out(8);
  EXPECT_EQ(decode_block(static_cast<BlockCoding>(9), VoxelType::kU8, {2, 2, 2}, out, out).code(),
            ErrorCode::kCorrupt);
}

TEST(BlockCoding, given_zstd_variant_expect_coding_1_or_2_with_only_the_stream_changed) {
  const Dims s{8, 8, 8};
  const auto voxels = sample_block(VoxelType::kU16, s, 3);
  const auto deflated = encode_block(BlockCoding::kQuantized, VoxelType::kU16, s, voxels, 3)->payload;
  const auto zstd = encode_block(BlockCoding::kQuantizedZstd, VoxelType::kU16, s, voxels, 3)->payload;
  ASSERT_GT(zstd.size(), 16u);
  EXPECT_TRUE(std::equal(zstd.begin(), zstd.begin() + 16, deflated.begin())) << "same quantizer header";
  const uint32_t zstd_magic = 0xFD2FB528;
  uint32_t magic;
  std::memcpy(&magic, zstd.data() + 16, 4);
  EXPECT_EQ(magic, zstd_magic);
  // A deflate stream under a zstd coding id is rejected, and the other way round.
  std::vector<uint8_t> out(voxels.size());
  EXPECT_EQ(decode_block(BlockCoding::kQuantizedZstd, VoxelType::kU16, s, deflated, out).code(), ErrorCode::kCorrupt);
  EXPECT_FALSE(decode_block(BlockCoding::kQuantized, VoxelType::kU16, s, zstd, out).ok());
}

TEST(BlockCoding, given_hostile_quantizer_header_expect_corrupt) {
  const Dims s{4, 4, 4};
  const auto voxels = sample_block(VoxelType::kU16, s, 2);
  auto payload = encode_block(BlockCoding::kQuantized, VoxelType::kU16, s, voxels, 4)->payload;
  std::vector<uint8_t> out(voxels.size());
  auto bad_q = payload;
  const double half = 2.5;
  std::memcpy(bad_q.data(), &half, 8);
  EXPECT_EQ(decode_block(BlockCoding::kQuantized, VoxelType::kU16, s, bad_q, out).field(), "quantizer_bound");
  auto bomb = payload;
  const uint32_t huge = 0x7FFFFFFF;
  std::memcpy(bomb.data() + 12, &huge, 4);
  EXPECT_EQ(decode_block(BlockCoding::kQuantized, VoxelType::kU16, s, bomb, out).field(), "code_size");
}

}  // namespace
}  // namespace v4d

namespace v4d {
namespace {

TEST(BlockCoding, given_payload_size_expect_decoded_size_capped_by_what_deflate_can_expand) {
  EXPECT_EQ(max_decoded_bytes(BlockCoding::kRaw, 100, VoxelType::kU16), 100u);
  EXPECT_LT(max_decoded_bytes(BlockCoding::kPredictDeflate, 10, VoxelType::kU16), 12000u);
  EXPECT_LT(max_decoded_bytes(BlockCoding::kPredictZstd, 10, VoxelType::kU16), 400000u);  // 3 RLE blocks
  // Every real payload fits its cap.
  const Dims s{16, 16, 16};
  std::vector<uint8_t> zeros(s.voxel_count() * 2, 0);
  for (BlockCoding c : kAllCodings) {
    auto enc = encode_block(c, VoxelType::kU16, s, zeros, 3);
    ASSERT_TRUE(enc.ok());
    EXPECT_GE(max_decoded_bytes(c, enc->payload.size(), VoxelType::kU16), zeros.size()) << block_coding_name(c);
  }
}

}  // namespace
}  // namespace v4d

namespace v4d {
namespace {

// A coding-5 payload with the given header fields around a zstd frame of `codes`.
std::vector<uint8_t> prequantized_payload(uint8_t axes, uint32_t q, std::span<const uint8_t> codes,
                                          uint32_t reserved = 0) {
  ByteWriter w;
  w.u8(axes);
  w.u8(static_cast<uint8_t>(reserved));
  w.u16(0);
  w.u32(q);
  w.u32(static_cast<uint32_t>(codes.size()));
  std::vector<uint8_t> out = w.take();
  const auto frame = zstd_compress(codes, 3);
  out.insert(out.end(), frame->begin(), frame->end());
  return out;
}

TEST(PrequantizedCoding, given_extreme_voxels_expect_bound_and_type_range_kept) {
  const Dims s{9, 4, 3};
  for (VoxelType type : {VoxelType::kU8, VoxelType::kU16, VoxelType::kI16}) {
    Volume v(s, type);
    visit_voxel_type(type, [&](auto tag) {
      using T = decltype(tag);
      if constexpr (!std::is_same_v<T, float>) {
        auto x = v.voxels<T>();
        for (size_t i = 0; i < x.size(); ++i) {
          x[i] = i % 3 == 0 ? std::numeric_limits<T>::min() : i % 3 == 1 ? std::numeric_limits<T>::max() : T(i);
        }
      }
    });
    for (double bound : {0.0, 1.0, 7.0, 254.0, 1000.0, 65535.0, 1e9}) {
      auto enc = encode_block(BlockCoding::kPrequantizedZstd, type, s, v.bytes(), bound);
      ASSERT_TRUE(enc.ok()) << enc.status().to_string();
      std::vector<uint8_t> out(v.byte_size());
      ASSERT_TRUE(decode_block(BlockCoding::kPrequantizedZstd, type, s, enc->payload, out).ok());
      EXPECT_EQ(out, enc->reconstruction);
      EXPECT_LE(max_abs_diff(type, v.bytes(), out), std::min(std::floor(bound), 65535.0))
          << voxel_type_name(type) << " bound " << bound;
    }
  }
}

TEST(PrequantizedCoding, given_auto_coding_expect_it_for_integer_voxels_with_zstd_only) {
  const Dims s{16, 16, 8};
  for (VoxelType type : kTypes) {
    const auto voxels = sample_block(type, s, 4);
    // A bound of the same share of the range for every type: 50 of 16 bits.
    const double bound = is_integer_voxel_type(type) && voxel_size(type) == 4 ? 50.0 * 65536 : 50.0;
    auto zstd = encode_block_auto(type, s, voxels, bound, {EntropyCoder::kZstd, -1});
    auto deflate = encode_block_auto(type, s, voxels, bound, {EntropyCoder::kDeflate, -1});
    ASSERT_TRUE(zstd.ok() && deflate.ok());
    EXPECT_EQ(zstd->coding, is_integer_voxel_type(type) ? BlockCoding::kPrequantizedZstd : BlockCoding::kQuantizedZstd)
        << voxel_type_name(type);
    EXPECT_EQ(deflate->coding, BlockCoding::kQuantized) << "1.0 decoders read deflate files";
  }
}

TEST(PrequantizedCoding, given_hostile_header_or_codes_expect_corrupt_with_the_field) {
  const Dims s{4, 2, 2};
  std::vector<uint8_t> out(s.voxel_count() * 2);
  const std::vector<uint8_t> codes(s.voxel_count(), 2);
  const auto decode = [&](const std::vector<uint8_t>& payload, VoxelType type = VoxelType::kU16) {
    return decode_block(BlockCoding::kPrequantizedZstd, type, s, payload,
                        std::span(out).first(s.voxel_count() * voxel_size(type)));
  };
  EXPECT_TRUE(decode(prequantized_payload(7, 3, codes)).ok());
  EXPECT_EQ(decode(prequantized_payload(8, 3, codes)).field(), "axes");
  EXPECT_EQ(decode(prequantized_payload(7, 3, codes, 1)).field(), "reserved");
  EXPECT_EQ(decode(prequantized_payload(7, 65536, codes)).field(), "quantizer_bound");
  EXPECT_EQ(decode(prequantized_payload(7, 3, std::span(codes).first(15))).field(), "code_size");
  EXPECT_EQ(decode(prequantized_payload(7, 3, codes), VoxelType::kF32).field(), "coding");
  // An escape byte with no u32 after the plane, and a u32 with no escape byte for it.
  auto escaped = codes;
  escaped[5] = 255;
  EXPECT_EQ(decode(prequantized_payload(7, 3, escaped)).field(), "codes");
  auto extra = codes;
  extra.insert(extra.end(), {1, 0, 0, 0});
  EXPECT_EQ(decode(prequantized_payload(7, 3, extra)).field(), "codes");
  escaped.insert(escaped.end(), {1, 0, 0, 0});
  EXPECT_TRUE(decode(prequantized_payload(7, 3, escaped)).ok());
}

TEST(PrequantizedCoding, given_arbitrary_differences_expect_values_inside_the_type_range) {
  // Differences that sum far outside 32 bits wrap (defined arithmetic) and clamp: a hostile
  // stream decodes to some voxels, never to undefined behaviour (UBSan runs this).
  const Dims s{8, 8, 8};
  std::vector<uint8_t> codes(s.voxel_count(), 255);
  for (size_t i = 0; i < s.voxel_count(); ++i) {
    const uint32_t c = 0xFFFFFFF0u - static_cast<uint32_t>(i);
    for (int b = 0; b < 4; ++b) codes.push_back(static_cast<uint8_t>(c >> (8 * b)));
  }
  for (VoxelType type : {VoxelType::kU8, VoxelType::kU16, VoxelType::kI16}) {
    for (uint32_t q : {0u, 5u, 65535u}) {
      std::vector<uint8_t> out(s.voxel_count() * voxel_size(type));
      EXPECT_TRUE(decode_block(BlockCoding::kPrequantizedZstd, type, s, prequantized_payload(7, q, codes), out).ok());
    }
  }
}

// The types of block coding 1.3: i32, u32 and f64.

template <class T>
std::vector<uint8_t> bytes_of(const std::vector<T>& v) {
  std::vector<uint8_t> b(v.size() * sizeof(T));
  std::memcpy(b.data(), v.data(), b.size());
  return b;
}

// Every voxel of `out` within `bound` of `in` exactly (within_max_abs), as `type`.
uint64_t beyond(VoxelType type, std::span<const uint8_t> in, std::span<const uint8_t> out, double bound) {
  Volume a({static_cast<uint32_t>(in.size() / voxel_size(type)), 1, 1}, type), b = a;
  std::memcpy(a.bytes().data(), in.data(), in.size());
  std::memcpy(b.bytes().data(), out.data(), out.size());
  uint64_t n = 0;
  for (uint64_t i = 0; i < a.voxel_count(); ++i) n += !within_max_abs(a.value_at(i), b.value_at(i), bound);
  return n;
}

std::vector<uint8_t> extreme_block(VoxelType type, Dims s) {
  std::vector<uint8_t> out;
  const uint64_t n = s.voxel_count();
  visit_voxel_type(type, [&](auto tag) {
    using T = decltype(tag);
    std::vector<T> v(n);
    for (uint64_t i = 0; i < n; ++i) {
      if constexpr (std::is_integral_v<T>) {
        constexpr T lo = std::numeric_limits<T>::min(), hi = std::numeric_limits<T>::max();
        const T pattern[] = {lo, hi, static_cast<T>(hi - 1), static_cast<T>(lo + 1), T(0), static_cast<T>(hi / 2 + 7)};
        v[i] = i % 7 == 6 ? static_cast<T>(lo + static_cast<T>(i)) : pattern[i % 6];
      } else {
        const T pattern[] = {T(1152921504606846977.0), T(-1e300), T(1e300), T(std::ldexp(1.0, -1070)),
                             T(9007199254740993.0), T(-0.0), T(0.1), T(1e-300), std::numeric_limits<T>::max(),
                             std::numeric_limits<T>::lowest()};
        v[i] = pattern[(i * 7) % 10] * T(1 + (i % 3));
        if (!std::isfinite(v[i])) v[i] = T(3.0);
      }
    }
    out = bytes_of(v);
  });
  return out;
}

TEST(WideVoxelTypes, given_extreme_i32_u32_f64_voxels_expect_every_bound_held_exactly) {
  for (VoxelType type : {VoxelType::kI32, VoxelType::kU32, VoxelType::kF64}) {
    for (Dims s : kShapes) {
      const auto voxels = extreme_block(type, s);
      for (double bound : {0.5, 1.0, 3.0, 1000.0, 65535.0, 1e6, 4e9, 1e300}) {
        for (BlockCoding c : {BlockCoding::kQuantized, BlockCoding::kQuantizedZstd, BlockCoding::kPrequantizedZstd}) {
          if (!encodes(c, type, bound)) continue;
          auto enc = encode_block(c, type, s, voxels, bound);
          ASSERT_TRUE(enc.ok()) << enc.status().to_string();
          std::vector<uint8_t> out(voxels.size());
          ASSERT_TRUE(decode_block(c, type, s, enc->payload, out).ok()) << voxel_type_name(type);
          EXPECT_EQ(out, enc->reconstruction);
          const double effective = is_integer_voxel_type(type) ? std::floor(bound) : bound;
          EXPECT_EQ(beyond(type, voxels, out, effective), 0u)
              << voxel_type_name(type) << " " << to_string(s) << " bound " << bound << " " << block_coding_name(c);
        }
        auto chosen = encode_block_auto(type, s, voxels, bound);
        ASSERT_TRUE(chosen.ok());
        std::vector<uint8_t> out(voxels.size());
        ASSERT_TRUE(decode_block(chosen->coding, type, s, chosen->block.payload, out).ok());
        EXPECT_EQ(beyond(type, voxels, out, is_integer_voxel_type(type) ? std::floor(bound) : bound), 0u);
      }
    }
  }
}

TEST(WideVoxelTypes, given_f64_values_above_2_pow_53_expect_escapes_rather_than_a_broken_bound) {
  // 2^60 + 2^10·k: neighbouring doubles there are 256 apart, and a bound of 0.6 admits only the
  // exact value: every voxel must come back exactly, escaped or not.
  const Dims s{8, 8, 2};
  std::vector<double> v(s.voxel_count());
  for (size_t i = 0; i < v.size(); ++i) v[i] = std::ldexp(1.0, 60) + 1024.0 * static_cast<double>(i % 37);
  const auto bytes = bytes_of(v);
  for (BlockCoding c : {BlockCoding::kQuantized, BlockCoding::kQuantizedZstd}) {
    auto enc = encode_block(c, VoxelType::kF64, s, bytes, 0.6);
    ASSERT_TRUE(enc.ok());
    std::vector<uint8_t> out(bytes.size());
    ASSERT_TRUE(decode_block(c, VoxelType::kF64, s, enc->payload, out).ok());
    EXPECT_EQ(out, bytes);
  }
}

TEST(WideVoxelTypes, given_f64_nan_payloads_signed_zeros_and_infinities_expect_lossless_codings_keep_bits) {
  std::vector<double> f = {1.0, std::nan("12345"), -INFINITY, 0.0, -0.0, 3.5, INFINITY, 4.9e-324,
                           -std::nan("3"), 1e308, -1e-308, 2.0};
  uint64_t signalling = 0x7FF0000000000001ull;  // a signalling NaN's bits, copied without arithmetic
  double snan;
  std::memcpy(&snan, &signalling, 8);
  f.push_back(snan);
  f.push_back(-0.0);
  f.push_back(7.0);
  f.push_back(8.0);
  const auto bytes = bytes_of(f);
  const Dims s{4, 2, 2};
  for (BlockCoding c : {BlockCoding::kRaw, BlockCoding::kPredictDeflate, BlockCoding::kPredictZstd}) {
    auto enc = encode_block(c, VoxelType::kF64, s, bytes);
    ASSERT_TRUE(enc.ok());
    std::vector<uint8_t> out(bytes.size());
    ASSERT_TRUE(decode_block(c, VoxelType::kF64, s, enc->payload, out).ok());
    EXPECT_EQ(out, bytes) << block_coding_name(c);
  }
  auto chosen = encode_block_auto(VoxelType::kF64, s, bytes, 0.5);
  ASSERT_TRUE(chosen.ok());
  EXPECT_NE(chosen->coding, BlockCoding::kQuantizedZstd) << "non-finite voxels are never quantized";
  EXPECT_EQ(chosen->block.reconstruction, bytes);
  EXPECT_EQ(encode_block(BlockCoding::kQuantized, VoxelType::kF64, s, bytes, 0.1).status().code(),
            ErrorCode::kInvalidArgument);
}

TEST(WideVoxelTypes, given_i32_u32_bounds_below_one_expect_the_quantized_codings_refused_and_auto_lossless) {
  const Dims s{4, 4, 4};
  for (VoxelType type : {VoxelType::kI32, VoxelType::kU32}) {
    const auto voxels = extreme_block(type, s);
    for (BlockCoding c : {BlockCoding::kQuantized, BlockCoding::kPrequantizedZstd}) {
      EXPECT_EQ(encode_block(c, type, s, voxels, 0.5).status().code(), ErrorCode::kInvalidArgument);
    }
    auto chosen = encode_block_auto(type, s, voxels, 0.5);
    ASSERT_TRUE(chosen.ok());
    EXPECT_EQ(chosen->block.reconstruction, voxels);
  }
}

TEST(WideVoxelTypes, given_hostile_payloads_of_the_new_types_expect_corrupt_never_a_crash) {
  const Dims s{4, 2, 2};
  const size_t n = s.voxel_count();
  std::vector<uint8_t> out(n * 8);
  // Coding 2 on f64: an escape (code 0) with fewer than 8 bytes after it.
  ByteWriter w;
  w.f64(0.5);
  w.u8(1);
  w.zeros(3);
  std::vector<uint8_t> codes(n, 1);
  codes.back() = 0;
  codes.insert(codes.end(), {1, 2, 3, 4});  // 4 bytes: an f32 escape, short for f64
  w.u32(static_cast<uint32_t>(codes.size()));
  auto header = w.take();
  auto z = zstd_compress(codes, 3);
  ASSERT_TRUE(z.ok());
  auto payload = header;
  payload.insert(payload.end(), z->begin(), z->end());
  EXPECT_EQ(decode_block(BlockCoding::kQuantizedZstd, VoxelType::kF64, s, payload, out).field(), "codes");
  // The same stream is a valid f32 block (4-byte escape): the voxel type decides.
  EXPECT_TRUE(decode_block(BlockCoding::kQuantizedZstd, VoxelType::kF32, s, payload, std::span(out).first(n * 4)).ok());
  // A code_size beyond 13·n for f64.
  auto bomb = payload;
  const uint32_t too_many = static_cast<uint32_t>(13 * n + 1);
  std::memcpy(bomb.data() + 12, &too_many, 4);
  EXPECT_EQ(decode_block(BlockCoding::kQuantizedZstd, VoxelType::kF64, s, bomb, out).field(), "code_size");
  // A code whose value overflows double: P + 2q·k with q near the largest double.
  auto huge_q = payload;
  const double q = 1e308;
  std::memcpy(huge_q.data(), &q, 8);
  std::vector<uint8_t> big_codes(n, 0x7E);  // zigzag 126 − 1: k = 62
  auto zb = zstd_compress(big_codes, 3);
  auto big = std::vector<uint8_t>(huge_q.begin(), huge_q.begin() + 12);
  ByteWriter size;
  size.u32(static_cast<uint32_t>(n));
  big.insert(big.end(), size.data().begin(), size.data().end());
  big.insert(big.end(), zb->begin(), zb->end());
  EXPECT_EQ(decode_block(BlockCoding::kQuantizedZstd, VoxelType::kF64, s, big, out).field(), "codes");
  // Coding 2 on i32 with a quantizer that is not an integer ≤ 65535.
  auto int_payload = encode_block(BlockCoding::kQuantized, VoxelType::kI32, s, extreme_block(VoxelType::kI32, s), 9)->payload;
  for (double bad : {2.5, 1073741825.0, -1.0}) {
    auto p = int_payload;
    std::memcpy(p.data(), &bad, 8);
    EXPECT_EQ(decode_block(BlockCoding::kQuantized, VoxelType::kI32, s, p, std::span(out).first(n * 4)).field(), "quantizer_bound");
  }
  // Coding 5 on f64 blocks.
  auto pre = encode_block(BlockCoding::kPrequantizedZstd, VoxelType::kU32, s, extreme_block(VoxelType::kU32, s), 9)->payload;
  EXPECT_EQ(decode_block(BlockCoding::kPrequantizedZstd, VoxelType::kF64, s, pre, out).field(), "coding");
  // Byte damage anywhere in payloads of every coding: an error or some voxels, never a crash.
  for (VoxelType type : {VoxelType::kI32, VoxelType::kU32, VoxelType::kF64}) {
    const auto voxels = extreme_block(type, s);
    for (BlockCoding c : kAllCodings) {
      if (!encodes(c, type, 5.0)) continue;
      const auto good = encode_block(c, type, s, voxels, 5.0)->payload;
      std::vector<uint8_t> dst(voxels.size());
      for (size_t cut = 0; cut < good.size(); ++cut) {
        EXPECT_FALSE(decode_block(c, type, s, std::span(good).first(cut), dst).ok()) << block_coding_name(c);
      }
      for (size_t i = 0; i < good.size(); ++i) {
        auto damaged = good;
        damaged[i] ^= 0x5A;
        (void)decode_block(c, type, s, damaged, dst);
      }
    }
  }
}

TEST(WideVoxelTypes, given_arbitrary_prequantized_differences_expect_i32_u32_values_inside_the_range) {
  const Dims s{8, 8, 8};
  std::vector<uint8_t> codes(s.voxel_count(), 255);
  for (size_t i = 0; i < s.voxel_count(); ++i) {
    const uint32_t c = 0xFFFFFFF0u - static_cast<uint32_t>(i);
    for (int b = 0; b < 4; ++b) codes.push_back(static_cast<uint8_t>(c >> (8 * b)));
  }
  for (VoxelType type : {VoxelType::kI32, VoxelType::kU32}) {
    for (uint32_t q : {0u, 5u, 65535u}) {
      std::vector<uint8_t> out(s.voxel_count() * voxel_size(type));
      EXPECT_TRUE(decode_block(BlockCoding::kPrequantizedZstd, type, s, prequantized_payload(7, q, codes), out).ok());
    }
  }
}

}  // namespace
}  // namespace v4d

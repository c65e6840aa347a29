#include "v4d/block_coding.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "v4d/byte_io.h"
#include "v4d/deflate.h"

namespace v4d {
namespace {

// Lorenzo prediction of voxel (x, y, z) from its already visited neighbours, zero outside the
// block: a + b + c − ab − ac − bc + abc. On faces and edges it reduces to the 2D and 1D forms.
template <class T, class Acc>
Acc lorenzo(const T* v, Dims s, uint32_t x, uint32_t y, uint32_t z) {
  const size_t sx = 1, sy = s.x, sz = size_t{s.x} * s.y;
  const size_t i = z * sz + y * sy + x;
  auto at = [&](bool ok, size_t offset) -> Acc { return ok ? static_cast<Acc>(v[i - offset]) : Acc{0}; };
  const bool hx = x > 0, hy = y > 0, hz = z > 0;
  return at(hx, sx) + at(hy, sy) + at(hz, sz) - at(hx && hy, sx + sy) - at(hx && hz, sx + sz) -
         at(hy && hz, sy + sz) + at(hx && hy && hz, sx + sy + sz);
}

// The unsigned integer of the same width as a voxel type: lossless prediction works on bit
// patterns in modular arithmetic.
template <class T> struct Bits;
template <> struct Bits<uint8_t> { using type = uint8_t; };
template <> struct Bits<uint16_t> { using type = uint16_t; };
template <> struct Bits<int16_t> { using type = uint16_t; };
template <> struct Bits<float> { using type = uint32_t; };

template <class T>
std::vector<uint8_t> predict_shuffle(std::span<const uint8_t> voxels, Dims s) {
  using U = typename Bits<T>::type;
  const size_t n = s.voxel_count();
  std::vector<U> bits(n);
  std::memcpy(bits.data(), voxels.data(), n * sizeof(U));
  std::vector<uint8_t> shuffled(n * sizeof(U));
  size_t i = 0;
  for (uint32_t z = 0; z < s.z; ++z) {
    for (uint32_t y = 0; y < s.y; ++y) {
      for (uint32_t x = 0; x < s.x; ++x, ++i) {
        const U residual = static_cast<U>(bits[i] - lorenzo<U, U>(bits.data(), s, x, y, z));
        for (size_t b = 0; b < sizeof(U); ++b) shuffled[b * n + i] = static_cast<uint8_t>(residual >> (8 * b));
      }
    }
  }
  return shuffled;
}

template <class T>
void unshuffle_unpredict(std::span<const uint8_t> shuffled, Dims s, std::span<uint8_t> out) {
  using U = typename Bits<T>::type;
  const size_t n = s.voxel_count();
  std::vector<U> bits(n);
  size_t i = 0;
  for (uint32_t z = 0; z < s.z; ++z) {
    for (uint32_t y = 0; y < s.y; ++y) {
      for (uint32_t x = 0; x < s.x; ++x, ++i) {
        U residual = 0;
        for (size_t b = 0; b < sizeof(U); ++b) residual |= static_cast<U>(U{shuffled[b * n + i]} << (8 * b));
        bits[i] = static_cast<U>(residual + lorenzo<U, U>(bits.data(), s, x, y, z));
      }
    }
  }
  std::memcpy(out.data(), bits.data(), n * sizeof(U));
}

void put_varint(std::vector<uint8_t>& out, uint32_t v) {
  while (v >= 0x80) {
    out.push_back(static_cast<uint8_t>(v | 0x80));
    v >>= 7;
  }
  out.push_back(static_cast<uint8_t>(v));
}

// Reads a varint of at most 5 bytes; false if the stream ends or the value exceeds 32 bits.
bool get_varint(std::span<const uint8_t> in, size_t& pos, uint32_t& v) {
  uint64_t acc = 0;
  for (int shift = 0; shift < 35; shift += 7) {
    if (pos >= in.size()) return false;
    const uint8_t b = in[pos++];
    acc |= uint64_t{b & 0x7Fu} << shift;
    if ((b & 0x80) == 0) {
      if (acc > UINT32_MAX) return false;
      v = static_cast<uint32_t>(acc);
      return true;
    }
  }
  return false;
}

uint32_t zigzag(int64_t k) { return static_cast<uint32_t>((k << 1) ^ (k >> 63)); }
int64_t unzigzag(uint32_t c) { return static_cast<int64_t>(c >> 1) ^ -static_cast<int64_t>(c & 1); }

// Quantized coding of integer voxels: bin width 2q + 1 around the prediction from decoded values.
template <class T>
void quantize_int(std::span<const T> v, Dims s, int64_t q, std::vector<uint8_t>& codes, std::span<T> decoded) {
  const int64_t bin = 2 * q + 1;
  constexpr int64_t lo = std::numeric_limits<T>::min(), hi = std::numeric_limits<T>::max();
  size_t i = 0;
  for (uint32_t z = 0; z < s.z; ++z) {
    for (uint32_t y = 0; y < s.y; ++y) {
      for (uint32_t x = 0; x < s.x; ++x, ++i) {
        const int64_t pred = std::clamp(lorenzo<T, int64_t>(decoded.data(), s, x, y, z), lo, hi);
        const int64_t r = static_cast<int64_t>(v[i]) - pred;
        const int64_t k = r >= 0 ? (r + q) / bin : -((-r + q) / bin);
        decoded[i] = static_cast<T>(std::clamp(pred + k * bin, lo, hi));
        put_varint(codes, zigzag(k));
      }
    }
  }
}

template <class T>
bool dequantize_int(std::span<const uint8_t> codes, Dims s, int64_t q, std::span<T> out) {
  const int64_t bin = 2 * q + 1;
  constexpr int64_t lo = std::numeric_limits<T>::min(), hi = std::numeric_limits<T>::max();
  size_t i = 0, pos = 0;
  for (uint32_t z = 0; z < s.z; ++z) {
    for (uint32_t y = 0; y < s.y; ++y) {
      for (uint32_t x = 0; x < s.x; ++x, ++i) {
        uint32_t c;
        if (!get_varint(codes, pos, c)) return false;
        const int64_t pred = std::clamp(lorenzo<T, int64_t>(out.data(), s, x, y, z), lo, hi);
        out[i] = static_cast<T>(std::clamp(pred + unzigzag(c) * bin, lo, hi));
      }
    }
  }
  return pos == codes.size();
}

// f32: bin width 2q around the prediction, in double; a voxel the bin cannot bring within q
// (or a zero q) is escaped: code 0, then its 4 bytes. Other codes are zigzag(k) + 1.
constexpr double kMaxBins = 1 << 30;

// double → float when representable (a cast out of float's range is undefined behaviour).
bool fits_float(double d) { return std::fabs(d) <= std::numeric_limits<float>::max(); }

void quantize_f32(std::span<const float> v, Dims s, double q, std::vector<uint8_t>& codes, std::span<float> decoded) {
  size_t i = 0;
  for (uint32_t z = 0; z < s.z; ++z) {
    for (uint32_t y = 0; y < s.y; ++y) {
      for (uint32_t x = 0; x < s.x; ++x, ++i) {
        const double pred = lorenzo<float, double>(decoded.data(), s, x, y, z);
        const double t = q > 0 ? (static_cast<double>(v[i]) - pred) / (2 * q) : kMaxBins;
        if (std::fabs(t) < kMaxBins) {
          const int64_t k = std::llround(t);
          const double d = pred + 2 * q * static_cast<double>(k);
          const float rec = fits_float(d) ? static_cast<float>(d) : 0.0f;
          if (fits_float(d) && std::fabs(static_cast<double>(rec) - v[i]) <= q) {
            decoded[i] = rec;
            put_varint(codes, zigzag(k) + 1);
            continue;
          }
        }
        decoded[i] = v[i];
        codes.push_back(0);
        const uint32_t b = std::bit_cast<uint32_t>(v[i]);
        for (int k = 0; k < 4; ++k) codes.push_back(static_cast<uint8_t>(b >> (8 * k)));
      }
    }
  }
}

bool dequantize_f32(std::span<const uint8_t> codes, Dims s, double q, std::span<float> out) {
  size_t i = 0, pos = 0;
  for (uint32_t z = 0; z < s.z; ++z) {
    for (uint32_t y = 0; y < s.y; ++y) {
      for (uint32_t x = 0; x < s.x; ++x, ++i) {
        uint32_t c;
        if (!get_varint(codes, pos, c)) return false;
        if (c == 0) {
          if (codes.size() - pos < 4) return false;
          uint32_t b = 0;
          for (int k = 0; k < 4; ++k) b |= uint32_t{codes[pos + k]} << (8 * k);
          pos += 4;
          out[i] = std::bit_cast<float>(b);
          continue;
        }
        const double pred = lorenzo<float, double>(out.data(), s, x, y, z);
        const double d = pred + 2 * q * static_cast<double>(unzigzag(c - 1));
        if (!fits_float(d)) return false;
        out[i] = static_cast<float>(d);
      }
    }
  }
  return pos == codes.size();
}

// Largest code stream a block of n voxels can have: 5 varint bytes + 4 escape bytes each.
uint64_t max_code_bytes(uint64_t n) { return n * 9; }

}  // namespace

bool is_valid_block_coding(uint8_t raw) { return raw <= 2; }

const char* block_coding_name(BlockCoding coding) {
  switch (coding) {
    case BlockCoding::kRaw: return "raw";
    case BlockCoding::kPredictDeflate: return "predict-deflate";
    case BlockCoding::kQuantized: return "quantized";
  }
  return "invalid";
}

Result<EncodedBlock> encode_block(BlockCoding coding, VoxelType type, Dims shape,
                                  std::span<const uint8_t> voxels, double max_error,
                                  int deflate_level) {
  const uint64_t n = shape.voxel_count();
  V4D_RETURN_ERROR_IF(n == 0 || voxels.size() != n * voxel_size(type), ErrorCode::kInvalidArgument,
                      "block voxels do not match the block shape");
  EncodedBlock out;
  switch (coding) {
    case BlockCoding::kRaw:
      out.payload.assign(voxels.begin(), voxels.end());
      out.reconstruction = out.payload;
      return out;
    case BlockCoding::kPredictDeflate: {
      const auto shuffled = visit_voxel_type(type, [&](auto tag) {
        return predict_shuffle<decltype(tag)>(voxels, shape);
      });
      V4D_ASSIGN_OR_RETURN(out.payload, deflate_compress(shuffled, deflate_level));
      out.reconstruction.assign(voxels.begin(), voxels.end());
      return out;
    }
    case BlockCoding::kQuantized: break;
  }
  V4D_RETURN_ERROR_IF(!std::isfinite(max_error) || max_error < 0, ErrorCode::kInvalidArgument,
                      "quantized coding needs a finite max_error ≥ 0");
  std::vector<uint8_t> codes;
  codes.reserve(n * 2);
  out.reconstruction.resize(voxels.size());
  double q = max_error;
  Status status;
  visit_voxel_type(type, [&](auto tag) {
    using T = decltype(tag);
    std::span<const T> v(reinterpret_cast<const T*>(voxels.data()), n);
    std::span<T> rec(reinterpret_cast<T*>(out.reconstruction.data()), n);
    if constexpr (std::is_same_v<T, float>) {
      for (float f : v) {
        if (!std::isfinite(f)) status = Status(ErrorCode::kInvalidArgument, "quantized coding needs finite f32 voxels");
      }
      if (status.ok()) quantize_f32(v, shape, q, codes, rec);
    } else {
      q = std::floor(std::min(max_error, 65535.0));
      quantize_int<T>(v, shape, static_cast<int64_t>(q), codes, rec);
    }
  });
  V4D_RETURN_IF_ERROR(status);
  V4D_ASSIGN_OR_RETURN(std::vector<uint8_t> packed, deflate_compress(codes, deflate_level));
  ByteWriter w;
  w.f64(q);
  w.u32(static_cast<uint32_t>(codes.size()));
  w.bytes(packed);
  out.payload = w.take();
  return out;
}

Status decode_block(BlockCoding coding, VoxelType type, Dims shape,
                    std::span<const uint8_t> payload, std::span<uint8_t> out,
                    uint64_t base_offset) {
  const uint64_t n = shape.voxel_count();
  V4D_RETURN_ERROR_IF(n == 0 || out.size() != n * voxel_size(type), ErrorCode::kInvalidArgument,
                      "output does not match the block shape");
  switch (coding) {
    case BlockCoding::kRaw:
      V4D_RETURN_ERROR_IF(payload.size() != out.size(), ErrorCode::kCorrupt,
                          "raw payload is " + std::to_string(payload.size()) + " bytes, the block needs " +
                              std::to_string(out.size()),
                          static_cast<int64_t>(base_offset), "payload");
      std::memcpy(out.data(), payload.data(), out.size());
      return ok_status();
    case BlockCoding::kPredictDeflate: {
      std::vector<uint8_t> shuffled(out.size());
      V4D_RETURN_IF_ERROR(inflate_exact(payload, shuffled, base_offset));
      visit_voxel_type(type, [&](auto tag) { unshuffle_unpredict<decltype(tag)>(shuffled, shape, out); });
      return ok_status();
    }
    case BlockCoding::kQuantized: break;
    default:
      return Status(ErrorCode::kCorrupt, "unknown block coding " + std::to_string(static_cast<int>(coding)),
                    static_cast<int64_t>(base_offset), "coding");
  }
  ByteReader r(payload, base_offset);
  const double q = r.f64("quantizer_bound");
  const uint32_t code_bytes = r.u32("code_size");
  if (!r.ok()) return r.status();
  const bool integer = type != VoxelType::kF32;
  V4D_RETURN_ERROR_IF(!std::isfinite(q) || q < 0 || (integer && (q != std::floor(q) || q > 65535)),
                      ErrorCode::kCorrupt, "quantizer bound must be finite, ≥ 0 (an integer ≤ 65535 for integer voxels)",
                      static_cast<int64_t>(base_offset), "quantizer_bound");
  V4D_RETURN_ERROR_IF(code_bytes < n || code_bytes > max_code_bytes(n), ErrorCode::kCorrupt,
                      "code size " + std::to_string(code_bytes) + " is impossible for " +
                          std::to_string(n) + " voxels",
                      static_cast<int64_t>(base_offset + 8), "code_size");
  std::vector<uint8_t> codes(code_bytes);
  V4D_RETURN_IF_ERROR(inflate_exact(payload.subspan(12), codes, base_offset + 12));
  bool ok = visit_voxel_type(type, [&](auto tag) {
    using T = decltype(tag);
    std::span<T> dst(reinterpret_cast<T*>(out.data()), n);
    if constexpr (std::is_same_v<T, float>) {
      return dequantize_f32(codes, shape, q, dst);
    } else {
      return dequantize_int<T>(codes, shape, static_cast<int64_t>(q), dst);
    }
  });
  V4D_RETURN_ERROR_IF(!ok, ErrorCode::kCorrupt, "quantized code stream is malformed",
                      static_cast<int64_t>(base_offset + 12), "codes");
  return ok_status();
}

}  // namespace v4d

#include "v4d/block_coding.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <type_traits>

#include "v4d/byte_buffer.h"
#include "v4d/byte_io.h"
#include "v4d/deflate.h"
#include "v4d/zstd_frame.h"
#include "block_prediction.h"
#include "prequantization.h"

namespace v4d {
namespace {

// The unsigned integer of the same width as a voxel type: lossless prediction works on bit
// patterns in modular arithmetic.
template <class T> struct Bits;
template <> struct Bits<uint8_t> { using type = uint8_t; };
template <> struct Bits<uint16_t> { using type = uint16_t; };
template <> struct Bits<int16_t> { using type = uint16_t; };
template <> struct Bits<float> { using type = uint32_t; };
template <> struct Bits<int32_t> { using type = uint32_t; };
template <> struct Bits<uint32_t> { using type = uint32_t; };
template <> struct Bits<double> { using type = uint64_t; };

// The largest quantizer bound of codings 2 and 5 for integer voxels: 65535 for 8- and 16-bit
// voxels (their whole range), 2^30 for i32 and u32, where every product of a code (|k| ≤ 2^31) and
// a bin width (≤ 2^31 + 1) plus a prediction stays exact in 64-bit arithmetic.
double max_integer_quantizer_bound(VoxelType type) { return voxel_size(type) == 4 ? 1073741824.0 : 65535.0; }

using prediction::Predictor;
using prediction::scan_block;

template <class T>
ByteBuffer predict_shuffle(std::span<const uint8_t> voxels, Dims s, Predictor predictor) {
  using U = typename Bits<T>::type;
  const size_t n = s.voxel_count();
  std::vector<U> bits(n);
  std::memcpy(bits.data(), voxels.data(), n * sizeof(U));
  ByteBuffer shuffled(n * sizeof(U));
  scan_block<U>(predictor, bits.data(), s, [&](size_t i, U p) {
    const U residual = static_cast<U>(bits[i] - p);
    for (size_t b = 0; b < sizeof(U); ++b) shuffled[b * n + i] = static_cast<uint8_t>(residual >> (8 * b));
    return bits[i];
  });
  return shuffled;
}

template <class T>
void unshuffle_unpredict(std::span<const uint8_t> shuffled, Dims s, Predictor predictor, std::span<uint8_t> out) {
  using U = typename Bits<T>::type;
  const size_t n = s.voxel_count();
  std::vector<U> bits(n);
  scan_block<U>(predictor, bits.data(), s, [&](size_t i, U p) {
    U residual = 0;
    for (size_t b = 0; b < sizeof(U); ++b) residual |= static_cast<U>(U{shuffled[b * n + i]} << (8 * b));
    bits[i] = static_cast<U>(residual + p);
    return bits[i];
  });
  std::memcpy(out.data(), bits.data(), n * sizeof(U));
}

// Order-0 entropy, in bits, of a histogram of n samples.
template <size_t N>
double histogram_bits(const std::array<uint32_t, N>& histogram, size_t n) {
  double bits = 0;
  for (uint32_t c : histogram) {
    if (c > 0) bits += c * std::log2(static_cast<double>(n) / c);
  }
  return bits;
}

// Histogram of n symbols below 256, symbol(i) giving the i-th. Four interleaved counters: runs
// of one symbol (the common case on voxel data) would otherwise make every increment wait for
// the one before it, through memory; measured 3x faster.
template <class Symbol>
std::array<uint32_t, 256> byte_histogram(size_t n, Symbol&& symbol) {
  std::array<std::array<uint32_t, 256>, 4> parts{};
  size_t i = 0;
  for (; i + 4 <= n; i += 4) {
    ++parts[0][symbol(i)];
    ++parts[1][symbol(i + 1)];
    ++parts[2][symbol(i + 2)];
    ++parts[3][symbol(i + 3)];
  }
  for (; i < n; ++i) ++parts[0][symbol(i)];
  for (size_t b = 0; b < 256; ++b) parts[0][b] += parts[1][b] + parts[2][b] + parts[3][b];
  return parts[0];
}

// Order-0 entropy of the byte planes, in bits: a cheap stand-in for the deflated size that picks
// the predictor without deflating twice.
double plane_entropy_bits(std::span<const uint8_t> shuffled, size_t planes) {
  const size_t n = shuffled.size() / planes;
  double bits = 0;
  for (size_t p = 0; p < planes; ++p) {
    const uint8_t* plane = shuffled.data() + p * n;
    bits += histogram_bits(byte_histogram(n, [plane](size_t i) { return plane[i]; }), n);
  }
  return bits;
}

// Appends codes to a buffer sized beforehand for the worst case (max_code_bytes), without the
// capacity check of a push_back per byte.
struct CodeWriter {
  uint8_t* at;
  void byte(uint8_t b) { *at++ = b; }
  void varint(uint32_t v) {
    while (v >= 0x80) {
      *at++ = static_cast<uint8_t>(v | 0x80);
      v >>= 7;
    }
    *at++ = static_cast<uint8_t>(v);
  }
};

// Reads a varint of at most 5 bytes; false if the stream ends or the value exceeds 32 bits.
bool get_long_varint(std::span<const uint8_t> in, size_t& pos, uint32_t& v) {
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

// Most codes are one byte: that case stays inline.
inline bool get_varint(std::span<const uint8_t> in, size_t& pos, uint32_t& v) {
  if (pos < in.size() && in[pos] < 0x80) {
    v = in[pos++];
    return true;
  }
  return get_long_varint(in, pos, v);
}

uint32_t zigzag(int64_t k) { return static_cast<uint32_t>((k << 1) ^ (k >> 63)); }
int64_t unzigzag(uint32_t c) { return static_cast<int64_t>(c >> 1) ^ -static_cast<int64_t>(c & 1); }

// The quantized code stream parsed ahead of reconstruction, so that the predictive walk has no
// error path: one varint value per voxel, and the f32 / f64 bit patterns of escaped voxels in order.
struct ParsedCodes {
  std::vector<uint32_t, DefaultInitAllocator<uint32_t>> codes;
  std::vector<uint64_t> escapes;
};

// Decoding's intermediate buffers, one per thread, grown as needed and never cleared: every
// byte is written before it is read.
thread_local ByteBuffer t_decoded_stream;
thread_local ParsedCodes t_parsed;

std::span<uint8_t> scratch(ByteBuffer& buffer, size_t bytes) {
  if (buffer.size() < bytes) buffer.resize(bytes);
  return std::span(buffer).first(bytes);
}

// escape_bytes: 0 (integer voxels: no escapes), 4 (f32) or 8 (f64).
bool parse_codes(std::span<const uint8_t> stream, size_t n, size_t escape_bytes, ParsedCodes& out) {
  out.codes.resize(n);
  out.escapes.clear();
  size_t pos = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!get_varint(stream, pos, out.codes[i])) return false;
    if (escape_bytes > 0 && out.codes[i] == 0) {
      if (stream.size() - pos < escape_bytes) return false;
      uint64_t b = 0;
      for (size_t byte = 0; byte < escape_bytes; ++byte) b |= uint64_t{stream[pos + byte]} << (8 * byte);
      pos += escape_bytes;
      out.escapes.push_back(b);
    }
  }
  return pos == stream.size();
}

// Quantized coding of integer voxels: bin width 2q + 1 around the prediction from decoded values.
template <class T>
void quantize_int(std::span<const T> v, Dims s, int64_t q, Predictor predictor, CodeWriter& codes,
                  std::span<T> decoded) {
  const int64_t bin = 2 * q + 1;
  constexpr int64_t lo = std::numeric_limits<T>::min(), hi = std::numeric_limits<T>::max();
  scan_block<int64_t>(predictor, decoded.data(), s, [&](size_t i, int64_t prediction) {
    const int64_t pred = std::clamp(prediction, lo, hi);
    const int64_t r = static_cast<int64_t>(v[i]) - pred;
    const int64_t k = r >= 0 ? (r + q) / bin : -((-r + q) / bin);
    const int64_t value = std::clamp(pred + k * bin, lo, hi);
    decoded[i] = static_cast<T>(value);
    codes.varint(zigzag(k));
    return value;
  });
}

template <class T, class Code>
void dequantize_int_codes(const Code* codes, Dims s, int64_t q, Predictor predictor, std::span<T> out) {
  const int64_t bin = 2 * q + 1;
  constexpr int64_t lo = std::numeric_limits<T>::min(), hi = std::numeric_limits<T>::max();
  scan_block<int64_t>(predictor, out.data(), s, [&](size_t i, int64_t prediction) {
    const int64_t value = std::clamp(std::clamp(prediction, lo, hi) + unzigzag(codes[i]) * bin, lo, hi);
    out[i] = static_cast<T>(value);
    return value;
  });
}

// A stream of exactly one byte per voxel (the common case) holds only one-byte varints, if no
// byte has its continuation bit: then the bytes are the codes, with no parsing.
bool one_byte_codes(std::span<const uint8_t> stream, size_t n) {
  if (stream.size() != n) return false;
  uint8_t any_continuation = 0;
  for (uint8_t b : stream) any_continuation |= b;
  return (any_continuation & 0x80) == 0;
}

template <class T>
bool dequantize_int(std::span<const uint8_t> stream, Dims s, int64_t q, Predictor predictor, std::span<T> out) {
  if (one_byte_codes(stream, out.size())) {
    dequantize_int_codes(stream.data(), s, q, predictor, out);
    return true;
  }
  ParsedCodes& parsed = t_parsed;
  if (!parse_codes(stream, out.size(), 0, parsed)) return false;
  dequantize_int_codes(parsed.codes.data(), s, q, predictor, out);
  return true;
}

// f32: bin width 2q around the prediction, in double; a voxel the bin cannot bring within q
// (or a zero q) is escaped: code 0, then its 4 bytes. Other codes are zigzag(k) + 1.
constexpr double kMaxBins = 1 << 30;

// double → float when representable (a cast out of float's range is undefined behaviour).
bool fits_float(double d) { return std::fabs(d) <= std::numeric_limits<float>::max(); }

// The bit pattern of a float voxel as the unsigned integer of its width.
template <class F>
using FloatBits = std::conditional_t<sizeof(F) == 4, uint32_t, uint64_t>;

// Does the reconstruction keep the voxel within q? f32 as it always was (the difference of two
// floats in double); f64 exactly (within_max_abs), since the difference of two doubles rounds.
template <class F>
bool reconstruction_within(F rec, F v, double q) {
  if constexpr (sizeof(F) == 4) {
    return std::fabs(static_cast<double>(rec) - v) <= q;
  } else {
    return within_max_abs(rec, v, q);
  }
}

// double → F when representable (a cast out of float's range is undefined behaviour; for f64,
// a non-finite result is not a reconstruction).
template <class F>
bool fits(double d) {
  if constexpr (sizeof(F) == 4) {
    return fits_float(d);
  } else {
    return std::isfinite(d);
  }
}

template <class F>
void quantize_float(std::span<const F> v, Dims s, double q, Predictor predictor, CodeWriter& codes,
                    std::span<F> decoded) {
  scan_block<double>(predictor, decoded.data(), s, [&](size_t i, double pred) {
    const double t = q > 0 ? (static_cast<double>(v[i]) - pred) / (2 * q) : kMaxBins;
    if (std::fabs(t) < kMaxBins) {
      const int64_t k = std::llround(t);
      const double d = pred + 2 * q * static_cast<double>(k);
      const F rec = fits<F>(d) ? static_cast<F>(d) : F{0};
      if (fits<F>(d) && reconstruction_within<F>(rec, v[i], q)) {
        decoded[i] = rec;
        codes.varint(zigzag(k) + 1);
        return static_cast<double>(rec);
      }
    }
    decoded[i] = v[i];
    codes.byte(0);
    const auto b = std::bit_cast<FloatBits<F>>(v[i]);
    for (size_t byte = 0; byte < sizeof(F); ++byte) codes.byte(static_cast<uint8_t>(b >> (8 * byte)));
    return static_cast<double>(v[i]);
  });
}

template <class F>
bool dequantize_float(std::span<const uint8_t> stream, Dims s, double q, Predictor predictor, std::span<F> out) {
  ParsedCodes& parsed = t_parsed;
  if (!parse_codes(stream, out.size(), sizeof(F), parsed)) return false;
  size_t next_escape = 0;
  bool in_range = true;
  scan_block<double>(predictor, out.data(), s, [&](size_t i, double pred) {
    const uint32_t c = parsed.codes[i];
    F value;
    if (c == 0) {
      value = std::bit_cast<F>(static_cast<FloatBits<F>>(parsed.escapes[next_escape++]));
    } else {
      const double d = pred + 2 * q * static_cast<double>(unzigzag(c - 1));
      in_range = in_range && fits<F>(d);
      value = fits<F>(d) ? static_cast<F>(d) : F{0};
    }
    out[i] = value;
    return static_cast<double>(value);
  });
  return in_range;
}

// Largest code stream a block of n voxels can have: 5 varint bytes + 4 escape bytes each (f64:
// 8 escape bytes).
uint64_t max_code_bytes(uint64_t n, VoxelType type) { return n * (type == VoxelType::kF64 ? 13 : 9); }

// Coding 5. Bin-number differences as uint32 (prequantization.h), one per voxel.
thread_local std::vector<uint32_t, DefaultInitAllocator<uint32_t>> t_bins;

std::span<uint32_t> bin_scratch(size_t n) {
  if (t_bins.size() < n) t_bins.resize(n);
  return std::span(t_bins).first(n);
}

// Order-0 estimate of the code stream's size in bits for differences d: the byte plane's
// entropy plus 32 bits per escape.
double difference_bits(std::span<const uint32_t> d) {
  const auto histogram =
      byte_histogram(d.size(), [&](size_t i) { return std::min<uint32_t>(prequant::zigzag(d[i]), prequant::kLongCode); });
  return histogram_bits(histogram, d.size()) + 32.0 * histogram[prequant::kLongCode];
}

bool uses_zstd(BlockCoding coding) {
  return coding == BlockCoding::kPredictZstd || coding == BlockCoding::kQuantizedZstd ||
         coding == BlockCoding::kPrequantizedZstd;
}

Result<std::vector<uint8_t>> compress(BlockCoding coding, std::span<const uint8_t> data, int level) {
  if (uses_zstd(coding)) return zstd_compress(data, level < 0 ? 3 : level);
  return deflate_compress(data, level < 0 ? 6 : level);
}

Status decompress_exact(BlockCoding coding, std::span<const uint8_t> compressed, std::span<uint8_t> out,
                        uint64_t base_offset) {
  if (uses_zstd(coding)) return zstd_decompress_exact(compressed, out, base_offset);
  return inflate_exact(compressed, out, base_offset);
}

}  // namespace

bool is_valid_block_coding(uint8_t raw) { return raw <= 5; }

uint64_t max_decoded_bytes(BlockCoding coding, uint64_t payload_size, VoxelType type) {
  constexpr uint64_t kDeflateExpansion = 1032, kSlack = 1024;
  const uint64_t cap = uint64_t{1} << 40;
  payload_size = std::min(payload_size, cap);
  const uint64_t inflated = payload_size * kDeflateExpansion + kSlack;
  switch (coding) {
    case BlockCoding::kRaw: return payload_size;
    case BlockCoding::kPredictDeflate: return inflated;
    case BlockCoding::kPredictZstd: return zstd_max_expansion(payload_size);
    // At least one code byte per voxel.
    case BlockCoding::kQuantized: return inflated * voxel_size(type);
    case BlockCoding::kQuantizedZstd:
    case BlockCoding::kPrequantizedZstd: return zstd_max_expansion(payload_size) * voxel_size(type);
  }
  return 0;
}

const char* block_coding_name(BlockCoding coding) {
  switch (coding) {
    case BlockCoding::kRaw: return "raw";
    case BlockCoding::kPredictDeflate: return "predict-deflate";
    case BlockCoding::kQuantized: return "quantized";
    case BlockCoding::kPredictZstd: return "predict-zstd";
    case BlockCoding::kQuantizedZstd: return "quantized-zstd";
    case BlockCoding::kPrequantizedZstd: return "prequantized-zstd";
  }
  return "invalid";
}

namespace {

// A coding candidate before its entropy stage: the bytes to compress and the header that
// precedes them.
struct Candidate {
  BlockCoding coding = BlockCoding::kPredictDeflate;
  std::vector<uint8_t> header;    // payload bytes before the compressed stream
  ByteBuffer to_compress;
  std::vector<uint8_t> reconstruction;
  double bits = std::numeric_limits<double>::infinity();  // order-0 estimate of the compressed size
};

// Coding 1: the cheaper of no prediction and Lorenzo.
Candidate lossless_candidate(VoxelType type, Dims shape, std::span<const uint8_t> voxels) {
  Candidate best;
  const size_t planes = voxel_size(type);
  for (Predictor p : {Predictor::kNone, Predictor::kLorenzo}) {
    auto shuffled = visit_voxel_type(type, [&](auto tag) { return predict_shuffle<decltype(tag)>(voxels, shape, p); });
    const double bits = plane_entropy_bits(shuffled, planes);
    if (bits < best.bits) {
      best.bits = bits;
      best.header = {static_cast<uint8_t>(p)};
      best.to_compress = std::move(shuffled);
    }
  }
  best.coding = BlockCoding::kPredictDeflate;
  best.reconstruction.assign(voxels.begin(), voxels.end());
  return best;
}

// The entropy of the quantization bins of *open-loop* residuals (each voxel predicted from its
// input neighbours, not the decoded ones): an estimate that ranks the predictors at a fraction
// of the cost of quantizing twice, since without the closed loop no voxel waits for the one
// before it.
template <class T>
double open_loop_bits(std::span<const T> v, Dims s, double q, Predictor predictor) {
  constexpr bool kFloat = std::is_floating_point_v<T>;
  using Acc = std::conditional_t<kFloat, double, int64_t>;
  const double width = kFloat ? 2 * q : 2 * q + 1;
  if (!(width > 0)) return 0;  // f32 with q = 0: every voxel is escaped whatever the predictor
  std::array<uint32_t, 257> histogram{};
  scan_block<Acc>(predictor, v.data(), s, [&](size_t i, Acc prediction) {
    if constexpr (!kFloat) {
      prediction = std::clamp<Acc>(prediction, std::numeric_limits<T>::min(), std::numeric_limits<T>::max());
    }
    const double k = std::nearbyint((static_cast<double>(v[i]) - static_cast<double>(prediction)) / width);
    // NaN only from f64 predictions that overflow (inf − inf): an escape, counted in the outer bin.
    const double bin = std::isnan(k) ? 128.0 : std::clamp(k, -128.0, 128.0);
    ++histogram[static_cast<size_t>(bin + 128)];
    return static_cast<Acc>(v[i]);
  });
  return histogram_bits(histogram, v.size());
}

// The difference axes the encoder tries for coding 5 (bit sets, see prequantization.h).
constexpr uint8_t kPrequantizedAxesTried[] = {0, 1, 2, 3, 4, 5, 6, 7};

// Coding 2 with whichever of the Lorenzo and face-average predictors the open-loop estimate
// prefers. Precondition: finite f32.
Candidate quantized_candidate(VoxelType type, Dims shape, std::span<const uint8_t> voxels, double max_error) {
  const size_t n = shape.voxel_count();
  double q = max_error;
  if (is_integer_voxel_type(type)) q = std::floor(std::min(max_error, max_integer_quantizer_bound(type)));
  Candidate best;
  best.coding = BlockCoding::kQuantized;
  best.reconstruction.resize(voxels.size());
  ByteBuffer& codes = best.to_compress;
  codes.resize(static_cast<size_t>(max_code_bytes(n, type)));
  CodeWriter writer{codes.data()};
  Predictor p = Predictor::kLorenzo;
  visit_voxel_type(type, [&](auto tag) {
    using T = decltype(tag);
    std::span<const T> v(reinterpret_cast<const T*>(voxels.data()), n);
    std::span<T> r(reinterpret_cast<T*>(best.reconstruction.data()), n);
    if (open_loop_bits(v, shape, q, Predictor::kFaceAverage) < open_loop_bits(v, shape, q, Predictor::kLorenzo)) {
      p = Predictor::kFaceAverage;
    }
    if constexpr (std::is_floating_point_v<T>) {
      quantize_float<T>(v, shape, q, p, writer, r);
    } else {
      quantize_int<T>(v, shape, static_cast<int64_t>(q), p, writer, r);
    }
  });
  codes.resize(static_cast<size_t>(writer.at - codes.data()));
  best.bits = plane_entropy_bits(codes, 1);
  ByteWriter w;
  w.f64(q);
  w.u8(static_cast<uint8_t>(p));
  w.zeros(3);
  w.u32(static_cast<uint32_t>(codes.size()));
  best.header = w.take();
  return best;
}

// Coding 5 (integer voxels) with whichever set of difference axes gives the smallest estimate.
Candidate prequantized_candidate(VoxelType type, Dims shape, std::span<const uint8_t> voxels, double max_error) {
  const size_t n = shape.voxel_count();
  const auto q = static_cast<uint32_t>(std::floor(std::min(max_error, max_integer_quantizer_bound(type))));
  std::vector<uint32_t, DefaultInitAllocator<uint32_t>> bins(n), d(n), best_d(n);
  Candidate best;
  best.coding = BlockCoding::kPrequantizedZstd;
  best.reconstruction.resize(voxels.size());
  visit_voxel_type(type, [&](auto tag) {
    using T = decltype(tag);
    if constexpr (std::is_integral_v<T>) {
      prequant::prequantize(std::span(reinterpret_cast<const T*>(voxels.data()), n), q, bins.data());
      prequant::dequantize(bins.data(), q, std::span(reinterpret_cast<T*>(best.reconstruction.data()), n));
    }
  });
  uint8_t axes = prequant::kAllAxes;
  for (uint8_t a : kPrequantizedAxesTried) {
    prequant::difference(bins.data(), shape, a, d.data());
    const double bits = difference_bits(d);
    if (bits < best.bits) {
      best.bits = bits;
      axes = a;
      std::swap(d, best_d);
    }
  }
  ByteBuffer& codes = best.to_compress;
  prequant::write_codes(best_d, codes);
  ByteWriter w;
  w.u8(axes);
  w.zeros(3);
  w.u32(q);
  w.u32(static_cast<uint32_t>(codes.size()));
  best.header = w.take();
  return best;
}

// Compresses a candidate into its payload; `c.coding` is already the coding with the chosen
// entropy stage.
Result<EncodedBlock> finish(Candidate c, int level) {
  V4D_ASSIGN_OR_RETURN(std::vector<uint8_t> packed, compress(c.coding, c.to_compress, level));
  EncodedBlock out;
  out.payload = std::move(c.header);
  out.payload.insert(out.payload.end(), packed.begin(), packed.end());
  out.reconstruction = std::move(c.reconstruction);
  return out;
}

Status check_block_input(VoxelType type, Dims shape, std::span<const uint8_t> voxels) {
  const uint64_t n = shape.voxel_count();
  V4D_RETURN_ERROR_IF(n == 0 || voxels.size() != n * voxel_size(type), ErrorCode::kInvalidArgument,
                      "block voxels do not match the block shape");
  return ok_status();
}

bool all_finite(VoxelType type, std::span<const uint8_t> voxels) {
  return visit_voxel_type(type, [&](auto tag) {
    using T = decltype(tag);
    if constexpr (std::is_floating_point_v<T>) {
      for (size_t i = 0; i + sizeof(T) <= voxels.size(); i += sizeof(T)) {
        T f;  // the bytes need not be aligned for T
        std::memcpy(&f, voxels.data() + i, sizeof(T));
        if (!std::isfinite(f)) return false;
      }
    }
    return true;
  });
}

// Codings 2 and 5 on 32-bit integer voxels need q ≥ 1: with a bin of 1 the codes (coding 2) or
// the u32 bin numbers (coding 5) would not fit 32 bits.
bool wide_integer_needs_lossless(VoxelType type, double max_error) {
  return (type == VoxelType::kI32 || type == VoxelType::kU32) && max_error < 1;
}

// The coding of a candidate (coding 1 or 2) with the entropy stage asked for; coding 5 exists
// with zstd only.
BlockCoding with_entropy(BlockCoding coding, EntropyCoder coder) {
  if (coder == EntropyCoder::kDeflate || coding == BlockCoding::kPrequantizedZstd) return coding;
  return coding == BlockCoding::kQuantized ? BlockCoding::kQuantizedZstd : BlockCoding::kPredictZstd;
}

}  // namespace

Result<EncodedBlock> encode_block(BlockCoding coding, VoxelType type, Dims shape,
                                  std::span<const uint8_t> voxels, double max_error, int level) {
  V4D_RETURN_IF_ERROR(check_block_input(type, shape, voxels));
  const EntropyCoder coder = uses_zstd(coding) ? EntropyCoder::kZstd : EntropyCoder::kDeflate;
  Candidate c;
  switch (coding) {
    case BlockCoding::kRaw: {
      EncodedBlock out;
      out.payload.assign(voxels.begin(), voxels.end());
      out.reconstruction = out.payload;
      return out;
    }
    case BlockCoding::kPredictDeflate:
    case BlockCoding::kPredictZstd:
      c = lossless_candidate(type, shape, voxels);
      break;
    case BlockCoding::kQuantized:
    case BlockCoding::kQuantizedZstd:
      V4D_RETURN_ERROR_IF(!std::isfinite(max_error) || max_error < 0, ErrorCode::kInvalidArgument,
                          "quantized coding needs a finite max_error ≥ 0");
      V4D_RETURN_ERROR_IF(!all_finite(type, voxels), ErrorCode::kInvalidArgument,
                          "quantized coding needs finite f32 / f64 voxels");
      V4D_RETURN_ERROR_IF(wide_integer_needs_lossless(type, max_error), ErrorCode::kInvalidArgument,
                          "quantized coding of i32 / u32 voxels needs max_error ≥ 1 (use a lossless coding)");
      c = quantized_candidate(type, shape, voxels, max_error);
      break;
    case BlockCoding::kPrequantizedZstd:
      V4D_RETURN_ERROR_IF(!is_integer_voxel_type(type), ErrorCode::kInvalidArgument,
                          "the prequantized coding is for integer voxels");
      V4D_RETURN_ERROR_IF(!std::isfinite(max_error) || max_error < 0, ErrorCode::kInvalidArgument,
                          "prequantized coding needs a finite max_error ≥ 0");
      V4D_RETURN_ERROR_IF(wide_integer_needs_lossless(type, max_error), ErrorCode::kInvalidArgument,
                          "prequantized coding of i32 / u32 voxels needs max_error ≥ 1 (use a lossless coding)");
      c = prequantized_candidate(type, shape, voxels, max_error);
      break;
    default:
      return Status(ErrorCode::kInvalidArgument, "unknown block coding");
  }
  c.coding = with_entropy(c.coding, coder);
  return finish(std::move(c), level);
}

Result<AutoEncodedBlock> encode_block_auto(VoxelType type, Dims shape, std::span<const uint8_t> voxels,
                                           double max_error, EntropyOptions entropy) {
  V4D_RETURN_IF_ERROR(check_block_input(type, shape, voxels));
  V4D_RETURN_ERROR_IF(!std::isfinite(max_error) || max_error < 0, ErrorCode::kInvalidArgument,
                      "max_error must be finite and ≥ 0");
  const bool can_quantize = is_integer_voxel_type(type) ? max_error >= 1 : max_error > 0;
  Candidate best;
  if (can_quantize && all_finite(type, voxels)) {
    // Integer voxels with zstd: the prequantized coding, about as small as the closed-loop
    // quantizer (±5 % on the phantoms and a real fMRI series, either way) and twice as fast to
    // decode. Deflate keeps coding 2, which 1.0 decoders read.
    const bool prequantize = is_integer_voxel_type(type) && entropy.coder == EntropyCoder::kZstd;
    best = prequantize ? prequantized_candidate(type, shape, voxels, max_error)
                       : quantized_candidate(type, shape, voxels, max_error);
    // At under one bit per voxel the lossless coding could save at most that much, and hardly
    // ever does (data it predicts exactly, the quantizer predicts exactly too): skip it.
    if (best.bits > static_cast<double>(shape.voxel_count())) {
      Candidate lossless = lossless_candidate(type, shape, voxels);
      if (lossless.bits <= best.bits) best = std::move(lossless);
    }
  } else {
    best = lossless_candidate(type, shape, voxels);
  }
  best.coding = with_entropy(best.coding, entropy.coder);
  AutoEncodedBlock out;
  out.coding = best.coding;
  V4D_ASSIGN_OR_RETURN(out.block, finish(std::move(best), entropy.level));
  if (out.block.payload.size() >= voxels.size()) {  // incompressible: raw is smaller and exact
    out.coding = BlockCoding::kRaw;
    out.block.payload.assign(voxels.begin(), voxels.end());
    out.block.reconstruction.assign(voxels.begin(), voxels.end());
  }
  return out;
}

namespace {

Status decode_prequantized(VoxelType type, Dims shape, std::span<const uint8_t> payload, std::span<uint8_t> out,
                           uint64_t base_offset) {
  const uint64_t n = shape.voxel_count();
  V4D_RETURN_ERROR_IF(!is_integer_voxel_type(type), ErrorCode::kCorrupt, "prequantized coding of float voxels",
                      static_cast<int64_t>(base_offset), "coding");
  ByteReader r(payload, base_offset);
  const uint8_t axes = r.u8("axes");
  r.reserved_zero(r.u8("reserved"), "reserved");
  r.reserved_zero(r.u16("reserved"), "reserved");
  const uint32_t q = r.u32("quantizer_bound");
  const uint32_t code_bytes = r.u32("code_size");
  if (!r.ok()) return r.status();
  V4D_RETURN_ERROR_IF(axes > prequant::kAllAxes, ErrorCode::kCorrupt, "unknown difference axes",
                      static_cast<int64_t>(base_offset), "axes");
  V4D_RETURN_ERROR_IF(q > max_integer_quantizer_bound(type), ErrorCode::kCorrupt,
                      voxel_size(type) == 4 ? "quantizer bound above 2^30" : "quantizer bound above 65535",
                      static_cast<int64_t>(base_offset + 4), "quantizer_bound");
  V4D_RETURN_ERROR_IF(code_bytes < n || code_bytes > 5 * n, ErrorCode::kCorrupt,
                      "code size " + std::to_string(code_bytes) + " is impossible for " + std::to_string(n) +
                          " voxels",
                      static_cast<int64_t>(base_offset + 8), "code_size");
  std::span<uint8_t> codes = scratch(t_decoded_stream, code_bytes);
  V4D_RETURN_IF_ERROR(decompress_exact(BlockCoding::kPrequantizedZstd, payload.subspan(12), codes, base_offset + 12));
  std::span<uint32_t> bins = bin_scratch(static_cast<size_t>(n));
  V4D_RETURN_ERROR_IF(!prequant::read_codes(codes, bins), ErrorCode::kCorrupt, "prequantized code stream is malformed",
                      static_cast<int64_t>(base_offset + 12), "codes");
  prequant::integrate(bins.data(), shape, axes);
  visit_voxel_type(type, [&](auto tag) {
    using T = decltype(tag);
    if constexpr (std::is_integral_v<T>) {
      prequant::dequantize(bins.data(), q, std::span(reinterpret_cast<T*>(out.data()), static_cast<size_t>(n)));
    }
  });
  return ok_status();
}

}  // namespace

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
    case BlockCoding::kPredictDeflate:
    case BlockCoding::kPredictZstd: {
      V4D_RETURN_ERROR_IF(payload.empty() || payload[0] > 1, ErrorCode::kCorrupt,
                          payload.empty() ? "empty predict payload" : "unknown predictor",
                          static_cast<int64_t>(base_offset), "predictor");
      const auto predictor = static_cast<Predictor>(payload[0]);
      std::span<uint8_t> shuffled = scratch(t_decoded_stream, out.size());
      V4D_RETURN_IF_ERROR(decompress_exact(coding, payload.subspan(1), shuffled, base_offset + 1));
      visit_voxel_type(type, [&](auto tag) { unshuffle_unpredict<decltype(tag)>(shuffled, shape, predictor, out); });
      return ok_status();
    }
    case BlockCoding::kQuantized:
    case BlockCoding::kQuantizedZstd: break;
    case BlockCoding::kPrequantizedZstd: return decode_prequantized(type, shape, payload, out, base_offset);
    default:
      return Status(ErrorCode::kCorrupt, "unknown block coding " + std::to_string(static_cast<int>(coding)),
                    static_cast<int64_t>(base_offset), "coding");
  }
  ByteReader r(payload, base_offset);
  const double q = r.f64("quantizer_bound");
  const uint8_t predictor = r.u8("predictor");
  r.reserved_zero(r.u8("reserved"), "reserved");
  r.reserved_zero(r.u16("reserved"), "reserved");
  const uint32_t code_bytes = r.u32("code_size");
  if (!r.ok()) return r.status();
  const bool integer = is_integer_voxel_type(type);
  V4D_RETURN_ERROR_IF(!std::isfinite(q) || q < 0 || (integer && (q != std::floor(q) || q > max_integer_quantizer_bound(type))),
                      ErrorCode::kCorrupt,
                      "quantizer bound must be finite, ≥ 0 (for integer voxels an integer ≤ 65535, ≤ 2^30 for i32 / u32)",
                      static_cast<int64_t>(base_offset), "quantizer_bound");
  V4D_RETURN_ERROR_IF(predictor != 1 && predictor != 2, ErrorCode::kCorrupt, "unknown predictor",
                      static_cast<int64_t>(base_offset + 8), "predictor");
  V4D_RETURN_ERROR_IF(code_bytes < n || code_bytes > max_code_bytes(n, type), ErrorCode::kCorrupt,
                      "code size " + std::to_string(code_bytes) + " is impossible for " +
                          std::to_string(n) + " voxels",
                      static_cast<int64_t>(base_offset + 12), "code_size");
  std::span<uint8_t> codes = scratch(t_decoded_stream, code_bytes);
  V4D_RETURN_IF_ERROR(decompress_exact(coding, payload.subspan(16), codes, base_offset + 16));
  const auto p = static_cast<Predictor>(predictor);
  bool ok = visit_voxel_type(type, [&](auto tag) {
    using T = decltype(tag);
    std::span<T> dst(reinterpret_cast<T*>(out.data()), n);
    if constexpr (std::is_floating_point_v<T>) {
      return dequantize_float<T>(codes, shape, q, p, dst);
    } else {
      return dequantize_int<T>(codes, shape, static_cast<int64_t>(q), p, dst);
    }
  });
  V4D_RETURN_ERROR_IF(!ok, ErrorCode::kCorrupt, "quantized code stream is malformed",
                      static_cast<int64_t>(base_offset + 16), "codes");
  return ok_status();
}

}  // namespace v4d

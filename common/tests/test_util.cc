#include "test_util.h"

#include "v4d/crc32.h"

#include <limits>

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>

#include "v4d/metrics.h"
#include "v4d/nifti_io.h"

namespace v4d::testing {

TempDir::TempDir() {
  std::string templ = (std::filesystem::temp_directory_path() / "v4d-test-XXXXXX").string();
  std::vector<char> buf(templ.begin(), templ.end());
  buf.push_back('\0');
  if (::mkdtemp(buf.data()) == nullptr) ADD_FAILURE() << "mkdtemp failed";
  path_ = buf.data();
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

std::vector<std::string> TempDir::entries() const {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(path_)) names.push_back(e.path().filename());
  std::sort(names.begin(), names.end());
  return names;
}

std::unique_ptr<VolumeSequence> make_test_phantom(PhantomKind kind, Dims dims, uint32_t steps, double noise) {
  PhantomOptions o;
  o.kind = kind;
  o.dims = dims;
  o.steps = steps;
  o.noise = noise;
  auto seq = make_phantom(o);
  EXPECT_TRUE(seq.ok()) << seq.status().to_string();
  return seq.ok() ? std::move(*seq) : nullptr;
}

std::vector<Volume> with_non_finite_voxels(std::vector<Volume> steps) {
  uint32_t nan_bits = 0x7fc01234;  // a quiet NaN with a payload, which a decoder must keep
  float nan;
  std::memcpy(&nan, &nan_bits, sizeof nan);
  for (uint32_t t = 0; t < steps.size(); ++t) {
    Volume& v = steps[t];
    const Dims d = v.dims();
    auto voxels = v.voxels<float>();
    for (uint32_t z = 0; z < d.z; ++z)
      for (uint32_t x = 0; x < d.x; ++x) voxels[v.index(x, 1, z)] = nan;  // the slab at y = 1
    const uint32_t moving = (3 + 5 * t) % d.x;
    voxels[v.index(moving, d.y / 2, d.z / 2)] = std::numeric_limits<float>::quiet_NaN();
    voxels[v.index(d.x - 1 - moving, d.y - 1, 0)] = std::numeric_limits<float>::infinity();
    voxels[v.index(moving, d.y - 2, d.z - 1)] = -std::numeric_limits<float>::infinity();
  }
  return steps;
}

namespace {

template <class T>
void expect_non_finite_kept_as(const std::vector<Volume>& original, const std::vector<Volume>& decoded, double max_error) {
  for (size_t t = 0; t < original.size(); ++t) {
    auto a = original[t].voxels<T>();
    auto b = decoded[t].voxels<T>();
    ASSERT_EQ(a.size(), b.size());
    uint64_t non_finite = 0;
    for (size_t i = 0; i < a.size(); ++i) {
      if (!std::isfinite(a[i])) {
        ++non_finite;
        ASSERT_EQ(std::memcmp(&a[i], &b[i], sizeof(T)), 0) << "step " << t << " voxel " << i << ": " << a[i] << " came back as " << b[i];
      } else if (std::isfinite(max_error)) {
        ASSERT_TRUE(within_max_abs(a[i], b[i], max_error)) << "step " << t << " voxel " << i << ": " << a[i] << " came back as " << b[i];
      }
    }
    EXPECT_GT(non_finite, 0u);
  }
}

}  // namespace

void expect_non_finite_kept(const std::vector<Volume>& original, const std::vector<Volume>& decoded, double max_error) {
  ASSERT_EQ(original.size(), decoded.size());
  ASSERT_FALSE(original.empty());
  if (original[0].type() == VoxelType::kF64) return expect_non_finite_kept_as<double>(original, decoded, max_error);
  ASSERT_EQ(original[0].type(), VoxelType::kF32);
  expect_non_finite_kept_as<float>(original, decoded, max_error);
}

std::vector<Volume> extreme_steps(VoxelType type, Dims dims, uint32_t steps, bool specials) {
  std::vector<Volume> out;
  for (uint32_t t = 0; t < steps; ++t) {
    Volume v(dims, type);
    visit_voxel_type(type, [&](auto tag) {
      using T = decltype(tag);
      auto vox = v.voxels<T>();
      for (uint32_t z = 0; z < dims.z; ++z) {
        for (uint32_t y = 0; y < dims.y; ++y) {
          for (uint32_t x = 0; x < dims.x; ++x) {
            const uint64_t i = v.index(x, y, z);
            const double smooth = 0.5 + 0.45 * std::sin(0.21 * x + 0.13 * y + 0.05 * t) * std::cos(0.17 * z);
            const uint32_t region = (x / 8 + 3 * (y / 8) + 5 * (z / 4)) % 6;
            const uint64_t h = (i * 2654435761u + t * 40503u) % 1000;
            if constexpr (std::is_integral_v<T>) {
              constexpr double lo = std::numeric_limits<T>::min(), hi = std::numeric_limits<T>::max();
              double value = lo + smooth * (hi - lo);
              if (region == 1) value = h % 2 ? hi : lo;               // alternating extremes
              if (region == 2) value = hi - static_cast<double>(h);  // just below the top
              if (region == 3) value = lo + static_cast<double>(h);  // just above the bottom
              vox[i] = static_cast<T>(std::clamp(std::nearbyint(value), lo, hi));
            } else {
              double value = smooth * 1152921504606846976.0 + static_cast<double>(h);  // ~2^60, odd steps
              if (region == 1) value = (h % 2 ? -1.0 : 1.0) * 1e300 * smooth;
              if (region == 2) value = std::ldexp(smooth, -1070);                  // subnormal
              if (region == 3) value = std::ldexp(1.0, static_cast<int>(h % 120) - 60) * (h % 3 ? 1 : -1);
              if (region == 4) value = smooth * 0.001 + static_cast<double>(t) * 1e-9;
              if (specials && region == 5 && h < 300) {
                const double kinds[] = {std::nan("1234"), -std::nan("77"), INFINITY, -INFINITY, -0.0};
                value = kinds[h % 5];
              }
              vox[i] = static_cast<T>(value);
            }
          }
        }
      }
    });
    out.push_back(std::move(v));
  }
  return out;
}

uint64_t voxels_beyond_bound(const Volume& original, const Volume& decoded, double bound) {
  uint64_t beyond = 0;
  for (uint64_t i = 0; i < original.voxel_count(); ++i) {
    const double a = original.value_at(i), b = decoded.value_at(i);
    if (std::isnan(a) || std::isnan(b)) {
      beyond += std::isnan(a) != std::isnan(b);
    } else {
      beyond += !within_max_abs(a, b, bound);
    }
  }
  return beyond;
}

std::vector<uint8_t> reseal_file_header(std::vector<uint8_t> bytes) {
  uint32_t size;
  std::memcpy(&size, bytes.data() + 12, 4);
  const uint32_t crc = crc32(std::span(bytes).first(size - 4));
  std::memcpy(bytes.data() + size - 4, &crc, 4);
  return bytes;
}

std::vector<TinyVolumeCase> tiny_volume_cases() {
  std::vector<TinyVolumeCase> cases;
  for (VoxelType type : {VoxelType::kU8, VoxelType::kI16, VoxelType::kU16, VoxelType::kF32}) {
    for (uint32_t n : {1u, 2u}) {
      for (bool with_metadata : {false, true}) {
        VolumeInfo info;
        info.dims = Dims{n, n, n};
        info.type = type;
        if (with_metadata) {
          for (const char* key : {"nifti.qfac", "nifti.qform_code", "nifti.qoffset_x", "nifti.qoffset_y",
                                  "nifti.qoffset_z", "nifti.quatern_b", "nifti.quatern_c", "nifti.quatern_d",
                                  "nifti.sform_code", "nifti.version", "nifti.ndim"}) {
            info.metadata[key] = "1";
          }
        }
        TinyVolumeCase c;
        c.name = std::to_string(n) + "^3 " + voxel_type_name(type) + (with_metadata ? " with" : " without") + " metadata";
        for (const auto& [key, value] : info.metadata) c.metadata_bytes += 8 + key.size() + value.size();
        std::vector<Volume> steps(1, Volume(info.dims, type));
        for (size_t i = 0; i < steps[0].bytes().size(); ++i) steps[0].bytes()[i] = static_cast<uint8_t>(3 + 7 * i);
        c.raw_bytes = steps[0].bytes().size();
        auto sequence = InMemorySequence::create(info, steps);
        EXPECT_TRUE(sequence.ok()) << sequence.status().to_string();
        if (!sequence.ok()) continue;
        c.sequence = std::move(*sequence);
        cases.push_back(std::move(c));
      }
    }
  }
  return cases;
}

std::unique_ptr<InMemorySequence> make_test_sequence(VoxelType type, Dims dims, uint32_t steps) {
  VolumeInfo info;
  info.dims = dims;
  info.type = type;
  info.spacing = {0.75, 1.25, 2.5};
  info.spatial_unit = SpatialUnit::kMillimetre;
  // A rotation about z by 30° with the spacing folded in, and an offset.
  const double c = std::cos(M_PI / 6), s = std::sin(M_PI / 6);
  info.voxel_to_world = {{{c * 0.75, -s * 1.25, 0, -10.5},
                          {s * 0.75, c * 1.25, 0, 20.25},
                          {0, 0, 2.5, -3.0},
                          {0, 0, 0, 1}}};
  info.time_step = 1500;
  info.time_unit = TimeUnit::kMillisecond;
  info.scale_slope = 0.5;
  info.scale_intercept = -12;
  info.metadata["study"] = "unit test";
  info.metadata["patient.age"] = "42";
  std::vector<Volume> volumes;
  for (uint32_t t = 0; t < steps; ++t) {
    Volume v(dims, type);
    visit_voxel_type(type, [&](auto tag) {
      using T = decltype(tag);
      auto vox = v.voxels<T>();
      for (size_t i = 0; i < vox.size(); ++i) {
        const uint64_t h = (i * 2654435761u + t * 40503u) % 60000u;
        if constexpr (std::is_floating_point_v<T>) {
          vox[i] = static_cast<T>(h) * T(0.001) - T(7.5);
        } else if constexpr (std::is_same_v<T, int16_t>) {
          vox[i] = static_cast<int16_t>(static_cast<int64_t>(h) - 30000);
        } else if constexpr (std::is_same_v<T, int32_t>) {
          vox[i] = static_cast<int32_t>(static_cast<int64_t>(h) * 70000 - 2100000000);
        } else if constexpr (std::is_same_v<T, uint32_t>) {
          vox[i] = static_cast<uint32_t>(h * 71000);
        } else {
          vox[i] = static_cast<T>(h);
        }
      }
    });
    volumes.push_back(std::move(v));
  }
  auto seq = InMemorySequence::create(info, std::move(volumes));
  EXPECT_TRUE(seq.ok()) << seq.status().to_string();
  return std::move(seq).value();
}

std::vector<uint8_t> half_compressible_bytes(size_t n, uint32_t seed) {
  std::vector<uint8_t> v(n);
  uint32_t x = seed;
  for (size_t i = 0; i < n; ++i) {
    x = x * 1103515245u + 12345u;
    v[i] = static_cast<uint8_t>((i % 64 < 32) ? i & 7 : x >> 24);
  }
  return v;
}

std::vector<uint8_t> read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const std::filesystem::path& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

}  // namespace v4d::testing

#include <nifti2_io.h>

namespace v4d::testing {

void expect_same_nifti(const std::filesystem::path& expected, const std::filesystem::path& actual) {
  nifti_set_debug_level(0);
  std::unique_ptr<nifti_image, void (*)(nifti_image*)> a(nifti_image_read(expected.c_str(), 1),
                                                         nifti_image_free);
  std::unique_ptr<nifti_image, void (*)(nifti_image*)> b(nifti_image_read(actual.c_str(), 1),
                                                         nifti_image_free);
  ASSERT_TRUE(a && b) << expected << " / " << actual;
  const std::string where = expected.filename().string() + " vs " + actual.filename().string();
  EXPECT_EQ(a->nifti_type, b->nifti_type) << where;
  EXPECT_EQ(a->ndim, b->ndim) << where;
  for (int i = 0; i < 8; ++i) EXPECT_EQ(a->dim[i], b->dim[i]) << where << " dim " << i;
  for (int i = 1; i <= a->ndim; ++i) EXPECT_EQ(a->pixdim[i], b->pixdim[i]) << where << " pixdim " << i;
  EXPECT_EQ(a->datatype, b->datatype) << where;
  EXPECT_EQ(a->xyz_units, b->xyz_units) << where;
  EXPECT_EQ(a->time_units, b->time_units) << where;
  EXPECT_EQ(a->toffset, b->toffset) << where;
  EXPECT_EQ(a->qform_code, b->qform_code) << where;
  EXPECT_EQ(a->sform_code, b->sform_code) << where;
  EXPECT_EQ(a->quatern_b, b->quatern_b) << where;
  EXPECT_EQ(a->quatern_c, b->quatern_c) << where;
  EXPECT_EQ(a->quatern_d, b->quatern_d) << where;
  EXPECT_EQ(a->qoffset_x, b->qoffset_x) << where;
  EXPECT_EQ(a->qoffset_y, b->qoffset_y) << where;
  EXPECT_EQ(a->qoffset_z, b->qoffset_z) << where;
  EXPECT_EQ(a->qfac, b->qfac) << where;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      EXPECT_EQ(a->qto_xyz.m[r][c], b->qto_xyz.m[r][c]) << where << " qto_xyz " << r << c;
      EXPECT_EQ(a->sto_xyz.m[r][c], b->sto_xyz.m[r][c]) << where << " sto_xyz " << r << c;
    }
  }
  EXPECT_EQ(a->scl_slope, b->scl_slope) << where;
  EXPECT_EQ(a->scl_inter, b->scl_inter) << where;
  EXPECT_EQ(a->cal_min, b->cal_min) << where;
  EXPECT_EQ(a->cal_max, b->cal_max) << where;
  EXPECT_EQ(a->intent_code, b->intent_code) << where;
  EXPECT_EQ(a->intent_p1, b->intent_p1) << where;
  EXPECT_STREQ(a->intent_name, b->intent_name) << where;
  EXPECT_EQ(a->slice_code, b->slice_code) << where;
  EXPECT_EQ(a->slice_start, b->slice_start) << where;
  EXPECT_EQ(a->slice_end, b->slice_end) << where;
  EXPECT_EQ(a->slice_duration, b->slice_duration) << where;
  EXPECT_EQ(a->freq_dim, b->freq_dim) << where;
  EXPECT_EQ(a->phase_dim, b->phase_dim) << where;
  EXPECT_EQ(a->slice_dim, b->slice_dim) << where;
  EXPECT_STREQ(a->descrip, b->descrip) << where;
  EXPECT_STREQ(a->aux_file, b->aux_file) << where;
  ASSERT_EQ(a->num_ext, b->num_ext) << where;
  for (int i = 0; i < a->num_ext; ++i) {
    EXPECT_EQ(a->ext_list[i].ecode, b->ext_list[i].ecode) << where;
    ASSERT_EQ(a->ext_list[i].esize, b->ext_list[i].esize) << where;
    EXPECT_EQ(std::memcmp(a->ext_list[i].edata, b->ext_list[i].edata, a->ext_list[i].esize - 8), 0)
        << where;
  }
  ASSERT_EQ(a->nvox, b->nvox) << where;
  ASSERT_EQ(a->nbyper, b->nbyper) << where;
  EXPECT_EQ(std::memcmp(a->data, b->data, static_cast<size_t>(a->nvox * a->nbyper)), 0)
      << where << ": voxels differ";
}

}  // namespace v4d::testing

namespace v4d::testing {

const std::vector<RealNiftiFile>& real_nifti_files() {
  static const std::vector<RealNiftiFile> files = {
      {"example4d.nii.gz", false},          {"example_nifti2.nii.gz", false},
      {"functional.nii", false},            {"anatomical.nii", false},
      {"reoriented_anat_moved.nii", false}, {"resampled_anat_moved.nii", true},
      {"standard.nii.gz", false}};
  return files;
}

std::string real_file_test_name(const RealNiftiFile& file) {
  std::string name = file.name;
  for (char& c : name) c = std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return name;
}

void expect_real_file_round_trip(const std::filesystem::path& original, bool has_nan, const RoundTripCodec& codec) {
  const std::string name = original.filename().string();
  ASSERT_TRUE(std::filesystem::exists(original)) << original << " is missing: run conformance/data/fetch-real-data";
  ReadOptions read;
  read.allow_non_finite = has_nan;
  auto source = open_nifti(original, read);
  ASSERT_TRUE(source.ok()) << source.status().to_string();
  auto input = read_all(**source);
  ASSERT_TRUE(input.ok());
  TempDir dir;

  const auto lossless_path = dir / ("l" + codec.extension);
  ASSERT_TRUE(codec.encode(**input, lossless_path, -1).ok());
  auto decoded = codec.open(lossless_path);
  ASSERT_TRUE(decoded.ok()) << decoded.status().to_string();
  EXPECT_TRUE((*decoded)->info() == (*input)->info()) << "geometry and metadata survive";
  Volume v;
  for (uint32_t t = 0; t < (*input)->step_count(); ++t) {
    ASSERT_TRUE((*decoded)->read_step(t, v).ok());
    EXPECT_TRUE(v == (*input)->step(t)) << name << " step " << t;
  }
  const std::string back = "back-" + name;
  ASSERT_TRUE(write_nifti(**decoded, dir / back).ok());
  expect_same_nifti(original, dir / back);

  ErrorAccumulator range;
  for (uint32_t t = 0; t < (*input)->step_count(); ++t) (void)range.add((*input)->step(t), (*input)->step(t));
  const ErrorStats r = range.stats();
  const double requested = 0.01 * (r.ref_max - r.ref_min);
  const auto lossy_path = dir / ("q" + codec.extension);
  ASSERT_TRUE(std::isfinite(requested)) << "the value range ignores NaN";
  ASSERT_TRUE(codec.encode(**input, lossy_path, requested).ok());
  auto q = codec.open(lossy_path);
  ASSERT_TRUE(q.ok());
  const double bound = is_integer_voxel_type((*input)->info().type) ? std::floor(requested) : requested;
  if (has_nan) {  // NaN voxels come back bit for bit, the finite ones within the bound
    std::vector<Volume> steps, lossy;
    for (uint32_t t = 0; t < (*input)->step_count(); ++t) {
      steps.push_back((*input)->step(t));
      ASSERT_TRUE((*q)->read_step(t, v).ok());
      lossy.push_back(v);
    }
    expect_non_finite_kept(steps, lossy, bound);
    return;
  }
  for (uint32_t t = 0; t < (*input)->step_count(); ++t) {
    ASSERT_TRUE((*q)->read_step(t, v).ok());
    auto err = compare_volumes((*input)->step(t), v);
    ASSERT_TRUE(err.ok());
    EXPECT_LE(err->max_abs_error, bound) << name << " step " << t;
  }
}

}  // namespace v4d::testing

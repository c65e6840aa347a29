#include "render/camera.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace render {
namespace {

using v4d::ErrorCode;
using v4d::Status;

Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 add(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
Vec3 mul(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
Vec3 normalize(const Vec3& a) { return mul(a, 1.0 / std::sqrt(dot(a, a))); }
Vec3 mat_apply(const std::array<double, 9>& m, const Vec3& v) {
  return {m[0] * v[0] + m[1] * v[1] + m[2] * v[2], m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
          m[6] * v[0] + m[7] * v[1] + m[8] * v[2]};
}

bool invert3(const std::array<double, 9>& m, std::array<double, 9>& inv) {
  const double c0 = m[4] * m[8] - m[5] * m[7], c1 = m[5] * m[6] - m[3] * m[8], c2 = m[3] * m[7] - m[4] * m[6];
  const double det = m[0] * c0 + m[1] * c1 + m[2] * c2;
  double norm = 0;
  for (double v : m) norm = std::max(norm, std::abs(v));
  if (!std::isfinite(det) || std::abs(det) <= 1e-12 * norm * norm * norm) return false;
  const double r = 1.0 / det;
  inv = {c0 * r, (m[2] * m[7] - m[1] * m[8]) * r, (m[1] * m[5] - m[2] * m[4]) * r,
         c1 * r, (m[0] * m[8] - m[2] * m[6]) * r, (m[2] * m[3] - m[0] * m[5]) * r,
         c2 * r, (m[1] * m[6] - m[0] * m[7]) * r, (m[0] * m[4] - m[1] * m[3]) * r};
  return true;
}

double radians(double degrees) { return degrees * std::numbers::pi / 180.0; }

// Whether index point p lies in the volume domain [−½, d − ½) (spec §1).
bool in_domain(const std::array<float, 3>& p, v4d::Dims d) {
  const uint32_t dims[3] = {d.x, d.y, d.z};
  for (int a = 0; a < 3; ++a) {
    const float v = std::floor(p[a] + 0.5f);
    if (!(v >= 0.0f && v < static_cast<float>(dims[a]))) return false;
  }
  return true;
}

}  // namespace

Status Camera::validate() const {
  if (width == 0 || height == 0 || width > 16384 || height > 16384) {
    return Status(ErrorCode::kInvalidArgument, "camera: image size must be 1..16384 on each side");
  }
  if (!(std::isfinite(azimuth) && std::isfinite(elevation))) return Status(ErrorCode::kInvalidArgument, "camera: angles must be finite");
  if (!(std::isfinite(zoom) && zoom > 0)) return Status(ErrorCode::kInvalidArgument, "camera: zoom must be > 0");
  if (projection == Projection::kPerspective && !(fov_degrees > 0 && fov_degrees < 180)) {
    return Status(ErrorCode::kInvalidArgument, "camera: the field of view must be in (0, 180) degrees");
  }
  if (!(std::isfinite(sample_distance) && sample_distance >= 0)) {
    return Status(ErrorCode::kInvalidArgument, "camera: the sample distance must be ≥ 0 (0 = default)");
  }
  return Status();
}

v4d::Result<RayGeometry> RayGeometry::make(const Camera& camera, const v4d::VolumeInfo& info) {
  V4D_RETURN_IF_ERROR(camera.validate());
  RayGeometry g;
  g.camera_ = camera;
  g.dims_ = info.dims;
  const auto& m = info.voxel_to_world;
  g.jac_ = {m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2]};
  const auto& jac = g.jac_;
  g.translation_ = {m[0][3], m[1][3], m[2][3]};
  if (!invert3(jac, g.inv_)) return Status(ErrorCode::kInvalidArgument, "render: the voxel-to-world affine is singular");
  g.inv_t_ = {g.inv_[0], g.inv_[3], g.inv_[6], g.inv_[1], g.inv_[4], g.inv_[7], g.inv_[2], g.inv_[5], g.inv_[8]};

  auto to_world = [&](const Vec3& p) { return add(mat_apply(jac, p), g.translation_); };
  const Vec3 d = {double(info.dims.x), double(info.dims.y), double(info.dims.z)};
  g.centre_ = to_world({(d[0] - 1) / 2, (d[1] - 1) / 2, (d[2] - 1) / 2});
  double radius2 = 0;
  for (int corner = 0; corner < 8; ++corner) {
    const Vec3 p = {(corner & 1) ? d[0] - 0.5 : -0.5, (corner & 2) ? d[1] - 0.5 : -0.5, (corner & 4) ? d[2] - 0.5 : -0.5};
    const Vec3 w = sub(to_world(p), g.centre_);
    radius2 = std::max(radius2, dot(w, w));
  }
  g.radius_ = std::sqrt(radius2);
  g.min_spacing_ = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) g.min_spacing_ = std::min(g.min_spacing_, std::sqrt(jac[a] * jac[a] + jac[3 + a] * jac[3 + a] + jac[6 + a] * jac[6 + a]));
  g.delta_ = camera.sample_distance > 0 ? camera.sample_distance : g.min_spacing_ / 2;
  if (g.radius_ / g.delta_ > 1e6) return Status(ErrorCode::kInvalidArgument, "render: more than 10^6 samples per ray");

  const double az = radians(camera.azimuth), el = radians(camera.elevation);
  const Vec3 e = {std::cos(el) * std::sin(az), -std::cos(el) * std::cos(az), std::sin(el)};
  g.forward_ = mul(e, -1);
  Vec3 up_hint = {0, 0, 1};
  if (std::abs(dot(g.forward_, up_hint)) > 0.999999) up_hint = {0, 1, 0};
  g.up_ = normalize(sub(up_hint, mul(g.forward_, dot(up_hint, g.forward_))));
  g.right_ = cross(g.forward_, g.up_);
  const double short_side = std::min(camera.width, camera.height);
  g.scale_ = 2 * g.radius_ / (camera.zoom * short_side);
  if (camera.projection == Projection::kPerspective) {
    const double half = radians(camera.fov_degrees) / 2;
    g.eye_ = add(g.centre_, mul(e, g.radius_ / std::sin(half)));
    g.tan_step_ = 2 * std::tan(half) / (camera.zoom * short_side);
  }
  return g;
}

std::optional<std::array<double, 2>> RayGeometry::project(const Vec3& p) const {
  const Vec3 w = add(mat_apply(jac_, p), translation_);
  const double half_w = camera_.width / 2.0, half_h = camera_.height / 2.0;
  if (camera_.projection == Projection::kOrthographic) {
    const Vec3 r = sub(w, centre_);
    return std::array<double, 2>{dot(r, right_) / scale_ + half_w, half_h - dot(r, up_) / scale_};
  }
  const Vec3 r = sub(w, eye_);
  const double depth = dot(r, forward_);
  if (!(depth > 1e-9)) return std::nullopt;
  return std::array<double, 2>{dot(r, right_) / depth / tan_step_ + half_w, half_h - dot(r, up_) / depth / tan_step_};
}

double RayGeometry::sample_index(const Vec3& p) const {
  const Vec3 w = add(mat_apply(jac_, p), translation_);
  if (camera_.projection == Projection::kOrthographic) return dot(sub(w, centre_), forward_) / delta_;
  const Vec3 r = sub(w, eye_);
  return std::sqrt(dot(r, r)) / delta_;
}

RayGeometry::Ray RayGeometry::ray(uint32_t x, uint32_t y) const {
  const double a = (x + 0.5 - camera_.width / 2.0), b = (camera_.height / 2.0 - y - 0.5);
  Vec3 origin_world, direction;
  int32_t min_first;
  if (camera_.projection == Projection::kOrthographic) {
    origin_world = add(centre_, add(mul(right_, a * scale_), mul(up_, b * scale_)));
    direction = forward_;
    min_first = std::numeric_limits<int32_t>::min() / 2;
  } else {
    origin_world = eye_;
    direction = normalize(add(forward_, add(mul(right_, a * tan_step_), mul(up_, b * tan_step_))));
    min_first = 1;
  }
  const Vec3 p0 = mat_apply(inv_, sub(origin_world, translation_));
  const Vec3 step = mat_apply(inv_, mul(direction, delta_));
  Ray ray;
  for (int i = 0; i < 3; ++i) {
    ray.origin[i] = static_cast<float>(p0[i]);
    ray.step[i] = static_cast<float>(step[i]);
    ray.light[i] = static_cast<float>(-direction[i]);
  }
  // Slab intersection with the domain, widened by a sample, then tightened by the exact test.
  double t_in = -std::numeric_limits<double>::infinity(), t_out = std::numeric_limits<double>::infinity();
  const double hi[3] = {dims_.x - 0.5, dims_.y - 0.5, dims_.z - 0.5};
  for (int i = 0; i < 3; ++i) {
    if (std::abs(step[i]) < 1e-12) {
      if (p0[i] < -0.5 || p0[i] >= hi[i]) return ray;  // parallel to the slab and outside it
      continue;
    }
    double t0 = (-0.5 - p0[i]) / step[i], t1 = (hi[i] - p0[i]) / step[i];
    if (t0 > t1) std::swap(t0, t1);
    t_in = std::max(t_in, t0);
    t_out = std::min(t_out, t1);
  }
  if (!(t_in <= t_out)) return ray;
  int32_t first = static_cast<int32_t>(std::max<double>(std::floor(t_in) - 1, min_first));
  int32_t last = static_cast<int32_t>(std::ceil(t_out) + 1);
  first = std::max(first, min_first);
  while (first <= last && !in_domain(sample_point(ray, first), dims_)) ++first;
  while (last >= first && !in_domain(sample_point(ray, last), dims_)) --last;
  ray.first = first;
  ray.last = last;
  return ray;
}

}  // namespace render

// The reference camera (spec/rendering.md §2): orbit around the volume's world centre by azimuth
// and elevation, orthographic or perspective, and the sample lattice along each ray.
#ifndef RENDER_CAMERA_H_
#define RENDER_CAMERA_H_

#include <array>
#include <cstdint>
#include <optional>

#include "v4d/status.h"
#include "v4d/volume.h"

namespace render {

enum class Projection : uint8_t { kOrthographic, kPerspective };

struct Camera {
  uint32_t width = 512, height = 512;
  double azimuth = 30, elevation = 20;  // degrees
  double zoom = 1;                      // > 0
  Projection projection = Projection::kOrthographic;
  double fov_degrees = 30;              // perspective: vertical field of view, (0, 180)
  double sample_distance = 0;           // world units; 0 = half the smallest voxel spacing
  v4d::Status validate() const;
  friend bool operator==(const Camera&, const Camera&) = default;
};

using Vec3 = std::array<double, 3>;

// Everything a ray caster needs for one camera and one volume geometry: the rays of every pixel
// in index space and the world-space frames for shading.
class RayGeometry {
 public:
  // Fails (kInvalidArgument) for a bad camera or a singular voxel-to-world affine.
  static v4d::Result<RayGeometry> make(const Camera& camera, const v4d::VolumeInfo& info);

  struct Ray {
    std::array<float, 3> origin;  // index-space point of sample 0
    std::array<float, 3> step;    // index-space step between samples
    std::array<float, 3> light;   // world-space unit vector towards the eye (l = h)
    int32_t first = 0, last = -1; // samples first..last may lie in the volume domain (none if last < first)
  };
  // The ray of pixel (x, y): sample n at origin + n·step.
  Ray ray(uint32_t x, uint32_t y) const;

  const Camera& camera() const { return camera_; }
  double sample_distance() const { return delta_; }      // world units
  double min_spacing() const { return min_spacing_; }    // smallest world length of a voxel axis
  // J⁻ᵀ, row-major: index-space gradient → world-space gradient.
  const std::array<double, 9>& gradient_to_world() const { return inv_t_; }
  v4d::Dims dims() const { return dims_; }
  // Where index-space point p lands on the image, in continuous pixel coordinates (pixel (x, y)
  // covers [x, x + 1) × [y, y + 1)); nullopt when p is not in front of a perspective eye.
  std::optional<std::array<double, 2>> project(const Vec3& p) const;
  // The ray parameter, in samples, at which a ray through index-space point p meets it:
  // orthographic rays at p's depth from the image plane, perspective ones at its distance from
  // the eye (exact arithmetic; sample points differ from it by float rounding).
  double sample_index(const Vec3& p) const;

  // Index-space point of sample n of `ray`: the one expression every code path uses, so that
  // block-wise and monolithic rendering take bit-identical sample points.
  static std::array<float, 3> sample_point(const Ray& ray, int32_t n) {
    const float t = static_cast<float>(n);
    return {ray.origin[0] + t * ray.step[0], ray.origin[1] + t * ray.step[1], ray.origin[2] + t * ray.step[2]};
  }

 private:
  Camera camera_;
  v4d::Dims dims_;
  std::array<double, 9> jac_{};    // J
  std::array<double, 9> inv_{};    // J⁻¹
  std::array<double, 9> inv_t_{};  // J⁻ᵀ
  Vec3 translation_{};             // of the affine
  Vec3 centre_{}, forward_{}, up_{}, right_{}, eye_{};
  double scale_ = 1, tan_step_ = 0, delta_ = 1, min_spacing_ = 1, radius_ = 1;
};

}  // namespace render

#endif  // RENDER_CAMERA_H_

#include "render/camera.h"

#include <cmath>

#include <gtest/gtest.h>

namespace render {
namespace {

v4d::VolumeInfo cube_info(uint32_t n) {
  v4d::VolumeInfo info;
  info.dims = {n, n, n};
  return info;
}

TEST(RayGeometry, CentrePixelRayCrossesTheVolumeCentre) {
  Camera camera;
  camera.width = camera.height = 64;
  camera.azimuth = 0;
  camera.elevation = 0;
  auto g = RayGeometry::make(camera, cube_info(33));
  ASSERT_TRUE(g.ok());
  // Pixel (31.5, 31.5) is not a pixel centre; rays of pixels 31 and 32 straddle the centre.
  const auto r = g->ray(32, 32);
  // Looking along +y: the step is along index +y only, one half voxel.
  EXPECT_NEAR(r.step[0], 0, 1e-6);
  EXPECT_NEAR(r.step[1], 0.5, 1e-6);
  EXPECT_NEAR(r.step[2], 0, 1e-6);
  // Sample 0 lies on the plane through the centre.
  EXPECT_NEAR(r.origin[1], 16, 1e-4);
  ASSERT_LE(r.first, r.last);
  // Samples first..last are exactly those in the domain [−½, 32.5).
  EXPECT_GE(RayGeometry::sample_point(r, r.first)[1], -0.5f);
  EXPECT_LT(RayGeometry::sample_point(r, r.first - 1)[1], -0.5f);
  EXPECT_LT(RayGeometry::sample_point(r, r.last)[1], 32.5f);
  EXPECT_GE(RayGeometry::sample_point(r, r.last + 1)[1], 32.5f);
}

TEST(RayGeometry, ProjectionInvertsTheRays) {
  for (Projection projection : {Projection::kOrthographic, Projection::kPerspective}) {
    Camera camera;
    camera.width = 80;
    camera.height = 60;
    camera.projection = projection;
    camera.zoom = 1.3;
    v4d::VolumeInfo info;
    info.dims = {40, 30, 20};
    info.voxel_to_world = v4d::scaling_affine({0.8, 1.0, 2.5});
    auto g = RayGeometry::make(camera, info);
    ASSERT_TRUE(g.ok());
    for (uint32_t y : {0u, 17u, 59u}) {
      for (uint32_t x : {0u, 40u, 79u}) {
        const auto r = g->ray(x, y);
        const auto p = RayGeometry::sample_point(r, 37);
        const auto q = g->project({p[0], p[1], p[2]});
        ASSERT_TRUE(q.has_value());
        EXPECT_NEAR((*q)[0], x + 0.5, 1e-3);
        EXPECT_NEAR((*q)[1], y + 0.5, 1e-3);
      }
    }
  }
}

TEST(RayGeometry, RejectsBadCamerasAndSingularAffines) {
  Camera camera;
  camera.zoom = 0;
  EXPECT_FALSE(RayGeometry::make(camera, cube_info(8)).ok());
  camera = Camera{};
  camera.projection = Projection::kPerspective;
  camera.fov_degrees = 180;
  EXPECT_FALSE(RayGeometry::make(camera, cube_info(8)).ok());
  auto info = cube_info(8);
  info.voxel_to_world[2][2] = 0;
  EXPECT_FALSE(RayGeometry::make(Camera{}, info).ok());
}

}  // namespace
}  // namespace render

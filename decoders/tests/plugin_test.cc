// A renderer from outside the library plugs in by name and renders brick frames.
#include <gtest/gtest.h>

#include "render/renderer.h"
#include "xray_renderer.h"

namespace {

TEST(RendererPlugin, XrayRegistersAndRenders) {
  xray::register_xray_renderer();
  const auto names = render::renderer_names();
  EXPECT_NE(std::find(names.begin(), names.end(), "xray"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "raycast"), names.end());
  auto renderer = render::make_renderer("xray");
  ASSERT_TRUE(renderer.ok());
  EXPECT_EQ((*renderer)->name(), "xray");

  // A dense ball in an empty cube: the centre pixel darkens most (shows brightest).
  v4d::VolumeInfo info;
  info.dims = {24, 24, 24};
  info.type = v4d::VoxelType::kU8;
  v4d::Volume volume(info.dims, info.type);
  for (uint32_t z = 0; z < 24; ++z)
    for (uint32_t y = 0; y < 24; ++y)
      for (uint32_t x = 0; x < 24; ++x) {
        const double r2 = (x - 11.5) * (x - 11.5) + (y - 11.5) * (y - 11.5) + (z - 11.5) * (z - 11.5);
        volume.voxels<uint8_t>()[volume.index(x, y, z)] = r2 < 64 ? 200 : 0;
      }
  render::RenderSettings s;
  s.camera.width = s.camera.height = 32;
  s.tf = *render::preset_transfer_function("grey", 0, 255);
  auto image = (*renderer)->render_volume(volume, info, s);
  ASSERT_TRUE(image.ok()) << image.status().to_string();
  EXPECT_GT(image->at(16, 16)[0], 0.3f);
  EXPECT_EQ(image->at(0, 0)[0], 0.0f);
  EXPECT_FALSE(render::make_renderer("nope").ok());
}

}  // namespace

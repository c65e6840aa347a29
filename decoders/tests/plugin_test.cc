// Renderers from outside the library: plugins loaded at run time (render/plugin_loader.h), the
// xray plugin of the build tree and small broken ones (plugins/*.cc). The registry is one per
// process, so each test works on files of its own, copied into a fresh folder.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "render/plugin_loader.h"
#include "render/renderer.h"

namespace {
namespace fs = std::filesystem;

// A fresh folder holding `files` (source path, name in the folder), removed afterwards.
class PluginFolder {
 public:
  explicit PluginFolder(const std::string& name) {
    static int made = 0;  // a folder of its own each time, even when a test repeats in one process
    path_ = fs::temp_directory_path() /
            ("v4d-plugin-test-" + std::to_string(getpid()) + "-" + name + "-" + std::to_string(made++));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~PluginFolder() { fs::remove_all(path_); }
  fs::path copy(const fs::path& from, const std::string& name) const {
    fs::copy_file(from, path_ / name);
    return path_ / name;
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

fs::path test_plugin(const std::string& name) { return fs::path(V4D_TEST_PLUGIN_DIR) / (name + ".so"); }

std::string plugin_of(const std::string& renderer) {
  for (const auto& r : render::registered_renderers()) {
    if (r.name == renderer) return r.plugin;
  }
  return "(none)";
}

TEST(RendererPlugin, given_the_build_plugin_folder_expect_xray_from_its_file_rendering_a_ball) {
  const auto problems = render::load_renderer_plugins({V4D_BUILD_PLUGIN_DIR});
  for (const auto& p : problems) ADD_FAILURE() << p.file << ": " << p.reason;
  EXPECT_EQ(plugin_of("xray"), (fs::path(V4D_BUILD_PLUGIN_DIR) / "xray.so").string());
  EXPECT_EQ(plugin_of("raycast"), "");
  auto renderer = render::make_renderer("xray");
  ASSERT_TRUE(renderer.ok()) << renderer.status().to_string();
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

TEST(RendererPlugin, given_broken_plugins_expect_each_file_named_with_its_reason_in_name_order) {
  PluginFolder folder("broken");
  std::ofstream(folder.path() / "empty.so").flush();
  folder.copy(test_plugin("no_table"), "no_table.so");
  folder.copy(test_plugin("wrong_version"), "wrong_version.so");
  folder.copy(test_plugin("registration_throws"), "throws.so");
  folder.copy(test_plugin("registration_fails"), "fails.so");
  std::ofstream(folder.path() / "README").flush();  // not *.so: not looked at
  fs::create_directories(folder.path() / "folder.so");
  const auto problems = render::load_renderer_plugins({folder.path(), folder.path() / "missing"});
  ASSERT_EQ(problems.size(), 5u);
  const char* want[][2] = {{"empty.so", "not a loadable shared library"},
                           {"fails.so", "its registration failed: needs a GPU"},
                           {"no_table.so", "exports no v4d_renderer_plugin table"},
                           {"throws.so", "its registration threw: out of licences"},
                           {"wrong_version.so", "built against renderer plugin API version 2, this program has version 1"}};
  for (size_t i = 0; i < problems.size(); ++i) {
    EXPECT_EQ(problems[i].file, folder.path() / want[i][0]);
    EXPECT_NE(problems[i].reason.find(want[i][1]), std::string::npos) << problems[i].reason;
  }
  // A plugin that failed leaves none of the renderers it added before failing.
  EXPECT_EQ(render::make_renderer("half").status().code(), v4d::ErrorCode::kNotFound);
  EXPECT_EQ(render::make_renderer("half-failed").status().code(), v4d::ErrorCode::kNotFound);
  // Files seen once are not tried again.
  EXPECT_TRUE(render::load_renderer_plugins({folder.path()}).empty());
}

TEST(RendererPlugin, given_a_name_held_already_expect_the_first_holder_kept_and_both_files_named) {
  if (plugin_of("clash") != "(none)") GTEST_SKIP() << "'clash' is held from an earlier run in this process";
  PluginFolder first("first"), second("second");
  const auto a = first.copy(test_plugin("clash"), "b_clash.so");
  const auto b = second.copy(test_plugin("clash"), "a_clash.so");
  const auto problems = render::load_renderer_plugins({first.path(), second.path()});
  ASSERT_EQ(problems.size(), 3u);
  // Folders in path order, whatever the file names: b_clash.so is first.
  EXPECT_EQ(problems[0].file, a);
  EXPECT_NE(problems[0].reason.find("'raycast' is registered already, from built into the program"), std::string::npos);
  EXPECT_EQ(problems[1].file, b);
  EXPECT_EQ(problems[2].file, b);
  EXPECT_NE(problems[2].reason.find("'clash' is registered already, from " + a.string()), std::string::npos)
      << problems[2].reason;
  EXPECT_EQ(plugin_of("clash"), a.string());
  EXPECT_EQ(plugin_of("raycast"), "");
  EXPECT_TRUE(render::make_renderer("clash").ok());
}

TEST(RendererPlugin, given_V4D_PLUGIN_PATH_expect_its_folders_first_then_the_build_tree_then_the_installed_folder) {
  ASSERT_EQ(setenv("V4D_PLUGIN_PATH", "/a::/b/c:", 1), 0);
  const auto folders = render::plugin_folders();
  unsetenv("V4D_PLUGIN_PATH");
  // This test runs from the build tree, so its plugin folder is looked in.
  const std::vector<fs::path> want{"/a", "/b/c", V4D_BUILD_PLUGIN_DIR, V4D_INSTALLED_PLUGIN_DIR};
  EXPECT_EQ(folders, want);
}

}  // namespace

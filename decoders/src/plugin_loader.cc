#include "render/plugin_loader.h"

#include <dlfcn.h>

#include <algorithm>
#include <cstdlib>
#include <exception>
#include <mutex>
#include <set>
#include <system_error>
#include <utility>

#include "render/renderer_plugin.h"
#include "renderer_registry.h"

// What a plugin's registration adds, kept apart until it returns: a plugin that fails leaves no
// renderer behind, however far it got.
struct v4d_renderer_registry {
  std::vector<std::pair<std::string, render::RendererFactory>> added;
  std::string failure;
};

namespace render {
namespace fs = std::filesystem;

v4d::Status add_renderer(v4d_renderer_registry* registry, std::string name, RendererFactory factory) {
  V4D_RETURN_ERROR_IF(registry == nullptr, v4d::ErrorCode::kInvalidArgument, "add_renderer: no registry");
  V4D_RETURN_ERROR_IF(name.empty() || !factory, v4d::ErrorCode::kInvalidArgument, "add_renderer: a renderer needs a name and a factory");
  for (const auto& [taken, f] : registry->added) {
    V4D_RETURN_ERROR_IF(taken == name, v4d::ErrorCode::kInvalidArgument, "add_renderer: '" + name + "' added twice");
  }
  registry->added.emplace_back(std::move(name), std::move(factory));
  return v4d::Status();
}

void registration_failed(v4d_renderer_registry* registry, const v4d::Status& reason) {
  if (registry) registry->failure = reason.message();
}

namespace {

// The folder of the running program, empty where /proc does not say.
fs::path program_folder() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

// True when `path` lies in `folder` or below it.
bool lies_in(const fs::path& path, const fs::path& folder) {
  const auto [end, unused] = std::mismatch(folder.begin(), folder.end(), path.begin(), path.end());
  return !folder.empty() && end == folder.end();
}

// The *.so files of `folder`, sorted by name; none when it is not a readable folder.
std::vector<fs::path> plugin_files(const fs::path& folder) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (entry.path().extension() == ".so" && !entry.is_directory(ec)) files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end(), [](const fs::path& a, const fs::path& b) { return a.filename() < b.filename(); });
  return files;
}

// Runs the plugin's registration, which may throw (an exception is no way out of a C function,
// but a plugin may not know it). The reason on failure, empty on success.
std::string run_registration(const v4d_renderer_plugin_info& plugin, v4d_renderer_registry& registry) {
  if (plugin.register_renderers == nullptr) return "its v4d_renderer_plugin table has no registration function";
  try {
    const int result = plugin.register_renderers(&registry);
    if (result == 0) return {};
    return "its registration failed: " + (registry.failure.empty() ? "it returned " + std::to_string(result) : registry.failure);
  } catch (const std::exception& e) {
    return std::string("its registration threw: ") + e.what();
  } catch (...) {
    return "its registration threw";
  }
}

// Loads one plugin file; the problems it has (several where more than one of its names is held).
std::vector<PluginProblem> load_plugin(const fs::path& file) {
  // RTLD_NOW: a symbol the program lacks fails here, with its name, not in the middle of a render.
  void* handle = dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) {
    // dlerror() starts with the file name, which the problem names already.
    const char* error = dlerror();
    std::string why = error ? error : "dlopen failed";
    if (why.starts_with(file.string() + ": ")) why.erase(0, file.string().size() + 2);
    return {{file, "not a loadable shared library: " + why}};
  }
  const auto* plugin = static_cast<const v4d_renderer_plugin_info*>(dlsym(handle, V4D_RENDERER_PLUGIN_SYMBOL));
  if (plugin == nullptr) {
    dlclose(handle);
    return {{file, "not a v4d renderer plugin: it exports no " V4D_RENDERER_PLUGIN_SYMBOL " table"}};
  }
  if (plugin->api_version != V4D_RENDERER_PLUGIN_API_VERSION) {
    const std::string reason = "built against renderer plugin API version " + std::to_string(plugin->api_version) +
                               ", this program has version " + std::to_string(V4D_RENDERER_PLUGIN_API_VERSION) +
                               ": rebuild the plugin against this v4d";
    dlclose(handle);
    return {{file, reason}};
  }
  // From here the plugin's code has run, and whatever it made may live on: it stays loaded.
  v4d_renderer_registry registry;
  if (std::string failure = run_registration(*plugin, registry); !failure.empty()) return {{file, failure}};
  std::vector<PluginProblem> problems;
  for (auto& [name, factory] : registry.added) {
    if (auto holder = register_plugin_renderer(name, std::move(factory), file.string())) {
      problems.push_back({file, "renderer '" + name + "' is registered already, from " + *holder + "; the first one is kept"});
    }
  }
  return problems;
}

}  // namespace

std::vector<fs::path> plugin_folders() {
  std::vector<fs::path> folders;
  if (const char* path = std::getenv("V4D_PLUGIN_PATH")) {
    std::string list = path;
    for (size_t start = 0; start <= list.size();) {
      size_t end = list.find(':', start);
      if (end == std::string::npos) end = list.size();
      if (end > start) folders.emplace_back(list.substr(start, end - start));
      start = end + 1;
    }
  }
  // An installed program must not pick up plugins of a build tree it was once built in.
  std::error_code ec;
  if (lies_in(program_folder(), fs::weakly_canonical(V4D_BUILD_TREE, ec))) folders.emplace_back(V4D_BUILD_PLUGIN_DIR);
  folders.emplace_back(V4D_INSTALLED_PLUGIN_DIR);
  return folders;
}

std::vector<PluginProblem> load_renderer_plugins(const std::vector<fs::path>& folders) {
  static std::mutex mutex;
  static std::set<fs::path> loaded;  // canonical paths: a folder named twice loads its files once
  std::lock_guard lock(mutex);
  std::vector<PluginProblem> problems;
  for (const fs::path& folder : folders) {
    for (const fs::path& file : plugin_files(folder)) {
      std::error_code ec;
      const fs::path canonical = fs::canonical(file, ec);
      if (ec) {
        problems.push_back({file, "cannot be read: " + ec.message()});
        continue;
      }
      if (!loaded.insert(canonical).second) continue;
      auto found = load_plugin(file);
      problems.insert(problems.end(), std::make_move_iterator(found.begin()), std::make_move_iterator(found.end()));
    }
  }
  return problems;
}

}  // namespace render

// Loading renderer plugins (render/renderer_plugin.h) into this program's renderer registry, for
// programs that offer renderers by name (`v4d render --renderer NAME`). The program must export
// its symbols to the plugins (CMake's ENABLE_EXPORTS), since a plugin links none of v4d itself.
#ifndef RENDER_PLUGIN_LOADER_H_
#define RENDER_PLUGIN_LOADER_H_

#include <filesystem>
#include <string>
#include <vector>

namespace render {

// A plugin file that could not be used, and why.
struct PluginProblem {
  std::filesystem::path file;
  std::string reason;
};

// Where plugins are looked for, in order: the folders of V4D_PLUGIN_PATH (colon-separated, empty
// entries skipped); then, for a program run from v4d's build tree, the build tree's plugin folder
// (beside the v4d tool), so that it works uninstalled; then the installed one (LIBDIR/v4d/plugins).
std::vector<std::filesystem::path> plugin_folders();

// Loads the plugins of `folders`: every file whose name ends in ".so", folders in order and the
// files of each sorted by name, so that the order never depends on the file system. A folder that
// does not exist is skipped, and so is a file loaded already (by this call or an earlier one).
// Returns the files that could not be used, each with its reason: not a shared library, no
// v4d_renderer_plugin table, another API version, a registration that failed or threw (none of
// that plugin's renderers is kept). A renderer name held already, by the program or a file loaded
// before, stays with its first holder: the later file's renderer is a problem naming both files.
// Loaded plugins stay loaded until the program ends (their renderers' code lives there).
std::vector<PluginProblem> load_renderer_plugins(const std::vector<std::filesystem::path>& folders);

}  // namespace render

#endif  // RENDER_PLUGIN_LOADER_H_

// A plugin built against another renderer plugin API version: the loader must refuse it before
// calling its registration, which would fail the test.
#include <cstdlib>

#include "render/renderer_plugin.h"

namespace {
int register_nothing(v4d_renderer_registry*) { std::abort(); }
}  // namespace

extern "C" __attribute__((visibility("default"))) const v4d_renderer_plugin_info v4d_renderer_plugin{
    V4D_RENDERER_PLUGIN_API_VERSION + 1, register_nothing};

// A shared library that is no renderer plugin: it exports something, but no v4d_renderer_plugin.
extern "C" __attribute__((visibility("default"))) int v4d_something_else() { return 1; }

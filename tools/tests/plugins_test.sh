#!/usr/bin/env bash
# End-to-end tests of renderer plugins: `v4d render --renderer NAME` through a plugin loaded at
# run time, `--list-renderers`, and plugins that cannot be used.
# usage: plugins_test.sh V4D_BINARY CASE TEST_PLUGIN_DIR GOLDEN_DIR
#   TEST_PLUGIN_DIR: the broken and odd plugins of decoders/tests/plugins; GOLDEN_DIR: images the
#   xray renderer gave when it was linked into the tool (tools/tests/data).
set -uo pipefail
v4d=$1
case_name=$2
test_plugins=$3
golden=$4
source "$(dirname "${BASH_SOURCE[0]}")/cli_lib.sh"
unset V4D_PLUGIN_PATH
build_plugins=$(dirname "$v4d")/plugins
# The golden images: step 2 of a small vessels phantom, auto TF, 48x40.
xray_render() { "$v4d" render vessels --phantom-size 32,32,16,4 --time 2 --renderer xray --size 48x40 --quiet "$@"; }

case $case_name in
  xray_plugin_renders_as_the_linked_renderer_did)
    # Not linked: no xray code in the tool, its plugin in the build tree's folder.
    ! nm -C "$v4d" | grep -q 'xray::' || fail "the tool holds xray code"
    [[ -f $build_plugins/xray.so ]] || fail "no $build_plugins/xray.so"
    expect_exit 0 xray_render --out xray.png
    expect_exit 0 xray_render --out xray.exr
    # Equal bit for bit: the PNG bytes, and the EXR's 32-bit float pixels (one OpenEXR writes
    # the same bytes for the same pixels).
    cmp xray.png "$golden/xray_vessels_t2.png" || fail "the PNG differs from the linked renderer's"
    cmp xray.exr "$golden/xray_vessels_t2.exr" || fail "the EXR differs from the linked renderer's"
    ;;
  list_renderers_names_each_and_its_file)
    expect_exit 0 "$v4d" render --list-renderers
    expect_in '^raycast  *built-in  *(the v4d tool)$' out
    expect_in "^xray  *plugin  *$build_plugins/xray.so\$" out
    [[ ! -s err ]] || { cat err >&2; fail "messages on stderr"; }
    expect_exit 0 "$v4d" render --list-renderers -v
    expect_in "plugin folder $build_plugins" err
    # A folder of V4D_PLUGIN_PATH comes before the build tree's: its copy holds the name, and the
    # later one is reported naming both files.
    mkdir first && cp "$build_plugins/xray.so" first/xray.so
    V4D_PLUGIN_PATH=$PWD/missing::$PWD/first expect_exit 1 "$v4d" render --list-renderers
    expect_in "^xray  *plugin  *$PWD/first/xray.so\$" out
    expect_in "plugin $build_plugins/xray.so: renderer 'xray' is registered already, from $PWD/first/xray.so; the first one is kept" err
    expect_exit 2 "$v4d" render --list-renderers in.mvd
    expect_exit 0 "$v4d" render --help
    expect_in 'V4D_PLUGIN_PATH' out
    expect_in '--list-renderers' out
    ;;
  broken_plugins_are_named_and_skipped)
    mkdir broken
    : >broken/empty.so
    cp "$test_plugins/no_table.so" broken/no_table.so
    cp "$test_plugins/wrong_version.so" broken/wrong_version.so
    cp "$test_plugins/registration_throws.so" broken/throws.so
    cp "$test_plugins/registration_fails.so" broken/fails.so
    cp "$test_plugins/clash.so" broken/clash.so
    export V4D_PLUGIN_PATH=$PWD/broken
    expect_exit 1 "$v4d" render --list-renderers
    expect_in "plugin $PWD/broken/empty.so: not a loadable shared library: file too short" err
    expect_in "plugin $PWD/broken/no_table.so: not a v4d renderer plugin: it exports no v4d_renderer_plugin table" err
    expect_in "plugin $PWD/broken/wrong_version.so: built against renderer plugin API version 2, this program has version 1: rebuild the plugin" err
    expect_in "plugin $PWD/broken/throws.so: its registration threw: out of licences" err
    expect_in "plugin $PWD/broken/fails.so: its registration failed: needs a GPU" err
    expect_in "plugin $PWD/broken/clash.so: renderer 'raycast' is registered already, from built into the program" err
    [[ $(grep -c '^v4d render: plugin ' err) == 6 ]] || { cat err >&2; fail "not six problems"; }
    # Files in name order.
    [[ $(grep -o '^v4d render: plugin [^:]*' err | sed 's#.*/##' | tr '\n' ' ') == "clash.so empty.so fails.so no_table.so throws.so wrong_version.so " ]] ||
      { cat err >&2; fail "problems not in file-name order"; }
    expect_in "^xray  *plugin" out
    expect_in "^clash  *plugin  *$PWD/broken/clash.so\$" out
    expect_not_in '^half' out
    # A render through a working plugin still works, the broken ones reported; what a failed
    # registration added before failing is gone.
    expect_exit 0 xray_render --out xray.png
    expect_in "throws.so: its registration threw" err
    cmp xray.png "$golden/xray_vessels_t2.png" || fail "the PNG differs beside broken plugins"
    expect_exit 1 "$v4d" render vessels --phantom-size 16,16,8,2 --time 0 --renderer half --size 8x8 --out half.png
    expect_in "no renderer named 'half' (known: clash, raycast, xray; see v4d render --list-renderers)" err
    # The built-in ray-caster loads no plugin, so broken ones say nothing.
    expect_exit 0 "$v4d" render vessels --phantom-size 16,16,8,2 --time 0 --size 8x8 --out plain.png --quiet
    [[ ! -s err ]] || { cat err >&2; fail "a plain render reported plugins"; }
    ;;
  *) fail "unknown case $case_name" ;;
esac
echo "PASS: $case_name"

# What the v4d command-line tests share: a fresh working folder, and checks of a command's exit
# status and output. Sourced by cli_test.sh, conventions_test.sh and view_test.sh.
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1

fail() { echo "FAIL: $*" >&2; exit 1; }
# expect_exit CODE CMD...: runs CMD, checks its exit status, keeps stdout/stderr in out/err.
expect_exit() {
  local want=$1; shift
  "$@" >out 2>err
  local got=$?
  [[ $got == "$want" ]] || { cat out err >&2; fail "'$*' exited $got, expected $want"; }
}
expect_in() { grep -q -- "$1" "$2" || { cat "$2" >&2; fail "'$1' not in $2"; }; }
expect_not_in() { ! grep -q -- "$1" "$2" || { cat "$2" >&2; fail "'$1' in $2"; }; }
# No hidden temporary file of an atomic write is left in the working folder.
expect_no_temporaries() {
  local left
  left=$(find . -name '.v4d-*')
  [[ -z $left ]] || fail "temporary files left behind: $left"
}

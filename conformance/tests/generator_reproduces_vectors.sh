#!/usr/bin/env bash
# The generator, run into a scratch folder, must write exactly the checked-in vector set: vectors,
# manifests, transfer functions, coverage table. Reference PNGs are compared by the runner
# against its own rendering within spec/rendering.md's tolerance instead (a PNG encoder may pack
# the same pixels differently).
set -euo pipefail
generator=$1 vectors=$2 scratch=$3
rm -rf "$scratch"
"$generator" generate "$scratch" --no-images >/dev/null
if ! diff -r --exclude='*.png' "$vectors" "$scratch"; then
  echo "the generator no longer writes the checked-in vectors: a format or encoder change must regenerate" >&2
  echo "them on purpose (v4d-conformance generate conformance/vectors) in the same commit" >&2
  exit 1
fi
echo "vector set reproduced: $(find "$scratch" -type f | wc -l) files"

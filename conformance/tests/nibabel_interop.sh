#!/usr/bin/env bash
# Interoperability: a sequence encoded as MVD or DLLO (lossless, and max-abs 1 %) and decoded back
# to NIfTI must open in nibabel (Debian's python3-nibabel, the reader most users have) with the
# original's shape, affine, zooms, scaling and — lossless — the same stored voxels; lossy voxels
# within the bound.
# usage: nibabel_interop.sh V4D_BINARY REAL_DATA_DIR
set -euo pipefail
v4d=$1
data=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
python=/usr/bin/python3  # Debian's interpreter, where python3-nibabel lives
$python -c 'import nibabel' 2>/dev/null || { echo "FAIL: python3-nibabel missing (scripts/bootstrap)" >&2; exit 1; }

compare() {  # compare ORIGINAL DECODED MAX_ABS
  $python - "$1" "$2" "$3" <<'PY'
import sys
import nibabel as nib
import numpy as np
original, decoded, bound = nib.load(sys.argv[1]), nib.load(sys.argv[2]), float(sys.argv[3])
a, b = np.asanyarray(original.dataobj), np.asanyarray(decoded.dataobj)
assert a.shape == b.shape, (a.shape, b.shape)
assert a.dtype == b.dtype, (a.dtype, b.dtype)
assert np.array_equal(original.affine, decoded.affine), (original.affine, decoded.affine)
assert original.header.get_zooms() == decoded.header.get_zooms(), (original.header.get_zooms(), decoded.header.get_zooms())
assert original.header.get_slope_inter() == decoded.header.get_slope_inter()
err = np.max(np.abs(a.astype(np.float64) - b.astype(np.float64)))
assert err <= bound, (err, bound)
if bound == 0:
    assert np.array_equal(a, b)
PY
}

n=0
for input in "$data/example4d.nii.gz" "$data/functional.nii"; do
  [[ -f $input ]] || { echo "FAIL: $input missing (conformance/data/fetch-real-data)" >&2; exit 1; }
  range=$("$v4d" metrics "$input" "$input" | awk '/^reference range/ { print $5 - $3 }')
  bound=$(awk -v r="$range" 'BEGIN { b = int(0.01 * r); print (b < 1 ? 1 : b) }')
  for format in mvd dllo; do
    # Fresh names for every write: v4d refuses to overwrite a file without --force.
    x=$n-x.$format q=$n-q.$format
    "$v4d" encode "$input" "$x" --lossless --quiet > /dev/null
    "$v4d" decode "$x" "$n-back.nii.gz" > /dev/null
    compare "$input" "$n-back.nii.gz" 0 || { echo "FAIL: $input through $format, lossless" >&2; exit 1; }
    "$v4d" encode "$input" "$q" --max-error "$bound" --quiet > /dev/null
    "$v4d" decode "$q" "$n-back.nii" > /dev/null
    compare "$input" "$n-back.nii" "$bound" || { echo "FAIL: $input through $format, max-abs $bound" >&2; exit 1; }
    n=$((n + 2))
  done
done
echo "PASS: $n decoded files open in nibabel as their originals do"

#!/usr/bin/python3
"""Real-data walk: every NIfTI file (.nii, .nii.gz, .hdr/.img) of the test data that Debian's
python3-nibabel and python3-dipy ship either round-trips through v4d or is refused with a
message that names the reason.

A round trip is `v4d encode --lossless` to .mvd and to .dllo, then `v4d decode` of each back to
.nii; nibabel (Debian's, in /usr/bin/python3) must then see the original's shape, data type,
stored voxels (bit for bit, NaN included), affine, zooms, scaling and qform/sform codes and
matrices. A refusal is a non-zero exit with a message that names what nibabel sees as the
reason: the voxel type (int8, int64, complex, RGB ... by its NIfTI name), CIFTI, a missing
.img, or non-finite voxels. Anything else fails the walk: a crash or abort, a refusal with
another message, a round trip that differs.

Prints one table line per file; exits 1 if any file failed.

usage: real_data_walk.py V4D_BINARY [DATA_DIR ...]
       (default: the nibabel and dipy test data folders of the installed packages)
"""
import os
import re
import subprocess
import sys
import tempfile

try:
    import nibabel as nib
    import numpy as np
except ImportError:
    sys.exit("FAIL: python3-nibabel missing (run scripts/bootstrap)")

NIFTI_ENDINGS = (".nii", ".nii.gz", ".hdr")
# The NIfTI names libnifti gives the data types, as v4d's refusals quote them.
NIFTI_TYPE_NAMES = {
    "int8": "INT8", "uint8": "UINT8", "int16": "INT16", "uint16": "UINT16", "int32": "INT32",
    "uint32": "UINT32", "int64": "INT64", "uint64": "UINT64", "float32": "FLOAT32",
    "float64": "FLOAT64", "float128": "FLOAT128", "complex64": "COMPLEX64",
    "complex128": "COMPLEX128", "complex256": "COMPLEX256",
}
SUPPORTED = {"uint8", "int16", "uint16", "int32", "uint32", "float32", "float64"}


def default_data_dirs():
    dirs = [os.path.join(os.path.dirname(nib.__file__), "tests", "data")]
    try:
        import dipy  # noqa: F401  (only its folder is needed)
    except ImportError:
        sys.exit("FAIL: python3-dipy missing (run scripts/bootstrap)")
    dirs.append(os.path.join(os.path.dirname(dipy.__file__), "data", "files"))
    return dirs


def nifti_files(dirs):
    for d in dirs:
        if not os.path.isdir(d):
            sys.exit(f"FAIL: no data folder {d}")
        for name in sorted(os.listdir(d)):
            if name.endswith(NIFTI_ENDINGS):
                yield os.path.join(d, name)


def expected_refusal(path):
    """The reason v4d must name when it refuses `path` (a regex), or None if it must take it."""
    if path.endswith(".hdr") and not os.path.exists(path[:-4] + ".img"):
        return r"\.img|no such file|cannot open", "no .img data"
    try:
        img = nib.load(path)
    except Exception as e:  # not readable by nibabel either: any named reason will do
        return r"\w+", f"nibabel: {type(e).__name__}"
    if isinstance(img, nib.Cifti2Image) or "CIFTI" in type(img.header).__name__.upper():
        return r"CIFTI", "CIFTI"
    header = img.header
    intent = header.get_intent()[0] if hasattr(header, "get_intent") else ""
    if "dense" in intent or "ConnDense" in intent or intent.startswith("dconn"):
        return r"CIFTI", "CIFTI"
    dtype = header.get_data_dtype()
    if dtype.fields is not None:  # RGB, RGBA
        return r"RGB", "RGB"
    name = dtype.newbyteorder("=").name
    if name not in SUPPORTED:
        return NIFTI_TYPE_NAMES.get(name, re.escape(name.upper())), name
    if not isinstance(img, (nib.Nifti1Image, nib.Nifti2Image)):
        return r"\w+", type(img).__name__
    if img.ndim > 4 and any(n > 1 for n in img.shape[4:]):
        return r"3D and 4D", "5D+"
    return None


def has_non_finite(path):
    """Whether the file holds NaN or Inf voxels: refused unless --allow-nonfinite, then kept."""
    img = nib.load(path)
    dtype = img.header.get_data_dtype()
    return dtype.kind == "f" and not np.all(np.isfinite(img.dataobj.get_unscaled()))


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True, errors="replace")
    return p.returncode, (p.stdout + p.stderr).strip()


def stored(img):
    """Stored voxels, native order, unused dims beyond 4 dropped (v4d writes them as 1)."""
    a = np.asanyarray(img.dataobj.get_unscaled())
    a = a.astype(a.dtype.newbyteorder("="), copy=False)
    return a.reshape(a.shape[:4]) if a.ndim > 4 else a


def geometry_differences(original, decoded):
    a, b = original.header, decoded.header
    diffs = []
    checks = {
        "shape": (original.shape, decoded.shape),
        "dtype": (a.get_data_dtype().newbyteorder("="), b.get_data_dtype().newbyteorder("=")),
        "zooms": (a.get_zooms(), b.get_zooms()),
        "slope_inter": (a.get_slope_inter(), b.get_slope_inter()),
        "qform_code": (int(a["qform_code"]), int(b["qform_code"])),
        "sform_code": (int(a["sform_code"]), int(b["sform_code"])),
        "xyzt_units": (a.get_xyzt_units(), b.get_xyzt_units()),
    }
    for key, (x, y) in checks.items():
        if x != y:
            diffs.append(f"{key} {x} != {y}")
    for key, (x, y) in {"affine": (original.affine, decoded.affine),
                        "qform": (a.get_qform(coded=False), b.get_qform(coded=False)),
                        "sform": (a.get_sform(coded=False), b.get_sform(coded=False))}.items():
        if not np.array_equal(x, y):
            diffs.append(f"{key} differs by {np.max(np.abs(x - y)):.3g}")
    x, y = stored(original), stored(decoded)
    if x.shape != y.shape or x.dtype != y.dtype or x.tobytes() != y.tobytes():
        diffs.append("voxels differ")
    return diffs


def walk_one(v4d, path, work, index):
    """(outcome, detail, ok)"""
    refusal = expected_refusal(path)
    outcome = []
    flags = []
    if refusal is None and has_non_finite(path):
        rc, out = run([v4d, "encode", path, os.path.join(work, f"{index:02d}-refused.mvd"), "--lossless", "--quiet"])
        if rc != 1 or not re.search(r"non-finite.*--allow-nonfinite", out):
            return "FAIL", f"NaN/Inf voxels taken, or refused without naming --allow-nonfinite: {out}", False
        flags = ["--allow-nonfinite"]
        outcome.append("--allow-nonfinite:")
    for fmt in ("mvd", "dllo"):
        encoded = os.path.join(work, f"{index:02d}-{fmt}.{fmt}")
        rc, out = run([v4d, "encode", path, encoded, "--lossless", "--quiet"] + flags)
        if rc < 0 or rc >= 128:
            return "CRASH", f"encode to {fmt}: exit {rc}: {out[-200:]}", False
        if rc != 0:
            if refusal is None:
                return "FAIL", f"refused by {fmt} though nibabel reads it: {out}", False
            pattern, reason = refusal
            if not re.search(pattern, out, re.IGNORECASE):
                return "FAIL", f"refused ({reason}) without naming it: {out}", False
            message = out.splitlines()[-1].replace(f"'{path}': ", "")
            return "refused", f"{reason}: {message[:160]}", True
        if refusal is not None:
            return "FAIL", f"{fmt} took a file expected refused ({refusal[1]})", False
        decoded = os.path.join(work, f"{index:02d}-{fmt}-decoded.nii")
        rc, out = run([v4d, "decode", encoded, decoded, "--quiet"])
        if rc < 0 or rc >= 128:
            return "CRASH", f"decode of {fmt}: exit {rc}: {out[-200:]}", False
        if rc != 0:
            return "FAIL", f"decode of {fmt} failed: {out}", False
        diffs = geometry_differences(nib.load(path), nib.load(decoded))
        if diffs:
            return "FAIL", f"through {fmt}: " + "; ".join(diffs), False
        outcome.append(fmt)
    img = nib.load(path)
    return "round-trip", (f"{'x'.join(map(str, img.shape))} "
                          f"{img.header.get_data_dtype().newbyteorder('=').name}, "
                          f"exact via {' '.join(outcome[:-2] + [' and '.join(outcome[-2:])])}"), True


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    v4d = sys.argv[1]
    dirs = sys.argv[2:] or default_data_dirs()
    files = list(nifti_files(dirs))
    if not files:
        sys.exit("FAIL: no NIfTI files found in " + ", ".join(dirs))
    failed = 0
    with tempfile.TemporaryDirectory(prefix="v4d-walk-") as work:
        for i, path in enumerate(files):
            outcome, detail, ok = walk_one(v4d, path, work, i)
            failed += not ok
            package = next((p for p in ("nibabel", "dipy") if f"/{p}/" in path),
                           os.path.basename(os.path.dirname(path)))
            print(f"{outcome:<10} {package + '/' + os.path.basename(path):<42} {detail}", flush=True)
    print(f"{'PASS' if failed == 0 else 'FAIL'}: {len(files) - failed} of {len(files)} files "
          "round-trip or are refused with a named reason")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

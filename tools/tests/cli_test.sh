#!/usr/bin/env bash
# End-to-end tests of the v4d command line: exit codes, messages, and round trips through files.
# usage: cli_test.sh V4D_BINARY CASE
set -uo pipefail
v4d=$1
case_name=$2
source "$(dirname "${BASH_SOURCE[0]}")/cli_lib.sh"

# write_png OUT W H SEED: an 8-bit RGBA PNG of a seeded pattern (no v4d command writes PNG yet;
# zlib + struct only, so no imaging package is needed).
write_png() {
  /usr/bin/python3 - "$@" <<'PY' || fail "could not write $1"
import struct, sys, zlib
out, w, h, seed = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
rows = b"".join(b"\0" + bytes(v for x in range(w) for v in
                ((x * 7 + seed) % 256, (y * 11 + seed) % 256, (x ^ y) % 256, 255))
                for y in range(h))
def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
with open(out, "wb") as f:
    f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))
PY
}

case $case_name in
  version_and_help)
    expect_exit 0 "$v4d" --version; expect_in '^v4d [0-9]' out
    expect_exit 0 "$v4d" --help; expect_in 'phantom' out; expect_in 'convert' out
    for cmd in phantom convert info metrics compare render demo; do
      expect_exit 0 "$v4d" "$cmd" --help; expect_in "usage: v4d $cmd" out
    done
    expect_exit 2 "$v4d"
    ;;
  usage_errors_exit_2)
    expect_exit 2 "$v4d" frobnicate; expect_in "unknown command 'frobnicate'" err
    expect_exit 2 "$v4d" phantom; expect_in 'expected NAME and OUT' err
    expect_exit 2 "$v4d" phantom lung x.nii; expect_in "unknown phantom 'lung'" err
    expect_exit 2 "$v4d" phantom heart x.nii --size 4,4,4; expect_in 'X,Y,Z,T' err
    expect_exit 2 "$v4d" phantom heart x.nii --size 4,0,4,2
    expect_exit 2 "$v4d" phantom heart x.nii --type i64; expect_in "i32, u32 or f64" err
    expect_exit 2 "$v4d" phantom heart x.nii --bogus 1; expect_in 'unknown option --bogus' err
    expect_exit 2 "$v4d" phantom heart x.nii --seed
    expect_exit 2 "$v4d" convert a.nii
    expect_exit 2 "$v4d" convert a.nii b.txt; expect_in 'cannot tell the format' err
    [[ ! -e x.nii ]] || fail "a usage error wrote a file"
    ;;
  failures_exit_1)
    expect_exit 1 "$v4d" info missing.nii.gz; expect_in 'not found' err
    head -c 1000 /dev/urandom > junk.nii
    expect_exit 1 "$v4d" info junk.nii
    expect_exit 1 "$v4d" convert junk.nii out.nii
    [[ ! -e out.nii ]] || fail "a failed convert left out.nii"
    ls -a | grep -q '\.v4d-' && fail "a failed convert left a temporary file"
    true
    ;;
  phantom_convert_round_trip)
    expect_exit 0 "$v4d" phantom vessels v.nii.gz --size 40,32,16,4 --seed 7
    expect_in 'wrote v.nii.gz: vessels phantom, 40x32x16 x 4 steps, u16' out
    expect_exit 0 "$v4d" info v.nii.gz
    expect_in 'dims:        40x32x16' out; expect_in 'steps:       4' out
    expect_in 'phantom.seed = 7' out
    expect_exit 0 "$v4d" convert v.nii.gz v.json
    [[ -s v.raw ]] || fail "no v.raw"
    [[ $(stat -c %s v.raw) == $((40 * 32 * 16 * 4 * 2)) ]] || fail "v.raw has the wrong size"
    expect_exit 0 "$v4d" convert v.json back.nii
    expect_exit 0 "$v4d" metrics v.nii.gz back.nii --max-error 0
    expect_in 'all      max_abs 0 ' out
    ;;
  metrics_report_errors)
    expect_exit 0 "$v4d" phantom heart a.nii --size 16,16,8,3 --seed 1
    expect_exit 0 "$v4d" phantom heart b.nii --size 16,16,8,3 --seed 2
    expect_exit 1 "$v4d" metrics a.nii b.nii --max-error 1; expect_in 'exceeds' err
    expect_exit 0 "$v4d" metrics a.nii b.nii; expect_in '^step 2 ' out
    expect_exit 0 "$v4d" phantom heart c.nii --size 16,16,8,2
    expect_exit 1 "$v4d" metrics a.nii c.nii; expect_in 'step counts differ' err
    ;;
  phantom_types_and_determinism)
    for type in u8 u16 i16 f32 i32 u32 f64; do
      expect_exit 0 "$v4d" phantom abdomen "a-$type.json" --size 12,10,6,2 --type "$type"
      expect_exit 0 "$v4d" info "a-$type.json"; expect_in "voxel type:  $type" out
    done
    # The types of MVD 1.3 / DLLO 1.1 through NIfTI and both formats; NED is refused by name.
    for type in i32 u32 f64; do
      expect_exit 0 "$v4d" convert "a-$type.json" "a-$type.nii"
      for fmt in mvd dllo; do
        expect_exit 0 "$v4d" encode "a-$type.nii" "a-$type.$fmt" --lossless -q
        expect_exit 0 "$v4d" decode "a-$type.$fmt" "a-$type-$fmt.json" -q
        cmp -s "a-$type.raw" "a-$type-$fmt.raw" || fail "$type through $fmt is not bit-exact"
        expect_exit 1 "$v4d" encode "a-$type.nii" "n-$type.$fmt" --ned 0.5; expect_in "NED error mode supports" err
        [[ ! -e "n-$type.$fmt" ]] || fail "a refused NED encode left a file"
      done
    done
    expect_exit 0 "$v4d" phantom heart h1.json --size 20,20,10,3 --seed 5
    V4D_THREADS=1 "$v4d" phantom heart h2.json --size 20,20,10,3 --seed 5 >/dev/null || fail "1 thread"
    cmp -s h1.raw h2.raw || fail "the phantom depends on the thread count"
    ;;
  mvd_encode_decode_within_bound)
    expect_exit 0 "$v4d" phantom vessels v.nii.gz --size 48,40,24,6
    expect_exit 0 "$v4d" encode v.nii.gz v.mvd --max-error 12 --block 16,16,8 --gov 4
    expect_in 'ratio' out; expect_in 'max abs error' out
    expect_exit 0 "$v4d" verify v.mvd; expect_in '6 of 6 steps intact: ok' out
    expect_exit 0 "$v4d" metrics v.nii.gz v.mvd --max-error 12
    expect_exit 0 "$v4d" decode v.mvd back.nii.gz
    expect_exit 0 "$v4d" metrics v.nii.gz back.nii.gz --max-error 12
    expect_exit 0 "$v4d" decode v.mvd one.nii --time 5
    expect_exit 0 "$v4d" info one.nii; expect_in 'steps:       1' out
    expect_exit 0 "$v4d" decode v.mvd part.json --range 2:5
    expect_exit 0 "$v4d" info part.json; expect_in 'steps:       3' out
    expect_exit 1 "$v4d" decode v.mvd x.nii --time 6
    ;;
  mvd_lossless_and_info)
    expect_exit 0 "$v4d" encode heart h.mvd --lossless --size 40,40,16,8 --threads 1 --quiet
    expect_exit 0 "$v4d" encode heart h2.mvd --lossless --size 40,40,16,8 --threads 2 --quiet
    cmp -s h.mvd h2.mvd || fail "the MVD bytes depend on the thread count"
    expect_exit 0 "$v4d" metrics heart h.mvd --size 40,40,16,8 --max-error 0
    expect_exit 0 "$v4d" info h.mvd; expect_in 'error bound: lossless 0' out; expect_in 'KeyBlocks:' out
    expect_exit 0 "$v4d" info h.mvd --json
    /usr/bin/python3 -c "import json,sys; j=json.load(open('out')); assert j['steps']==8 and j['format']=='mvd', j" \
      || fail "info --json is not the expected JSON"
    ;;
  mvd_damage_reported)
    expect_exit 0 "$v4d" encode abdomen a.mvd --max-error 40 --size 32,32,16,6 --gov 2 --quiet
    size=$(stat -c %s a.mvd)
    head -c $((size * 2 / 3)) a.mvd > cut.mvd
    expect_exit 1 "$v4d" verify cut.mvd; expect_in 'found by scanning' out; expect_in 'DAMAGED' out
    expect_in 'GOV steps 0..1 at byte' out
    expect_exit 1 "$v4d" verify cut.mvd --strict
    head -c 100 a.mvd > stub.mvd
    expect_exit 1 "$v4d" info stub.mvd; expect_in 'truncated' err
    expect_exit 2 "$v4d" encode a.mvd b.nii
    expect_exit 2 "$v4d" encode heart b.mvd --lossless --max-error 3
    expect_exit 2 "$v4d" encode heart b.mvd --block 0,4,4
    ;;
  dllo_encode_decode_verify_info)
    expect_exit 0 "$v4d" phantom heart h.nii.gz --size 40,36,12,7
    expect_exit 0 "$v4d" encode h.nii.gz h.dllo --max-error 20 --gov 3 --min-leaf 4
    expect_in 'wrote h.dllo: max-abs, 7 steps in 3 GOVs' out
    expect_exit 0 "$v4d" verify h.dllo; expect_in '7 of 7 steps intact: ok' out
    expect_exit 0 "$v4d" metrics h.nii.gz h.dllo --max-error 20
    expect_exit 0 "$v4d" decode h.dllo back.nii --range 2:6
    expect_exit 0 "$v4d" info back.nii; expect_in 'steps:       4' out
    expect_exit 0 "$v4d" info h.dllo; expect_in 'DLLO 1.0' out; expect_in 'key frame' out; expect_in 'dLLO' out
    expect_exit 0 "$v4d" info h.dllo --json
    /usr/bin/python3 -c "import json; j=json.load(open('out')); assert j['format']=='dllo' and j['steps']==7 and j['min_leaf_edge']==4, j" \
      || fail "info --json is not the expected DLLO report"
    expect_exit 0 "$v4d" encode h.nii.gz l1.dllo --lossless --threads 1 --quiet
    expect_exit 0 "$v4d" encode h.nii.gz l2.dllo --lossless --threads 2 --quiet
    cmp -s l1.dllo l2.dllo || fail "the DLLO bytes depend on the thread count"
    expect_exit 0 "$v4d" metrics h.nii.gz l1.dllo --max-error 0
    size=$(stat -c %s l1.dllo)
    head -c $((size / 2)) l1.dllo > cut.dllo
    expect_exit 1 "$v4d" verify cut.dllo; expect_in 'found by scanning' out; expect_in 'DAMAGED' out
    expect_exit 2 "$v4d" encode heart b.dllo --block 8,8,8
    expect_exit 2 "$v4d" encode heart b.mvd --min-leaf 8
    expect_exit 2 "$v4d" encode heart b.dllo --min-leaf 6
    expect_exit 0 "$v4d" encode h.nii.gz n.dllo --ned 0.5; expect_in 'wrote n.dllo: ned' out
    expect_exit 0 "$v4d" verify n.dllo
    ;;
  render_frames_and_playback)
    # One step of a phantom: a PNG of the requested size that is not all background.
    expect_exit 0 "$v4d" render heart --phantom-size 32,32,16,3 --time 1 --size 48x40 --out one.png --quiet
    /usr/bin/python3 - <<'PY' || fail "one.png is not a 48x40 PNG"
import struct
b = open("one.png", "rb").read()
assert b[:8] == b"\x89PNG\r\n\x1a\n"
w, h = struct.unpack(">II", b[16:24]); assert (w, h) == (48, 40), (w, h)
PY
    # Lossless MVD and DLLO play back with reuse and match the regular ray-caster on the NIfTI.
    expect_exit 0 "$v4d" phantom vessels seq.nii.gz --size 40,40,24,4 --noise 0
    expect_exit 0 "$v4d" encode seq.nii.gz seq.mvd --quiet
    expect_exit 0 "$v4d" encode seq.nii.gz seq.dllo --quiet
    expect_exit 0 "$v4d" render seq.nii.gz --regular --size 64x64 --ert 1 --out regular/ --quiet
    for f in seq.mvd seq.dllo; do
      expect_exit 0 "$v4d" render $f --size 64x64 --ert 1 --out "${f%.*}_${f##*.}/" --contact-sheet "sheet_${f##*.}.png"
      expect_in 'render: 4 step(s) 64x64' err
      expect_in 'of pixels re-cast' err
      for t in 0000 0003; do
        expect_exit 0 "$v4d" compare regular/step_$t.png "${f%.*}_${f##*.}/step_$t.png" --json
        /usr/bin/python3 -c 'import json,sys; j=json.load(open("out")); assert j["max_pixel_error"] <= 1, j' \
          || fail "$f step $t differs from the regular rendering"
      done
    done
    [[ -s sheet_mvd.png && -s sheet_dllo.png ]] || fail "no contact sheet"
    # Frame-rate timing: frames after the first keep the volume's grid and gradients and render
    # the image of a render of that view alone (the last of 3 frames is nudged by -0.01 degrees;
    # 30.01 would differ).
    expect_exit 0 "$v4d" render seq.nii.gz --regular --time 2 --repeat 3 --size 64x64 --out repeat.png
    expect_in 'render: step 2 64x64, regular ray-caster, 3 frames' err
    expect_exit 0 "$v4d" render seq.nii.gz --regular --time 2 --azimuth 29.99 --size 64x64 --out once.png --quiet
    expect_exit 0 "$v4d" compare once.png repeat.png --json
    /usr/bin/python3 -c 'import json,sys; j=json.load(open("out")); assert j["e_a"] == 0, j' \
      || fail "--repeat renders otherwise than one render of its last view"
    # Modes, projections, renderers, a TF file; the resolved TF parses back.
    expect_exit 0 "$v4d" render seq.mvd --time 2 --mode mip --perspective 40 --size 32x32 --out mip.exr --quiet
    expect_exit 0 "$v4d" render seq.mvd --time 2 --renderer xray --size 32x32 --out xray.png --quiet
    expect_exit 0 "$v4d" render seq.mvd --time 0 --tf ct-bone --print-tf --size 16x16 --out tf.png --quiet
    cp out tf.json
    expect_exit 0 "$v4d" render seq.mvd --time 0 --tf tf.json --size 16x16 --out tf2.png --quiet
    expect_exit 0 "$v4d" compare tf.png tf2.png; expect_in 'E_A 0 ' out
    # Bad requests.
    expect_exit 1 "$v4d" render seq.mvd --time 9; expect_in 'has steps 0..3' err
    expect_exit 2 "$v4d" render seq.mvd --size 0x4
    expect_exit 2 "$v4d" render seq.mvd --mode xray
    expect_exit 2 "$v4d" render seq.mvd --tf nosuch
    expect_exit 1 "$v4d" render seq.mvd --range 0:2 --out single.png; expect_in 'need a folder' err
    expect_exit 1 "$v4d" render seq.mvd --renderer nosuch --time 0
    # Fusion of two registered sequences; a size mismatch is refused.
    expect_exit 0 "$v4d" phantom heart heart.nii.gz --size 40,40,24,2
    expect_exit 0 "$v4d" render seq.mvd --range 0:2 --fuse heart.nii.gz --fuse-tf mri-soft --fuse-weights 0.6,0.4 --size 32x32 --out fused/ --quiet
    [[ -s fused/step_0001.png ]] || fail "no fused frame"
    expect_exit 1 "$v4d" render seq.mvd --time 0 --fuse heart --phantom-size 8,8,8,1; expect_in 'registered' err
    # The demo, small.
    expect_exit 0 "$v4d" demo --out demo --size 32,32,16,3 --image 32
    expect_in 'vessels-1pct.mvd | max-abs 1 %' out
    expect_in 'partial-image reuse' out
    # It says how much reuse re-cast, and why all of it when the noise changed every block.
    expect_in 'of the pixels were cast again' out
    expect_in 'noise can change every block; --noise 0 shows what reuse saves' out
    [[ -s demo/contact_sheet.png && -s demo/vessels-lossless.dllo ]] || fail "demo files missing"
    expect_exit 0 "$v4d" demo --out demo0 --size 16,16,8,3 --image 16 --noise 0
    expect_in 'every ray passed near a change' out
    expect_exit 2 "$v4d" demo --image 4
    expect_exit 2 "$v4d" demo --noise -1
    ;;
  render_wide_voxel_types)
    # i32, u32 and f64 play back through MVD and DLLO (reuse on) as the regular ray-caster renders
    # the NIfTI, and the steps differ (the bolus moves: the images are not blank).
    for type in i32 u32 f64; do
      expect_exit 0 "$v4d" phantom vessels "p-$type.nii" --size 32,32,16,3 --type "$type" --noise 0
      expect_exit 0 "$v4d" render "p-$type.nii" --regular --size 48x48 --ert 1 --out "regular-$type/" --quiet
      for format in mvd dllo; do
        expect_exit 0 "$v4d" encode "p-$type.nii" "p-$type.$format" --lossless --quiet
        expect_exit 0 "$v4d" render "p-$type.$format" --size 48x48 --ert 1 --out "$format-$type/" --quiet
        for t in 0000 0002; do
          expect_exit 0 "$v4d" compare "regular-$type/step_$t.png" "$format-$type/step_$t.png" --json
          /usr/bin/python3 -c 'import json; j=json.load(open("out")); assert j["max_pixel_error"] <= 1, j' \
            || fail "$type through $format: step $t differs from the regular rendering"
        done
      done
      expect_exit 0 "$v4d" compare "regular-$type/step_0000.png" "regular-$type/step_0002.png" --json
      /usr/bin/python3 -c 'import json; j=json.load(open("out")); assert j["e_a"] > 0, j' || fail "$type: steps 0 and 2 render alike"
    done
    ;;
  compare_images)
    write_png a.png 40 30 0; write_png a2.png 40 30 0; write_png b.png 40 30 9
    write_png small.png 20 30 0
    expect_exit 0 "$v4d" compare a.png a2.png
    expect_in '^E_A 0  E_T 0  max_D 0  PSNR inf dB  (40x30)$' out
    expect_exit 0 "$v4d" compare a.png b.png
    expect_in '^E_A [0-9.]*  E_T [0-9.]*  max_D [0-9.]*  PSNR [0-9.]* dB  (40x30)$' out
    grep -q '^E_A 0 ' out && fail "different images gave E_A 0"
    expect_exit 0 "$v4d" compare a.png b.png --json
    /usr/bin/python3 -c "import json; j=json.load(open('out')); assert j['e_a'] > 0 and j['psnr_db'] > 0 and j['max_pixel_error'] > 0 and (j['width'], j['height']) == (40, 30), j" \
      || fail "compare --json is not the expected report"
    expect_exit 0 "$v4d" compare a.png a2.png --json --threshold 0
    /usr/bin/python3 -c "import json; j=json.load(open('out')); assert j['e_a'] == 0 and j['psnr_db'] is None, j" \
      || fail "identical images: compare --json should give e_a 0 and psnr_db null"
    # A higher threshold never raises E_T.
    expect_exit 0 "$v4d" compare a.png b.png --threshold 255; expect_in '  E_T 0  ' out
    expect_exit 1 "$v4d" compare a.png small.png; expect_in 'differ in size: 40x30 vs 20x30' err
    expect_exit 1 "$v4d" compare a.png missing.png; expect_in 'not found' err
    expect_exit 2 "$v4d" compare a.png; expect_in 'expected A.png and B.png' err
    expect_exit 2 "$v4d" compare a.png b.png --threshold -1
    ;;
  *)
    fail "unknown case $case_name"
    ;;
esac
echo "PASS: $case_name"

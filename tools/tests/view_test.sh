#!/usr/bin/env bash
# End-to-end tests of what v4d shows a person: the default transfer function on real data, the
# difference image of `v4d compare --diff`, the labels of `v4d demo`'s contact sheet.
# usage: view_test.sh V4D_BINARY CASE [REAL_DATA_DIR]
set -uo pipefail
v4d=$1
case_name=$2
real=${3:-}
source "$(dirname "${BASH_SOURCE[0]}")/cli_lib.sh"

# A PNG reader and writer in the standard library alone (zlib + struct), 8-bit RGBA only, as the
# v4d tool writes. `png.py stats F` prints "W H MEAN_RGB"; `png.py pixel F X Y` prints "R G B A";
# `png.py write F W H R,G,B,A [X,Y,R,G,B,A ...]` writes a solid image with some pixels set;
# `png.py bright F X0 Y0 X1 Y1` prints how many pixels of that box have a channel above 200.
cat >png.py <<'PY'
import struct, sys, zlib
def read(path):
    b = open(path, "rb").read()
    assert b[:8] == b"\x89PNG\r\n\x1a\n", path
    pos, idat = 8, b""
    while pos < len(b):
        n, kind = struct.unpack(">I4s", b[pos:pos + 8])
        data = b[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", data)
            assert (depth, colour, interlace) == (8, 6, 0), (depth, colour, interlace)
        elif kind == b"IDAT":
            idat += data
        pos += 12 + n
    raw, stride, rows, prev = zlib.decompress(idat), 4 * w, [], bytearray(4 * w)
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - 4] if i >= 4 else 0
            c = prev[i - 4] if i >= 4 else 0
            up = prev[i]
            if f == 1: line[i] = (line[i] + a) & 255
            elif f == 2: line[i] = (line[i] + up) & 255
            elif f == 3: line[i] = (line[i] + (a + up) // 2) & 255
            elif f == 4:
                p = a + up - c
                pa, pb, pc = abs(p - a), abs(p - up), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else up if pb <= pc else c)) & 255
        rows.append(line)
        prev = line
    return w, h, rows
def write(path, w, h, rows):
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    body = b"".join(b"\0" + bytes(r) for r in rows)
    open(path, "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0))
                           + chunk(b"IDAT", zlib.compress(body)) + chunk(b"IEND", b""))
cmd, path = sys.argv[1], sys.argv[2]
if cmd == "stats":
    w, h, rows = read(path)
    total = sum(r[i] for r in rows for i in range(len(r)) if i % 4 != 3)
    print(w, h, "%.2f" % (total / (3.0 * w * h)))
elif cmd == "pixel":
    w, h, rows = read(path)
    x, y = int(sys.argv[3]), int(sys.argv[4])
    print(*rows[y][4 * x:4 * x + 4])
elif cmd == "bright":
    w, h, rows = read(path)
    x0, y0, x1, y1 = map(int, sys.argv[3:7])
    print(sum(1 for y in range(y0, y1) for x in range(x0, x1) if max(rows[y][4 * x:4 * x + 3]) > 200))
elif cmd == "write":
    w, h = int(sys.argv[3]), int(sys.argv[4])
    fill = list(map(int, sys.argv[5].split(",")))
    rows = [bytearray(fill * w) for _ in range(h)]
    for spec in sys.argv[6:]:
        x, y, *rgba = map(int, spec.split(","))
        rows[y][4 * x:4 * x + 4] = bytes(rgba)
    write(path, w, h, rows)
PY
png() { /usr/bin/python3 png.py "$@" || fail "png.py $*"; }

case $case_name in
  default_tf_fits_the_data)
    # Real MRI (nibabel's example4d, i16) with no --tf: the TF is fitted to the first step's
    # histogram, and the head shows. The vessels preset over the full value range, the default
    # before, leaves it almost black; it is still there by name.
    input=$real/example4d.nii.gz
    [[ -f $input ]] || fail "$input missing (the fetch_real_data fixture fetches it)"
    expect_exit 0 "$v4d" render "$input" --time 0 --size 96x96 --out default.png --print-tf --quiet
    cp out default-tf.json
    expect_in '"window"' default-tf.json
    expect_exit 0 "$v4d" render "$input" --time 0 --size 96x96 --tf vessels --out vessels.png --quiet
    read -r _ _ mean_default < <(png stats default.png)
    read -r _ _ mean_vessels < <(png stats vessels.png)
    echo "mean RGB brightness: default $mean_default, vessels $mean_vessels"
    /usr/bin/python3 -c "import sys; sys.exit(not (float('$mean_default') > 8 and float('$mean_vessels') < 2))" \
      || fail "default TF mean brightness $mean_default (want > 8), vessels $mean_vessels (want < 2)"
    # --print-tf shows the resolved default, and rendering with it gives the same image.
    expect_exit 0 "$v4d" render "$input" --time 0 --size 96x96 --tf default-tf.json --out from-json.png --quiet
    expect_exit 0 "$v4d" compare default.png from-json.png; expect_in 'E_A 0 ' out
    expect_exit 0 "$v4d" render "$input" --time 0 --size 96x96 --tf auto --out auto.png --quiet
    expect_exit 0 "$v4d" compare default.png auto.png; expect_in 'E_A 0 ' out
    # The window is the bulk of the values, not the full range: narrower than the vessels
    # preset's [min, max].
    expect_exit 0 "$v4d" render "$input" --time 0 --size 8x8 --tf vessels --print-tf --out v8.png --quiet
    cp out vessels-tf.json
    /usr/bin/python3 - <<'PY' || fail "the default window is not inside the value range"
import json
auto, full = json.load(open("default-tf.json"))["window"], json.load(open("vessels-tf.json"))["window"]
print("default window", auto, "value range", full)
assert full[0] <= auto[0] < auto[1] <= full[1] and auto[1] - auto[0] < 0.9 * (full[1] - full[0]), (auto, full)
PY
    ;;
  compare_writes_a_difference_image)
    # A and B differ in two pixels: by 4 in red at (1, 0), by 2 in green at (2, 3). The largest
    # difference maps to 255, so the other becomes round(2 * 255 / 4) = 128; alpha is opaque.
    png write a.png 5 4 10,20,30,255 1,0,14,20,30,255 2,3,10,22,30,255
    png write b.png 5 4 10,20,30,255 3,3,10,20,30,0
    expect_exit 0 "$v4d" compare a.png b.png --diff diff.png
    expect_in 'wrote diff.png: |A - B| x 63.75' out
    [[ $(png pixel diff.png 1 0) == "255 0 0 255" ]] || fail "diff at (1, 0): $(png pixel diff.png 1 0)"
    [[ $(png pixel diff.png 2 3) == "0 128 0 255" ]] || fail "diff at (2, 3): $(png pixel diff.png 2 3)"
    [[ $(png pixel diff.png 3 3) == "0 0 0 255" ]] || fail "alpha-only difference shows: $(png pixel diff.png 3 3)"
    [[ $(png pixel diff.png 0 0) == "0 0 0 255" ]] || fail "equal pixel not black"
    read -r w h mean < <(png stats diff.png)
    [[ "$w $h" == "5 4" ]] || fail "diff is ${w}x$h, not 5x4"
    expect_exit 0 "$v4d" compare a.png b.png --diff diff2.png --json
    /usr/bin/python3 -c 'import json; j=json.load(open("out")); assert j["diff_gain"] == 63.75, j' || fail "no diff_gain in --json"
    # Identical images: a black difference image, gain 1.
    expect_exit 0 "$v4d" compare a.png a.png --diff same.png
    read -r _ _ mean < <(png stats same.png)
    [[ $mean == 0.00 ]] || fail "identical images give a difference of mean $mean"
    # Images of different sizes: an error, and no difference image.
    png write c.png 4 4 0,0,0,255
    expect_exit 1 "$v4d" compare a.png c.png --diff never.png
    [[ ! -e never.png ]] || fail "a difference image was written for images of different sizes"
    ;;
  demo_labels_its_contact_sheet)
    # 3 steps of 32x32: unlabelled, the sheet would be 3*32 + 4*4 by 2*32 + 3*4 pixels.
    expect_exit 0 "$v4d" demo --out labelled --size 32,32,16,3 --image 32
    read -r w h _ < <(png stats labelled/contact_sheet.png)
    ((w >= 112 && h > 76)) || fail "labelled sheet is ${w}x$h: no room for labels"
    # Three label bands of B pixels (the steps, then each row's name in place of its top gap):
    # h = 3 * B + 2 * (32 + 4) + 0. Bright text pixels there, where the unlabelled sheet has only
    # its grey background.
    band=$(( (h - 72) / 3 ))
    (( (h - 72) % 3 == 0 && band >= 12 )) || fail "labelled sheet ${w}x$h: not three bands of 12 pixels or more"
    bright=$(png bright labelled/contact_sheet.png 0 0 "$w" "$band")
    ((bright > 5)) || fail "no text in the step band ($bright bright pixels)"
    bright=$(png bright labelled/contact_sheet.png 0 "$band" "$w" $((2 * band)))
    ((bright > 5)) || fail "no text in the first row's band ($bright bright pixels)"
    # Without the font the demo still works, unlabelled, and says so.
    V4D_FONT=/nonexistent/DejaVuSans.ttf expect_exit 0 "$v4d" demo --out plain --size 32,32,16,3 --image 32
    expect_in 'labels left out of the contact sheet: font /nonexistent/DejaVuSans.ttf not found' out
    read -r w h _ < <(png stats plain/contact_sheet.png)
    [[ "$w $h" == "112 76" ]] || fail "unlabelled sheet is ${w}x$h, not 112x76"
    ;;
  *)
    fail "unknown case $case_name"
    ;;
esac

#!/usr/bin/env bash
# The v4d tool as gzip, zstd and xz users expect it: where its output goes (streams, devices,
# links, existing files), what an interrupted or failing write leaves, standard input and
# output, the short options, damaged files decoded step by step, and one-line usage errors.
# usage: conventions_test.sh V4D_BINARY CASE
set -uo pipefail
v4d=$1
case_name=$2
source "$(dirname "${BASH_SOURCE[0]}")/cli_lib.sh"

# A small lossless MVD file of 4 steps of 32x32x16 u16 (32768 bytes a step) and its NIfTI.
make_inputs() {
  "$v4d" phantom vessels v.nii --size 32,32,16,4 -q || fail "phantom"
  "$v4d" encode v.nii v.mvd --lossless -q || fail "encode"
}
readonly step_bytes=32768
file_kind() { stat -c %F "$1"; }

case $case_name in
  output_streams_devices_and_links)
    make_inputs
    # Standard output: "-" and /dev/stdout are written in place, through a pipe.
    [[ $("$v4d" decode v.mvd --time 0 --raw - | wc -c) == "$step_bytes" ]] || fail "--raw - through a pipe"
    [[ $("$v4d" decode v.mvd --time 0 --raw /dev/stdout | wc -c) == "$step_bytes" ]] || fail "--raw /dev/stdout"
    [[ $(file_kind /dev/stdout) == "symbolic link" ]] || fail "/dev/stdout was replaced"
    # A FIFO is written in place and stays a FIFO.
    mkfifo fifo
    cat fifo > from_fifo & reader=$!
    expect_exit 0 "$v4d" decode v.mvd --time 1 --raw fifo
    wait $reader
    [[ $(stat -c %s from_fifo) == "$step_bytes" ]] || fail "nothing came through the FIFO"
    [[ $(file_kind fifo) == "fifo" ]] || fail "the FIFO became a $(file_kind fifo)"
    # Character devices (made here, so that a regression cannot replace the machine's /dev).
    if [[ $(id -u) == 0 ]] && mknod null_device c 1 3 2>/dev/null && mknod full_device c 1 7 2>/dev/null; then
      expect_exit 0 "$v4d" decode v.mvd --time 0 --raw null_device
      expect_exit 0 "$v4d" decode v.mvd -o null_device  # a stream that names no format: NIfTI-1
      [[ $(file_kind null_device) == "character special file" ]] || fail "the device became a $(file_kind null_device)"
      expect_exit 1 "$v4d" decode v.mvd --time 0 --raw full_device
      expect_in "'full_device': No space left on device" err
      [[ $(file_kind full_device) == "character special file" ]] || fail "the full device was replaced"
    else
      echo "note: not root or no mknod here: the character-device part was not run"
    fi
    # A symbolic link is followed: its target is replaced atomically, the link stays a link.
    echo old > target.raw
    ln -s target.raw link.raw
    expect_exit 0 "$v4d" decode v.mvd --time 2 --raw link.raw -f
    [[ $(file_kind link.raw) == "symbolic link" ]] || fail "the link became a $(file_kind link.raw)"
    [[ $(stat -c %s target.raw) == "$step_bytes" ]] || fail "the link's target was not written"
    mkdir sub && ln -s ../made.nii sub/dangling.nii
    expect_exit 0 "$v4d" decode v.mvd sub/dangling.nii --time 0
    [[ -f made.nii && -L sub/dangling.nii ]] || fail "a dangling link's target was not created through it"
    # An existing file replaced with -f keeps its permission bits.
    chmod 640 target.raw
    expect_exit 0 "$v4d" decode v.mvd --time 3 --raw target.raw -f
    [[ $(stat -c %a target.raw) == 640 ]] || fail "the replaced file lost its mode: $(stat -c %a target.raw)"
    # A directory as output is refused before anything is written.
    mkdir out_dir
    expect_exit 1 "$v4d" decode v.mvd --time 0 --raw out_dir; expect_in "'out_dir' is a directory" err
    expect_no_temporaries
    ;;
  interrupted_commands_leave_no_temporary)
    "$v4d" phantom abdomen big.nii --size 192,192,96,24 -q || fail "phantom"
    set -m  # background jobs of a script ignore SIGINT unless job control is on
    for signal in INT TERM; do
      "$v4d" encode big.nii "big_$signal.mvd" --lossless -T 1 -q & pid=$!
      for ((i = 0; i < 200; ++i)); do
        [[ -n $(find . -name '.v4d-*') ]] && break
        sleep 0.05
      done
      [[ -n $(find . -name '.v4d-*') ]] || fail "the encode never created its temporary file"
      kill -s "$signal" $pid
      wait $pid
      status=$?
      [[ $status -gt 128 ]] || fail "SIG$signal: exit status $status, not death by the signal"
      expect_no_temporaries
      [[ ! -e "big_$signal.mvd" ]] || fail "SIG$signal left a partial big_$signal.mvd"
    done
    ;;
  directory_input_named)
    mkdir scan.nii scan.mvd
    expect_exit 1 "$v4d" info scan.nii; expect_in "is a directory" err; expect_not_in "no such file" err
    expect_exit 1 "$v4d" encode scan.nii x.mvd; expect_in "is a directory" err
    expect_exit 1 "$v4d" decode scan.mvd x.nii; expect_in "is a directory" err
    expect_exit 1 "$v4d" info missing.nii; expect_in "no such file" err
    ;;
  damaged_files_decode_the_intact_steps)
    "$v4d" phantom vessels v.nii --size 32,32,16,12 -q || fail "phantom"
    "$v4d" encode v.nii g.mvd --lossless --gov 4 -q || fail "encode"
    "$v4d" info g.mvd --json > info.json || fail "info"
    gov1=$(/usr/bin/python3 -c "import json; print(json.load(open('info.json'))['govs'][1]['offset'])")
    /usr/bin/python3 -c "
d = bytearray(open('g.mvd', 'rb').read()); d[$gov1 + 100] ^= 0xff; open('bad.mvd', 'wb').write(d)"
    # Without --salvage: nothing written, and the message says how to get the intact steps.
    expect_exit 1 "$v4d" decode bad.mvd whole.nii; expect_in "salvage" err
    [[ ! -e whole.nii ]] || fail "a failed decode wrote whole.nii"
    # With it: every intact step, the lost ones filled and listed, exit status 1.
    expect_exit 1 "$v4d" decode bad.mvd salvaged.nii --salvage --fill 7
    expect_in "4 of 12 steps lost, written as 7" err; expect_in "steps 4..7: checksum mismatch" err
    "$v4d" metrics v.nii salvaged.nii > m.txt
    for t in 0 3 8 11; do grep -q "^step $t  *max_abs 0 " m.txt || fail "intact step $t differs"; done
    grep -q "^step 5  *max_abs 0 " m.txt && fail "lost step 5 matches the original"
    expect_exit 2 "$v4d" decode bad.mvd x.nii --salvage --fill 70000; expect_in "not a u16 value" err
    expect_exit 2 "$v4d" decode bad.mvd x.nii --fill 1; expect_in "--fill is for --salvage" err
    # Nothing intact: nothing written, with --salvage too.
    head -c 2000 g.mvd > stub.mvd
    expect_exit 1 "$v4d" decode stub.mvd stub.nii --salvage; expect_in "no step intact" err
    [[ ! -e stub.nii ]] || fail "a file of fill values alone was written"
    # info exits 1 on a file with no intact GOV, and on one missing declared steps.
    expect_exit 1 "$v4d" info stub.mvd; expect_in "no intact GOV" err
    size=$(stat -c %s g.mvd)
    head -c $((size - 20000)) g.mvd > cut.mvd
    expect_exit 1 "$v4d" info cut.mvd; expect_in "declares 12 steps, its GOVs hold 8" err
    expect_exit 1 "$v4d" info bad.mvd; expect_in "checksum mismatch" err
    expect_no_temporaries
    ;;
  write_errors_name_the_output)
    make_inputs
    for out in o.nii o.nii.gz o.mvd; do
      (
        trap '' XFSZ  # a write past the limit fails with EFBIG instead of killing the process
        ulimit -f 16  # 16 KiB
        if [[ $out == *.mvd ]]; then exec "$v4d" encode v.nii "$out" --lossless -q; fi
        exec "$v4d" decode v.mvd "$out" -q
      ) >out 2>err
      [[ $? == 1 ]] || { cat err; fail "$out: a failed write did not exit 1"; }
      expect_in "'$out'" err; expect_in "File too large" err; expect_not_in ".v4d-" err
      [[ ! -e $out ]] || fail "a failed write left $out"
      expect_no_temporaries
    done
    ;;
  quiet_json_and_exit_codes)
    make_inputs
    expect_exit 0 "$v4d" encode v.nii q.mvd --lossless --quiet
    [[ ! -s out && ! -s err ]] || fail "encode --quiet printed something"
    expect_exit 0 "$v4d" encode v.nii q.dllo --lossless -q
    [[ ! -s out && ! -s err ]] || fail "encode -q printed something"
    expect_exit 0 "$v4d" decode v.mvd q.nii -q
    [[ ! -s out && ! -s err ]] || fail "decode -q printed something"
    expect_exit 0 "$v4d" info v.nii --json
    /usr/bin/python3 -c "import json; j=json.load(open('out')); assert j['format']=='nifti' and j['steps']==4 and j['dims']==[32,32,16], j" \
      || fail "info --json on NIfTI is not JSON"
    # A step the file lacks is a failure (1) of every command, not a usage error.
    expect_exit 1 "$v4d" decode v.mvd x.nii --time 4; expect_in "has steps 0..3" err
    expect_exit 1 "$v4d" render v.mvd --time 4; expect_in "has steps 0..3" err
    expect_exit 1 "$v4d" decode v.mvd x.nii --range 2:9
    expect_exit 2 "$v4d" decode v.mvd x.nii --range 3:1
    ;;
  usage_errors_are_one_line)
    for cmd in phantom convert encode decode info verify render compare metrics; do
      expect_exit 2 "$v4d" "$cmd" --no-such-option
      expect_in "v4d $cmd: unknown option --no-such-option" err
      expect_in "see 'v4d $cmd --help'" err
      [[ $(wc -l < err) == 2 ]] || { cat err; fail "$cmd: the usage error is not one reason and one pointer"; }
    done
    expect_exit 2 "$v4d" frobnicate; expect_in "see 'v4d --help'" err
    [[ $(wc -l < err) == 2 ]] || fail "an unknown command printed the overview"
    ;;
  gzip_conventions)
    make_inputs
    gzip -k v.nii
    # -o, -T, -v; an existing output is refused (exit 1, named, untouched) unless -f.
    expect_exit 0 "$v4d" encode v.nii -o a.mvd --lossless -T 1
    expect_exit 0 "$v4d" encode v.nii b.mvd --lossless --threads 1 -q
    cmp -s a.mvd b.mvd || fail "-o / -T wrote other bytes than OUT / --threads"
    before=$(sha256sum < a.mvd)
    expect_exit 1 "$v4d" encode heart a.mvd --size 8,8,8,2
    expect_in "'a.mvd' exists" err; expect_in "force" err
    [[ $(sha256sum < a.mvd) == "$before" ]] || fail "a refused output was changed"
    expect_exit 0 "$v4d" encode heart a.mvd --size 8,8,8,2 -fq
    [[ $(sha256sum < a.mvd) != "$before" ]] || fail "-f did not overwrite"
    touch b.raw
    expect_exit 1 "$v4d" convert v.nii b.json; expect_in "'b.raw' exists" err
    expect_exit 0 "$v4d" encode v.nii c.mvd --lossless -v; expect_in "input v.nii: 32x32x16 x 4 steps, u16" out
    expect_exit 0 "$v4d" decode c.mvd c.nii -v; expect_in "input c.mvd: 32x32x16 x 4 steps, u16; writing steps 0..3" out
    expect_exit 1 "$v4d" phantom heart v.nii
    expect_exit 2 "$v4d" encode v.nii x.mvd -o y.mvd
    # Standard input: NIfTI, gzipped NIfTI, MVD and DLLO streams; standard output: NIfTI-1,
    # MVD or DLLO (--format), raw voxels.
    "$v4d" decode v.mvd ref.nii -q
    cat v.nii | "$v4d" encode - s1.mvd --lossless -q || fail "NIfTI on stdin"
    cat v.nii.gz | "$v4d" encode - s2.mvd --lossless -q || fail "gzipped NIfTI on stdin"
    "$v4d" metrics ref.nii s1.mvd --max-error 0 > /dev/null || fail "stdin NIfTI round trip"
    "$v4d" metrics ref.nii s2.mvd --max-error 0 > /dev/null || fail "stdin .nii.gz round trip"
    "$v4d" decode v.mvd - > piped.nii || fail "decode to stdout"
    cmp -s piped.nii ref.nii || fail "decode - differs from decode to a file"
    cat v.mvd | "$v4d" decode - - -q > piped2.nii || fail "decode from stdin to stdout"
    cmp -s piped2.nii ref.nii || fail "decode - - differs"
    "$v4d" encode v.nii - --format dllo --lossless -q > piped.dllo || fail "encode to stdout"
    "$v4d" encode v.nii f.dllo --lossless -q
    cmp -s piped.dllo f.dllo || fail "encode - --format dllo differs from encode to a file"
    cat piped.dllo | "$v4d" info - > /dev/null || fail "info of a DLLO stream"
    "$v4d" decode v.mvd --time 1 --raw - > one.raw; [[ $(stat -c %s one.raw) == "$step_bytes" ]] || fail "--raw -"
    expect_exit 1 "$v4d" decode - x.nii < v.nii; expect_in "not an MVD or DLLO file" err
    expect_exit 2 "$v4d" encode v.nii - --format nii
    expect_exit 2 "$v4d" encode v.nii x.mvd --format dllo
    expect_no_temporaries
    [[ -z $(find "${TMPDIR:-/tmp}" -maxdepth 1 -name ".v4d-*-v4d-stdin-*" 2>/dev/null) ]] || fail "a stdin copy was left"
    ;;
  progress_only_on_a_terminal)
    make_inputs
    # script(1) gives the command a terminal; the bar is drawn there, and never into a pipe or file.
    for cmd in "encode v.nii t.dllo --lossless" "decode v.mvd t.nii" "convert v.nii t.json" "verify v.mvd" \
               "render v.mvd --size 16x16 --out frames/"; do
      script -qec "$v4d $cmd 2>&1 >/dev/null" /dev/null > tty.txt < /dev/null || fail "$cmd on a terminal"
      rm -rf t.dllo t.nii t.json t.raw frames
      grep -q '\] [0-9]*/[0-9]*' tty.txt || { cat -v tty.txt; fail "$cmd drew no progress bar on a terminal"; }
      rm -rf t.dllo t.nii t.json t.raw frames
      $v4d $cmd 2> err.txt > /dev/null || fail "$cmd"
      expect_not_in '\]' err.txt
      rm -rf t.dllo t.nii t.json t.raw frames
      script -qec "$v4d $cmd -q 2>&1 >/dev/null" /dev/null > tty.txt < /dev/null || fail "$cmd -q on a terminal"
      [[ ! -s tty.txt ]] || { cat -v tty.txt; fail "$cmd -q drew on the terminal"; }
    done
    ;;
  physical_bound_and_non_finite_voxels)
    # int16 with scl_slope 0.5 and 3 (values = slope * stored - 1024), float32 with a NaN and an Inf.
    /usr/bin/python3 - <<'PY' || fail "nibabel could not write the inputs"
import nibabel as nib, numpy as np
r = np.random.default_rng(1)
d = r.normal(1000, 300, (16, 16, 8, 3)).astype(np.int16)
for s in (0.5, 3.0):
    im = nib.Nifti1Image(d, np.eye(4)); im.header.set_slope_inter(s, -1024); nib.save(im, "s%g.nii" % s)
f = r.normal(0, 1, (8, 8, 4, 2)).astype(np.float32); f[0, 0, 0, 0] = np.nan; f[1, 2, 3, 1] = -np.inf
nib.save(nib.Nifti1Image(f, np.eye(4)), "nan.nii")
PY
    # "Within 5 physical units": 10 stored units at slope 0.5, floor(5 / 3) = 1 at slope 3.
    for s in 0.5 3; do
      expect_exit 0 "$v4d" encode "s$s.nii" "p$s.mvd" --max-error-physical 5 -q
      expect_exit 0 "$v4d" info "p$s.mvd" --json
      /usr/bin/python3 -c "
import json; j = json.load(open('out')); s = $s
assert j['error_bound'] == {0.5: 10, 3: 1}[s] and j['error_bound_physical'] == {0.5: 5, 3: 3}[s], j" \
        || fail "slope $s: the stored and physical bounds are not 10/5 and 1/3"
      expect_exit 0 "$v4d" info "p$s.mvd"; expect_in "in physical units (scl_slope $s)" out
      expect_exit 0 "$v4d" metrics "s$s.nii" "p$s.mvd" --max-error "$([[ $s == 3 ]] && echo 1 || echo 10)"
    done
    expect_exit 2 "$v4d" encode s3.nii x.mvd --max-error-physical 5 --max-error 2
    # Floating voxels keep the fraction: 5 / 2 = 2.5 stored units of f64 (just below, never above).
    /usr/bin/python3 -c "
import nibabel as nib, numpy as np
im = nib.Nifti1Image(np.linspace(0, 100, 8 * 8 * 4 * 2).reshape(8, 8, 4, 2), np.eye(4)); im.header.set_slope_inter(2, 0)
nib.save(im, 'f64.nii')" || fail "nibabel could not write f64.nii"
    expect_exit 0 "$v4d" encode f64.nii p64.mvd --max-error-physical 5 -q
    expect_exit 0 "$v4d" info p64.mvd --json
    /usr/bin/python3 -c "import json; b = json.load(open('out'))['error_bound']; assert 2.4999 < b <= 2.5, b" \
      || fail "f64: the stored bound of --max-error-physical 5 at slope 2 is not 2.5"
    # NaN and Inf: refused, naming the option; with it kept bit for bit, lossless and lossy.
    expect_exit 1 "$v4d" encode nan.nii n.mvd --lossless; expect_in "allow-nonfinite" err
    for f in n.mvd n.dllo; do
      expect_exit 0 "$v4d" encode nan.nii "$f" --lossless --allow-nonfinite -q
      expect_exit 0 "$v4d" decode "$f" "back-$f.nii" -q
      cmp -s <(tail -c 2048 nan.nii) <(tail -c 2048 "back-$f.nii") || fail "$f: the NaN and Inf voxels did not come back bit for bit"
      expect_exit 0 "$v4d" encode nan.nii "q-$f" --max-error 0.1 --allow-nonfinite -q
      expect_exit 0 "$v4d" decode "q-$f" "back-q-$f.nii" -q
      /usr/bin/python3 -c "
import nibabel as nib, numpy as np
a = np.asarray(nib.load('nan.nii').dataobj); b = np.asarray(nib.load('back-q-$f.nii').dataobj)
bad = ~np.isfinite(a)
assert np.array_equal(a[bad].view(np.uint32), b[bad].view(np.uint32)), 'non-finite voxels changed'
assert np.abs(a[~bad].astype(float) - b[~bad]).max() <= 0.1, 'finite voxels beyond the bound'" \
        || fail "q-$f: a lossy bound with NaN and Inf voxels"
    done
    ;;
  *)
    fail "unknown case $case_name"
    ;;
esac
echo "PASS: $case_name"

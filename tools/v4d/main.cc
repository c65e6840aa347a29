// v4d: one executable, git-style subcommands.
#include <cstdio>
#include <cstring>
#include <string>

#include "commands.h"
#include "v4d/atomic_file.h"

namespace v4d::cli {
namespace {

constexpr Command kCommands[] = {
    {"phantom", "write a built-in dynamic phantom (vessels, heart, abdomen) as a 4D file",
     "usage: v4d phantom NAME OUT|-o OUT [--size X,Y,Z,T] [--type u8|u16|i16|f32|i32|u32|f64] [--seed N]\n"
     "                   [--noise SIGMA] [--period STEPS] [--sync] [-f] [-q]\n"
     "  NAME      vessels (bolus in a vessel tree, empty background), heart (periodic beat),\n"
     "            abdomen (low temporal coherence, noise everywhere)\n"
     "  OUT       .nii, .nii.gz (NIfTI) or .json (raw voxels + sidecar); - for a NIfTI-1 stream\n"
     "            on standard output\n"
     "  --size    volume size and step count (default 128,128,64,10)\n"
     "  --type    voxel type (default u16, 12-bit full scale)\n"
     "  --seed    generator seed (default 1): same seed, same voxels\n"
     "  --noise   noise sigma as a fraction of full scale (default: the phantom's own)\n"
     "  --period  heart: steps per cardiac cycle (default 8)\n"
     "  --sync    fsync OUT before renaming it into place (safer if the system crashes; slower)\n",
     run_phantom},
    {"convert", "convert between NIfTI (.nii, .nii.gz) and raw voxels + JSON sidecar (.json)",
     "usage: v4d convert IN OUT|-o OUT [--allow-nonfinite] [--sync] [-f] [-q]\n"
     "  IN, OUT            .nii, .nii.gz, .hdr (NIfTI) or .json (raw + sidecar); geometry,\n"
     "                     scaling, timing and metadata are kept, voxels bit-exactly; IN - reads\n"
     "                     NIfTI (gzipped or not) from standard input, OUT - writes NIfTI-1 to\n"
     "                     standard output\n"
     "  --allow-nonfinite  pass NaN/Inf f32/f64 voxels through (default: reject them)\n"
     "  --sync             fsync OUT before renaming it into place (safer if the system\n"
     "                     crashes; slower)\n",
     run_convert},
    {"encode", "encode a 4D sequence (file or phantom name) as MVD or DLLO, lossless or error-bounded",
     "usage: v4d encode IN OUT.mvd|OUT.dllo|-o OUT [--lossless | --max-error E | --max-error-physical E\n"
     "                  | --ned D] [--gov N] [--allow-nonfinite]\n"
     "                  [-T N] [--size X,Y,Z,T] [-q] [-v] [-f] [--sync] [--format mvd|dllo]\n"
     "                  MVD:  [--block X,Y,Z] [--quantizer-share F] [--payload zstd|deflate]\n"
     "                  DLLO: [--min-leaf EDGE] [--variance V] [--background V]\n"
     "  IN                 .nii, .nii.gz, .json, .mvd, .dllo, or a phantom: vessels, heart, abdomen;\n"
     "                     - reads NIfTI (gzipped or not), MVD or DLLO from standard input\n"
     "  OUT                .mvd (clustered KeyBlocks) or .dllo (linear level octrees + dLLO); - for\n"
     "                     standard output, in the format --format names (default mvd; the file is\n"
     "                     assembled in memory first, since its header is written last)\n"
     "  --lossless         bit-exact (default)\n"
     "  --max-error E      every decoded voxel within E of the input (stored units)\n"
     "  --max-error-physical E  the same in physical units (value = scl_slope * stored + scl_inter):\n"
     "                     E / |scl_slope| in stored units, rounded down for integer voxels; info\n"
     "                     shows both\n"
     "  --allow-nonfinite  take NaN and Inf f32 voxels (default: refuse them): in every mode each\n"
     "                     decodes bit for bit, the bound holding for the finite voxels (MVD stores\n"
     "                     the blocks that hold one exactly; spec/mvd.md, spec/dllo.md)\n"
     "  --ned D            the thesis's NED: every block (MVD) or leaf octant (DLLO) within D of\n"
     "                     the input\n"
     "  --gov N            steps per group of volumes: seek granularity (default 8)\n"
     "  -T, --threads N    worker threads (default: one per core)\n"
     "  --size X,Y,Z,T     size of a phantom input (default 128,128,64,10)\n"
     "  -q, --quiet        print nothing but errors; -v, --verbose: also the input's shape\n"
     "  -f, --force        overwrite an existing OUT (default: refuse, exit status 1)\n"
     "  --sync             fsync OUT before renaming it into place (safer if the system\n"
     "                     crashes; slower)\n"
     "  MVD:\n"
     "  --block X,Y,Z      block size in voxels (default 32,32,16)\n"
     "  --quantizer-share  --max-error: share of E for quantizing KeyBlocks, 0..1 (default:\n"
     "                     chosen per GOV from how much the blocks that change do)\n"
     "  --payload          KeyBlock entropy coder: zstd (default; MVD 1.1, or 1.2 when lossy on\n"
     "                     integer voxels) or deflate (readable by MVD 1.0 decoders; 3-6x slower\n"
     "                     to decode)\n"
     "  DLLO:\n"
     "  --min-leaf EDGE    smallest leaf octant edge, a power of two (default 16)\n"
     "  --variance V       the thesis's ν: homogeneous leaves also need a variance ≤ V (default:\n"
     "                     only the error bound decides)\n"
     "  --background V     voxels of exactly V are white: octants of them are not stored\n"
     "                     (default 0)\n",
     run_encode},
    {"decode", "decode an MVD or DLLO file (all steps, one, or a range) to NIfTI or raw + JSON",
     "usage: v4d decode IN OUT|-o OUT [--time T | --range A:B] [--salvage [--fill V]] [--sync]\n"
     "                  [--strict] [-f] [-q]\n"
     "       v4d decode IN --time T --raw OUT [--strict] [-f]\n"
     "  IN         .mvd or .dllo; - reads either from standard input\n"
     "  OUT        .nii, .nii.gz or .json; - (or a device such as /dev/null) for a NIfTI-1 stream\n"
     "  --time T   only step T\n"
     "  --range    steps A..B-1 (A defaults to 0, B to the step count)\n"
     "  --raw OUT  step T's voxels alone (x fastest, little-endian), as the conformance protocol asks;\n"
     "             - for standard output\n"
     "  --salvage  a damaged file: write every intact step, lost steps filled with V (--fill, stored\n"
     "             units, default 0), list the lost steps and why on stderr, exit status 1. Without\n"
     "             it a lost step fails the decode and nothing is written; with no step intact\n"
     "             nothing is written either\n"
     "  -f         overwrite an existing OUT; -q: print nothing but errors\n"
     "  --sync     fsync OUT before renaming it into place (safer if the system crashes; slower)\n"
     "  --strict   a damaged footer or GOV index is an error (default: GOVs are found by scanning)\n",
     run_decode},
    {"info", "print the geometry, timing and metadata of a 4D file (MVD: GOVs, KeyBlocks; DLLO: octrees)",
     "usage: v4d info FILE [--json]\n"
     "  FILE    .nii, .nii.gz, .hdr (NIfTI), .json (raw + sidecar), .mvd or .dllo; - reads NIfTI,\n"
     "          MVD or DLLO from standard input\n"
     "  --json  print the report as JSON\n"
     "  exit status 1 if a step does not decode, the file's GOVs hold fewer steps than it declares,\n"
     "  or no GOV is intact (the report is printed first)\n",
     run_info},
    {"verify", "check every GOV of an MVD or DLLO file; report which are intact",
     "usage: v4d verify FILE [--strict] [-q]\n"
     "  FILE      .mvd or .dllo\n"
     "  --strict  a missing or damaged footer / GOV index is an error\n"
     "  -q        print nothing: the exit status alone says\n"
     "  exit status 0 only if every step decodes\n",
     run_verify},
    {"metrics", "compare two 4D files (max abs error, RMSE, PSNR) or two PNG images (E_A, E_T)",
     "usage: v4d metrics REF TEST [--peak P] [--max-error E] [--threshold T] [--size X,Y,Z,T]\n"
     "  REF, TEST    two sequences of equal geometry (files, .mvd or phantom names), or two PNG\n"
     "               images of equal size\n"
     "  --peak       PSNR peak value (default: the reference's value range)\n"
     "  --max-error  exit with status 1 if any voxel differs by more than E\n"
     "  --threshold  images: E_T threshold T on the 0..255 scale (default 5)\n"
     "  --size       size of a phantom input\n",
     run_metrics},
    {"compare", "compare two PNG renderings: E_A, E_T, max pixel error and RGB PSNR",
     "usage: v4d compare A.png B.png [--threshold T] [--json] [--diff OUT.png [-f]]\n"
     "  A, B         two PNG images of equal size (exit status 1 if they differ in size)\n"
     "  --threshold  E_T threshold T on the 0..255 scale (default 5)\n"
     "  --json       print e_a, e_t, threshold, max_pixel_error, psnr_db (null when the\n"
     "               images are identical), width and height as JSON\n"
     "  --diff OUT    write the difference image: |A - B| per pixel over R, G, B, stretched so\n"
     "               the largest difference is 255 (gain 255/max, printed; black when\n"
     "               identical), opaque; an existing OUT is refused unless -f (--force)\n"
     "  E_A, E_T, max_D: the thesis's image errors (alpha ignored); PSNR = 10·log10(255²/MSE)\n"
     "  over R, G, B, inf when identical\n",
     run_compare},
    {"render", "render steps of a 4D file with the reference ray-caster (PNG/EXR frames, contact sheet)",
     "usage: v4d render IN [--time T | --range A:B] [--size WxH] [--azimuth A] [--elevation E]\n"
     "                  [--zoom Z] [--perspective FOV] [--tf FILE.json|PRESET] [--mode composite|mip]\n"
     "                  [--out|-o FRAME.png|FRAME.exr|DIR/] [--contact-sheet SHEET.png] [-T N] [-f] [-v]\n"
     "                  [--sample-distance D] [--ert T] [--regular] [--no-reuse] [--block EDGE]\n"
     "                  [--tau V] [--renderer NAME] [--repeat N] [--print-tf] [--quiet]\n"
     "                  [--fuse IN2 [--fuse-tf FILE.json|PRESET] [--fuse-weights W1,W2]]\n"
     "       v4d render --list-renderers [-v]\n"
     "  IN                 .mvd or .dllo (brick frames: only what changed is re-rendered), or any\n"
     "                     dense input: .nii, .nii.gz, .json, a phantom name (--phantom-size X,Y,Z,T)\n"
     "  --time, --range    one step, or steps A..B-1 (default: every step)\n"
     "  --size WxH         image size (default 512x512)\n"
     "  --azimuth, --elevation  view direction in degrees (default 30, 20; spec/rendering.md §2)\n"
     "  --zoom Z           magnification (default 1: the volume's bounding sphere fills the image)\n"
     "  --perspective FOV  perspective projection with a vertical field of view (default: orthographic)\n"
     "  --tf               transfer function: auto (default: fitted to the first step's values, a\n"
     "                     window on their 1st-99th percentiles), a preset over the first step's\n"
     "                     value range (grey, ct-bone, mri-soft, vessels), or a JSON file\n"
     "                     (spec/rendering.md §4)\n"
     "  --mode             composite (default, shaded) or mip (maximum intensity projection)\n"
     "  --out, -o          one image (.png 8-bit, .exr float) or a folder of step_NNNN.png; existing\n"
     "                     images (and the contact sheet) are refused before any render unless -f\n"
     "  --contact-sheet    all rendered steps side by side in one PNG\n"
     "  --sample-distance  world units between samples (default half the smallest voxel spacing)\n"
     "  --ert T            early ray termination threshold (default 0.99; 1 = off)\n"
     "  --regular          the regular ray-caster baseline: every step rendered whole\n"
     "  --no-reuse         render every step afresh (no partial images kept between steps)\n"
     "  --block EDGE       render-block edge for reuse, a multiple of 8 (default 16)\n"
     "  --tau V            adaptive rendering: 8³ regions whose voxel variance is at most V (stored\n"
     "                     units squared) render as their mean, in closed form (default 0: exact)\n"
     "  --renderer NAME    a renderer other than the built-in ray-caster (raycast), from a plugin,\n"
     "                     e.g. xray. Plugins are the *.so files of the folders of V4D_PLUGIN_PATH\n"
     "                     (colon-separated), then, for a v4d run from its build tree, of the build\n"
     "                     tree's plugin folder, then of " V4D_INSTALLED_PLUGIN_DIR ":\n"
     "                     folders in that order, files by name. Of two renderers of one name the\n"
     "                     first is kept and the second reported; a plugin that cannot be used is\n"
     "                     reported with its file and reason and skipped (decoders/README.md)\n"
     "  --list-renderers   every renderer: name, built-in or plugin, the file it came from; with\n"
     "                     -v also the folders searched. Exit 1 when a plugin could not be used\n"
     "  --fuse IN2         multimodality fusion with a second sequence registered on the same grid\n"
     "                     (step t with step t): each volume classified with its own TF (--fuse-tf,\n"
     "                     default grey) and mixed per sample with weights W1, W2 (default 0.5,0.5)\n"
     "  --repeat N         time N frames of one step, the camera nudged by ±0.01° each (the volume's\n"
     "                     grid and gradients built once): first, median and fastest frame\n"
     "  --print-tf         print the resolved transfer function as JSON\n",
     run_render},
    {"demo", "the whole job on a phantom: encode to MVD and DLLO, decode, render; a table and a contact sheet",
     "usage: v4d demo [--out DIR] [--phantom vessels|heart|abdomen] [--size X,Y,Z,T] [--image PIXELS]\n"
     "                [--noise SIGMA]\n"
     "  Builds the phantom (default vessels, 128,128,64,8), encodes it to MVD and DLLO losslessly and\n"
     "  within 1 % of full scale, decodes every file back and measures it, renders every step (the\n"
     "  original with the regular ray-caster, the 1 % MVD file played back with partial-image reuse)\n"
     "  and prints sizes, ratios, errors and timings.\n"
     "  --out DIR      where the files and contact_sheet.png go (default v4d-demo; the demo's own\n"
     "                 files there are replaced); the sheet is labelled in DejaVu Sans\n"
     "                 ($V4D_FONT overrides; without the font it is unlabelled, and the demo says so)\n"
     "  --image N      rendered image size, N x N pixels (default 256)\n"
     "  --noise SIGMA  the phantom's noise, a fraction of full scale (default its own: v4d phantom);\n"
     "                 with 0, what does not move stays exactly still, which is where reuse pays\n",
     run_demo},
};

const Command* find_command(const char* name) {
  for (const Command& c : kCommands) {
    if (std::strcmp(c.name, name) == 0) return &c;
  }
  return nullptr;
}

void print_overview(std::FILE* out) {
  std::fprintf(out,
               "usage: v4d COMMAND [ARGS...]   (v4d COMMAND --help for details)\n\n"
               "v4d %s: time-varying (4D) volume data — MVD and DLLO formats, decoders, renderer.\n\n"
               "commands:\n",
               V4D_VERSION);
  for (const Command& c : kCommands) std::fprintf(out, "  %-9s %s\n", c.name, c.summary);
  std::fprintf(out,
               "\ncommands that write a file take OUT or -o FILE, refuse an existing OUT unless -f (--force),\n"
               "print nothing but errors with -q (--quiet), details with -v (--verbose), and take\n"
               "-T N for --threads N. \"-\" is standard input as IN (NIfTI, .nii.gz, MVD, DLLO: copied to\n"
               "a temporary file first, since the readers seek) and standard output as OUT (encode: MVD\n"
               "or DLLO by --format; decode: NIfTI-1 .nii; decode --raw -). A symbolic link as OUT is\n"
               "followed: the file it points to is replaced atomically. Devices and FIFOs are written\n"
               "in place.\n"
               "\nexit status: 0 success, 1 failure (message on stderr), 2 bad command line\n");
}

}  // namespace

void apply_sync_flag(const Args& args) {
  set_default_durability(args.has("--sync") ? Durability::kSynced : Durability::kUnsynced);
}

int fail(const char* command, const Status& status) {
  std::fprintf(stderr, "v4d %s: %s\n", command, status.to_string().c_str());
  return kExitFailure;
}

int usage_error(const char* command, const std::string& message) {
  std::fprintf(stderr, "v4d %s: %s\nsee 'v4d %s --help'\n", command, message.c_str(), command);
  return kExitUsage;
}

int print_usage(const char* command) {
  if (const Command* c = find_command(command)) std::fputs(c->usage, stdout);
  return kExitOk;
}

}  // namespace v4d::cli

int main(int argc, char** argv) {
  using namespace v4d::cli;
  if (argc < 2) {
    print_overview(stderr);
    return kExitUsage;
  }
  const char* name = argv[1];
  if (std::strcmp(name, "--help") == 0 || std::strcmp(name, "-h") == 0 ||
      std::strcmp(name, "help") == 0) {
    print_overview(stdout);
    return kExitOk;
  }
  if (std::strcmp(name, "--version") == 0) {
    std::printf("v4d %s\n", V4D_VERSION);
    return kExitOk;
  }
  const Command* command = find_command(name);
  if (command == nullptr) {
    std::fprintf(stderr, "v4d: unknown command '%s'\nsee 'v4d --help'\n", name);
    return kExitUsage;
  }
  v4d::remove_temporaries_on_signals();  // an interrupted command leaves no temporary file
  return command->run(argc - 2, argv + 2);
}

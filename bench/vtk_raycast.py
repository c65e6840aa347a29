#!/usr/bin/python3
"""Times VTK 9's CPU ray caster (vtkFixedPointVolumeRayCastMapper) on one step of a NIfTI file,
with the camera and transfer function of spec/rendering.md, so that v4d's CPU ray caster can be
timed against it in the same run. Benchmark-only; install with bench/bootstrap-vtk.

Debian 12's VTK is X11/GLX only, so run it under a virtual X server, with Debian's interpreter:

    xvfb-run -a -s "-screen 0 1280x1024x24" /usr/bin/python3 bench/vtk_raycast.py \
        VOLUME.nii.gz --tf TF.json --size 512x512 --threads 2 --json --out vtk.png

Geometry: the image data gets the NIfTI zooms as spacing and origin 0, i.e. world = voxel index x
spacing. Any rotation, shear or translation in the file's affine is ignored (v4d uses the same
world when the affine is a pure scaling). VTK samples only inside the box of voxel centres
[0, d-1] x spacing, while v4d's volume domain reaches half a voxel further; images differ there.

Transfer function (spec/rendering.md section 4): "colour" -> vtkColorTransferFunction,
"opacity" -> scalar opacity, "gradient_opacity" -> gradient opacity, "unit_distance" ->
ScalarOpacityUnitDistance, "shading" -> ambient/diffuse/specular/specular power (default on,
0.3/0.7/0.3/20), "window" is accepted and ignored (MIP only). VTK looks the gradient opacity up by
|grad f| x (mean voxel spacing), quantised to 256 levels over [0, (max - min)/4] of the data range
(larger magnitudes saturate); the control points are converted to that scale. Lighting is VTK's
default headlight.

Timing: every frame is a full renderWindow.Render() (ray casting plus the final blit through
Mesa llvmpipe), timed with time.perf_counter. Warm-up frames come first (the first shaded frame
computes gradients); between frames the azimuth alternates by +-0.01 degrees so nothing is
cached. The image written with --out is one more, untimed, frame at exactly the requested view.
"""

import argparse
import json
import math
import statistics
import sys
import time

import nibabel
import numpy as np

# The OpenGL2 modules register the overrides the ray-cast mapper's display helper needs; without
# them constructing vtkFixedPointVolumeRayCastMapper crashes.
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401
import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: F401
from vtkmodules.util import numpy_support
from vtkmodules.vtkCommonCore import vtkMultiThreader, vtkSMPTools, vtkVersion
from vtkmodules.vtkCommonDataModel import vtkImageData, vtkPiecewiseFunction
from vtkmodules.vtkIOImage import vtkPNGWriter
from vtkmodules.vtkRenderingCore import (vtkColorTransferFunction, vtkRenderer, vtkRenderWindow,
                                         vtkVolume, vtkVolumeProperty, vtkWindowToImageFilter)
from vtkmodules.vtkRenderingVolume import vtkFixedPointVolumeRayCastMapper

TF_KEYS = {"colour", "opacity", "gradient_opacity", "unit_distance", "window", "shading"}
SHADING_DEFAULT = {"ambient": 0.3, "diffuse": 0.7, "specular": 0.3, "shininess": 20.0}
NUDGE_DEG = 0.01
# Scalar types the fixed-point mapper takes as they are; anything else is converted to float32.
VTK_OK_DTYPES = {np.dtype(t) for t in ("uint8", "int8", "uint16", "int16", "uint32", "int32",
                                       "float32", "float64")}


def fail(msg):
    sys.exit(f"vtk_raycast: {msg}")


def parse_size(text):
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        fail(f"--size must be WxH, not {text!r}")
    if w <= 0 or h <= 0:
        fail("--size must be positive")
    return w, h


def load_step(path, t):
    """Voxels of step t in stored units (no scl_slope/scl_inter), shape (x, y, z), and spacing."""
    img = nibabel.load(path)
    shape = img.shape
    if len(shape) < 3:
        fail(f"{path}: not a volume (shape {shape})")
    nt = int(np.prod(shape[3:])) if len(shape) > 3 else 1
    if not 0 <= t < nt:
        fail(f"--time {t} outside 0..{nt - 1}")
    proxy = img.dataobj
    slicer = (slice(None),) * 3 + tuple(int(i) for i in np.unravel_index(t, shape[3:]))
    if hasattr(proxy, "_get_unscaled"):  # nibabel ArrayProxy: read just the step, unscaled
        data = np.asarray(proxy._get_unscaled(slicer))
    else:
        data = np.asarray(proxy.get_unscaled() if hasattr(proxy, "get_unscaled") else proxy)
        data = data[slicer]
    data = data.reshape(shape[:3])
    if data.dtype.byteorder not in ("=", "|"):
        data = data.astype(data.dtype.newbyteorder("="))
    if data.dtype not in VTK_OK_DTYPES:
        data = data.astype(np.float32)
    spacing = tuple(float(z) for z in img.header.get_zooms()[:3])
    if min(spacing) <= 0:
        fail(f"{path}: non-positive voxel size {spacing}")
    return data, spacing


def make_image(data, spacing):
    image = vtkImageData()
    image.SetDimensions(*data.shape)
    image.SetSpacing(*spacing)
    image.SetOrigin(0.0, 0.0, 0.0)
    flat = np.ravel(data, order="F")  # VTK point order: x fastest
    arr = numpy_support.numpy_to_vtk(flat, deep=True)
    arr.SetName("voxels")
    image.GetPointData().SetScalars(arr)
    return image


def points(tf, key, width):
    pts = tf.get(key)
    if not isinstance(pts, list) or not pts:
        fail(f"TF: {key!r} must be a non-empty list")
    out = []
    for p in pts:
        if not isinstance(p, list) or len(p) != width:
            fail(f"TF: each {key!r} point must have {width} numbers")
        p = [float(x) for x in p]
        if not all(math.isfinite(x) for x in p):
            fail(f"TF: non-finite number in {key!r}")
        if any(not 0.0 <= x <= 1.0 for x in p[1:]):
            fail(f"TF: {key!r} components must be in [0, 1]")
        if out and p[0] <= out[-1][0]:
            fail(f"TF: {key!r} values must increase strictly")
        out.append(p)
    return out


def make_property(tf, spacing, interpolate=True):
    unknown = set(tf) - TF_KEYS
    if unknown:
        fail(f"TF: unknown keys {sorted(unknown)}")
    prop = vtkVolumeProperty()
    colour = vtkColorTransferFunction()
    for v, r, g, b in points(tf, "colour", 4):
        colour.AddRGBPoint(v, r, g, b)
    opacity = vtkPiecewiseFunction()
    for v, a in points(tf, "opacity", 2):
        opacity.AddPoint(v, a)
    prop.SetColor(colour)
    prop.SetScalarOpacity(opacity)
    if "gradient_opacity" in tf:
        # VTK's lookup argument is |grad f| in stored units per *mean* voxel spacing.
        mean_spacing = sum(spacing) / 3.0
        grad = vtkPiecewiseFunction()
        for m, k in points(tf, "gradient_opacity", 2):
            grad.AddPoint(m * mean_spacing, k)
        prop.SetGradientOpacity(grad)
    unit = float(tf.get("unit_distance", min(spacing)))
    if not (math.isfinite(unit) and unit > 0):
        fail("TF: unit_distance must be positive")
    prop.SetScalarOpacityUnitDistance(unit)
    shading = tf.get("shading", True)
    if shading is False:
        prop.ShadeOff()
        shade = None
    else:
        shade = dict(SHADING_DEFAULT)
        if isinstance(shading, dict):
            extra = set(shading) - set(SHADING_DEFAULT)
            if extra:
                fail(f"TF: unknown shading keys {sorted(extra)}")
            shade.update({k: float(v) for k, v in shading.items()})
        elif shading is not True:
            fail("TF: shading must be an object or false")
        prop.ShadeOn()
        prop.SetAmbient(shade["ambient"])
        prop.SetDiffuse(shade["diffuse"])
        prop.SetSpecular(shade["specular"])
        prop.SetSpecularPower(shade["shininess"])
    if interpolate:
        prop.SetInterpolationTypeToLinear()
    return prop, unit, shade


class Camera:
    """spec/rendering.md section 2, orthographic, for a spacing-only affine."""

    def __init__(self, dims, spacing, width, height, zoom):
        d = np.array(dims, float)
        s = np.array(spacing, float)
        self.centre = (d - 1.0) / 2.0 * s
        self.radius = 0.5 * float(np.linalg.norm(d * s))  # box [-1/2, d-1/2] x spacing
        r = self.radius / zoom
        self.parallel_scale = r if height <= width else r * height / width

    def apply(self, cam, azimuth, elevation):
        a, e = math.radians(azimuth), math.radians(elevation)
        eye = np.array([math.cos(e) * math.sin(a), -math.cos(e) * math.cos(a), math.sin(e)])
        up = (0.0, 1.0, 0.0) if abs(eye[2]) > 0.999999 else (0.0, 0.0, 1.0)
        cam.ParallelProjectionOn()
        cam.SetFocalPoint(*self.centre)
        cam.SetPosition(*(self.centre + 3.0 * self.radius * eye))
        cam.SetViewUp(*up)
        cam.OrthogonalizeViewUp()
        cam.SetParallelScale(self.parallel_scale)
        cam.SetClippingRange(1.9 * self.radius, 4.1 * self.radius)  # the sphere, with a margin


def set_threads(mapper, n):
    """Caps every VTK threading path at n; returns what the mapper reports."""
    vtkMultiThreader.SetGlobalMaximumNumberOfThreads(n)  # mapper + space-leaping filter
    vtkMultiThreader.SetGlobalDefaultNumberOfThreads(n)
    vtkSMPTools.Initialize(n)
    mapper.SetNumberOfThreads(n)
    return mapper.GetNumberOfThreads()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("volume", help="NIfTI file (.nii or .nii.gz)")
    ap.add_argument("--tf", required=True, help="transfer function JSON (spec/rendering.md)")
    ap.add_argument("--time", type=int, default=0, help="step of a 4D file (default 0)")
    ap.add_argument("--size", default="512x512", help="image WxH (default 512x512)")
    ap.add_argument("--azimuth", type=float, default=30.0)
    ap.add_argument("--elevation", type=float, default=20.0)
    ap.add_argument("--zoom", type=float, default=1.0)
    ap.add_argument("--sample-distance", type=float,
                    help="world units (default: half the smallest voxel spacing)")
    ap.add_argument("--frames", type=int, default=10, help="timed frames (default 10)")
    ap.add_argument("--warmup", type=int, default=3, help="untimed frames first (default 3)")
    ap.add_argument("--threads", type=int, default=2, help="ray-casting threads (default 2)")
    ap.add_argument("--out", help="write the requested view as PNG")
    ap.add_argument("--json", action="store_true", help="print the result as one JSON object")
    args = ap.parse_args()

    width, height = parse_size(args.size)
    if args.zoom <= 0 or args.frames < 1 or args.warmup < 0 or args.threads < 1:
        fail("need --zoom > 0, --frames >= 1, --warmup >= 0, --threads >= 1")
    with open(args.tf) as f:
        tf = json.load(f)
    if not isinstance(tf, dict):
        fail("TF: not a JSON object")

    data, spacing = load_step(args.volume, args.time)
    image = make_image(data, spacing)
    prop, unit_distance, shade = make_property(tf, spacing)
    sample_distance = args.sample_distance or 0.5 * min(spacing)
    if not sample_distance > 0:
        fail("--sample-distance must be positive")

    mapper = vtkFixedPointVolumeRayCastMapper()
    mapper.SetInputData(image)
    mapper.SetBlendModeToComposite()
    mapper.AutoAdjustSampleDistancesOff()
    mapper.LockSampleDistanceToInputSpacingOff()
    mapper.SetSampleDistance(sample_distance)
    mapper.SetInteractiveSampleDistance(sample_distance)
    mapper.SetImageSampleDistance(1.0)
    mapper.SetMinimumImageSampleDistance(1.0)
    mapper.SetMaximumImageSampleDistance(1.0)
    threads = set_threads(mapper, args.threads)

    volume = vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)

    renderer = vtkRenderer()
    renderer.SetBackground(0.0, 0.0, 0.0)
    renderer.AddVolume(volume)
    window = vtkRenderWindow()
    window.SetOffScreenRendering(1)
    window.SetMultiSamples(0)
    window.SetSize(width, height)
    window.AddRenderer(renderer)

    camera = Camera(data.shape, spacing, width, height, args.zoom)
    cam = renderer.GetActiveCamera()

    def frame(i):
        camera.apply(cam, args.azimuth + (NUDGE_DEG if i % 2 else -NUDGE_DEG), args.elevation)
        t0 = time.perf_counter()
        window.Render()
        return (time.perf_counter() - t0) * 1e3

    warmup_ms = [frame(i) for i in range(args.warmup)]
    cpu0 = time.process_time()
    frame_ms = [frame(args.warmup + i) for i in range(args.frames)]
    # Process CPU time per wall time of the timed frames: about --threads on an idle machine,
    # less when other work competes for the cores.
    cpu_per_wall = (time.process_time() - cpu0) * 1e3 / sum(frame_ms)

    if args.out:
        camera.apply(cam, args.azimuth, args.elevation)
        window.Render()
        grab = vtkWindowToImageFilter()
        grab.SetInput(window)
        grab.SetInputBufferTypeToRGB()
        grab.ReadFrontBufferOff()
        grab.Update()
        writer = vtkPNGWriter()
        writer.SetFileName(args.out)
        writer.SetInputConnection(grab.GetOutputPort())
        writer.Write()

    result = {
        "renderer": "vtkFixedPointVolumeRayCastMapper",
        "vtk_version": vtkVersion.GetVTKVersion(),
        "input": args.volume,
        "time": args.time,
        "dims": list(data.shape),
        "dtype": str(data.dtype),
        "spacing": list(spacing),
        "size": [width, height],
        "azimuth": args.azimuth,
        "elevation": args.elevation,
        "zoom": args.zoom,
        "sample_distance": sample_distance,
        "unit_distance": unit_distance,
        "shading": shade is not None,
        "gradient_opacity": "gradient_opacity" in tf,
        "threads": threads,
        "warmup_ms": warmup_ms,
        "frames": args.frames,
        "frame_ms": frame_ms,
        "ms_per_frame_median": statistics.median(frame_ms),
        "ms_per_frame_min": min(frame_ms),
        "cpu_per_wall": cpu_per_wall,
    }
    if args.json:
        print(json.dumps(result))
    else:
        print(f"vtkFixedPointVolumeRayCastMapper (VTK {result['vtk_version']}), "
              f"{'x'.join(map(str, data.shape))} {data.dtype}, {width}x{height}, "
              f"{threads} threads, shading {'on' if shade else 'off'}, "
              f"sample distance {sample_distance:g}: "
              f"median {result['ms_per_frame_median']:.1f} ms, "
              f"min {result['ms_per_frame_min']:.1f} ms over {args.frames} frames, "
              f"CPU/wall {cpu_per_wall:.2f} "
              f"(first warm-up frame {warmup_ms[0] if warmup_ms else float('nan'):.1f} ms)")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""vplab's ground truth against Mitsuba 3 at equal noise (issue 26, item 6).

    python3 -m venv /tmp/mi && /tmp/mi/bin/pip install mitsuba numpy
    /tmp/mi/bin/python tools/mitsuba_compare.py [--scene cornell] [--size 128x96]
        [--vplab-spp 256] [--mitsuba-spp 64] [--variant scalar_rgb] [--out DIR]
        [--spot POS:DIR:ANGLE[:I] | --point POS[:I] | --scene-light] [--camera EYE:TARGET:FOV]

Both renderers see one scene: `vplab info SCENE --export` writes the
geometry vplab loaded (world space, one PLY per draw, each with its base
colour; textures are not exported, so a textured scene compares its base
colours only) and its cameras; Mitsuba loads the PLYs as two-sided diffuse
shapes (vplab shades either side of a triangle).

What is matched, and how:
- The camera: the scene's first (or --camera), as a Mitsuba `perspective`
  sensor with fov_axis y, look_at(eye, target, up); the same size. Mitsuba
  box-filters each pixel; vplab shades the pixel's centre (its G-buffer), so
  pixels on edges differ while the image's energy does not.
- The light: a spot with a hard edge (vplab --spot-inner = the outer angle;
  Mitsuba cutoff_angle = the angle, beam_width 0.01° less), since Mitsuba's
  spot falls off linearly in angle where vplab's falls as glTF's (squared in
  cosine) and the two cannot match in between; or a point light. Intensity in
  W/sr for both.
- The quantity: one bounce of diffuse indirect light. Mitsuba: path tracing
  with max_depth 3 (one indirect bounce) minus max_depth 2 (direct), hidden
  emitters; radiance. vplab: indirect.exr is irradiance E; its radiance is
  albedo(x)/π · E with albedo.exr, and so is its standard error.
- The noise: the relative RMS standard error over the pixels vplab lights,
  √mean(Y(se)²) / mean(Y), Y the luminance. vplab's from indirect_stderr.exr;
  Mitsuba's from two independent runs (seeds) of each depth: the per-pixel
  variance of one run's estimate is (a − b)²/2.
- The time: vplab's trace_ms (timings.json: the trace dispatches' GPU time);
  Mitsuba's mi.render wall time of both depths (after one unmeasured render
  that loads the scene and compiles kernels).
- Efficiency: 1 / (relative error² × time), so time to a given noise is
  inversely proportional to it. The script prints both, their ratio, and the
  energy ratio (vplab over Mitsuba, lit pixels), and writes comparison.json.
"""
import argparse
import json
import math
import os
import subprocess
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CORNELL_SPOT = "0.278,0.5478,0.2795:0,-1,0:26"


def luminance(rgb):
    return rgb[..., 0] * 0.2126 + rgb[..., 1] * 0.7152 + rgb[..., 2] * 0.0722


def vec(text):
    return [float(v) for v in text.split(",")]


def read_exr(mi, path):
    return np.array(mi.TensorXf(mi.Bitmap(path)))[..., :3].astype(np.float64)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scene", default="cornell")
    ap.add_argument("--size", default="128x96")
    ap.add_argument("--vplab-spp", type=int, default=256)
    ap.add_argument("--mitsuba-spp", type=int, default=64)
    ap.add_argument("--variant", default="scalar_rgb")
    ap.add_argument("--vplab", default=os.path.join(ROOT, "target", "release", "vplab"))
    ap.add_argument("--out", default="mitsuba-compare")
    light = ap.add_mutually_exclusive_group()
    light.add_argument("--spot", help="POS:DIR:ANGLE[:I], a hard-edged spot (default: the Cornell box's, 26°)")
    light.add_argument("--point", help="POS[:I]")
    ap.add_argument("--camera", help="EYE:TARGET:FOV (default: the scene's first camera)")
    args = ap.parse_args()

    import mitsuba as mi

    mi.set_variant(args.variant)
    from mitsuba import ScalarTransform4f as T

    os.makedirs(args.out, exist_ok=True)
    export = os.path.join(args.out, "export")
    subprocess.run([args.vplab, "info", args.scene, "--export", export], check=True, stdout=subprocess.DEVNULL)
    scene_json = json.load(open(os.path.join(export, "scene.json")))
    width, height = (int(v) for v in args.size.split("x"))

    if args.camera:
        eye, target, fov = args.camera.split(":")
        camera = {"eye": vec(eye), "target": vec(target), "up": [0, 1, 0], "yfov_deg": float(fov)}
    else:
        camera = scene_json["cameras"][0]
    light_args, emitter = [], None
    if args.point:
        parts = args.point.split(":")
        position, intensity = vec(parts[0]), vec(parts[1]) if len(parts) > 1 else [1.0]
        intensity = intensity * 3 if len(intensity) == 1 else intensity
        light_args = ["--point", args.point]
        emitter = {"type": "point", "position": position, "intensity": {"type": "rgb", "value": intensity}}
    else:
        spot = args.spot or CORNELL_SPOT
        parts = spot.split(":")
        position, direction, angle = vec(parts[0]), vec(parts[1]), float(parts[2])
        intensity = vec(parts[3]) if len(parts) > 3 else [1.0]
        intensity = intensity * 3 if len(intensity) == 1 else intensity
        light_args = ["--spot", spot, "--spot-inner", parts[2]]
        up = [0, 0, 1] if abs(direction[1]) > 0.9 else [0, 1, 0]
        target = [p + d for p, d in zip(position, direction)]
        emitter = {
            "type": "spot",
            "to_world": T().look_at(origin=position, target=target, up=up),
            "intensity": {"type": "rgb", "value": intensity},
            "cutoff_angle": angle,
            "beam_width": angle - 0.01,
        }
    camera_arg = "{}:{}:{}".format(
        ",".join(map(str, camera["eye"])), ",".join(map(str, camera["target"])), camera["yfov_deg"]
    )

    # vplab.
    vplab_out = os.path.join(args.out, "vplab")
    cmd = [args.vplab, "render", "--scene", args.scene, "--technique", "groundtruth", "--size", args.size,
           "--spp", str(args.vplab_spp), "--target-error", "0", "--camera", camera_arg, "--out", vplab_out] + light_args
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    timings = json.load(open(os.path.join(vplab_out, "timings.json")))
    gt = timings["parameters"]["groundtruth"]
    albedo = read_exr(mi, os.path.join(vplab_out, "albedo.exr"))
    vplab_l = albedo / math.pi * read_exr(mi, os.path.join(vplab_out, "indirect.exr"))
    vplab_se = albedo / math.pi * read_exr(mi, os.path.join(vplab_out, "indirect_stderr.exr"))
    lit = luminance(vplab_l) > 0

    # Mitsuba.
    scene_dict = {
        "type": "scene",
        "sensor": {
            "type": "perspective",
            "fov": camera["yfov_deg"],
            "fov_axis": "y",
            "to_world": T().look_at(origin=camera["eye"], target=camera["target"], up=camera["up"]),
            "film": {"type": "hdrfilm", "width": width, "height": height, "rfilter": {"type": "box"}},
            "sampler": {"type": "independent", "sample_count": args.mitsuba_spp},
        },
        "light": emitter,
    }
    for k, m in enumerate(scene_json["meshes"]):
        scene_dict[f"mesh_{k}"] = {
            "type": "ply",
            "filename": os.path.join(export, m["file"]),
            # Two-sided, as vplab shades either side of a triangle (Mitsuba's
            # diffuse alone is black from behind).
            "bsdf": {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": m["base_color"][:3]}}},
        }
    images, seconds = {}, 0.0
    for depth in (3, 2):
        scene_dict["integrator"] = {"type": "path", "max_depth": depth, "hide_emitters": True}
        scene = mi.load_dict(scene_dict)
        mi.render(scene, spp=4, seed=99)
        for seed in (1, 2):
            start = time.perf_counter()
            image = mi.render(scene, spp=args.mitsuba_spp, seed=seed)
            images[depth, seed] = np.array(image, dtype=np.float64)[..., :3]
            if seed == 1:
                seconds += time.perf_counter() - start
    runs = [images[3, s] - images[2, s] for s in (1, 2)]
    mitsuba_l = 0.5 * (runs[0] + runs[1])
    mitsuba_se = np.abs(runs[0] - runs[1]) / math.sqrt(2.0)
    # Both radiances, for a look at where they differ.
    for name, image in (("mitsuba_radiance.exr", mitsuba_l), ("vplab_radiance.exr", vplab_l)):
        mi.Bitmap(image.astype(np.float32)).write(os.path.join(args.out, name))

    def relative_error(value, se):
        return math.sqrt(np.mean(luminance(se)[lit] ** 2)) / np.mean(luminance(value)[lit])

    vplab_rel = relative_error(vplab_l, vplab_se)
    mitsuba_rel = relative_error(runs[0], mitsuba_se)
    vplab_s = gt["trace_ms"] / 1000.0
    efficiency = lambda rel, s: 1.0 / (rel * rel * s)
    energy = luminance(vplab_l)[lit].sum() / luminance(mitsuba_l)[lit].sum()
    ratio = efficiency(vplab_rel, vplab_s) / efficiency(mitsuba_rel, seconds)
    result = {
        "scene": args.scene, "size": args.size, "light": light_args, "camera": camera_arg, "variant": args.variant,
        "lit_pixels": int(lit.sum()), "energy_vplab_over_mitsuba": energy,
        "vplab": {"spp": args.vplab_spp, "seconds": vplab_s, "relative_stderr": vplab_rel, "rays": gt["rays"],
                  "rays_per_second": gt["rays_per_second"], "device": timings["device"]["name"]},
        "mitsuba": {"spp": args.mitsuba_spp, "seconds": seconds, "relative_stderr": mitsuba_rel},
        "seconds_to_1_percent": {"vplab": vplab_s * (vplab_rel / 0.01) ** 2, "mitsuba": seconds * (mitsuba_rel / 0.01) ** 2},
        "efficiency_vplab_over_mitsuba": ratio,
    }
    with open(os.path.join(args.out, "comparison.json"), "w") as f:
        json.dump(result, f, indent=2)
    print(f"{args.scene} {args.size}: vplab {vplab_rel:.4f} relative error in {vplab_s:.2f} s ({args.vplab_spp} spp), "
          f"Mitsuba {args.variant} {mitsuba_rel:.4f} in {seconds:.2f} s ({args.mitsuba_spp} spp, both depths)")
    print(f"energy vplab / Mitsuba {energy:.4f}; efficiency vplab / Mitsuba {ratio:.3f} "
          f"(seconds to 1 %: vplab {result['seconds_to_1_percent']['vplab']:.1f}, Mitsuba {result['seconds_to_1_percent']['mitsuba']:.1f})")


if __name__ == "__main__":
    sys.exit(main())

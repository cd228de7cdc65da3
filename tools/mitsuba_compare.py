#!/usr/bin/env python3
"""vplab's ground truth against Mitsuba 3 at equal noise (issue 26, item 6;
emissive surfaces: issue 38, item 5).

    python3 -m venv /tmp/mi && /tmp/mi/bin/pip install mitsuba numpy
    /tmp/mi/bin/python tools/mitsuba_compare.py [--scene cornell] [--size 128x96]
        [--vplab-spp 256] [--mitsuba-spp 64] [--variant scalar_rgb] [--out DIR] [--vplab BIN]
        [--spot POS:DIR:ANGLE[:I] | --point POS[:I] | --scene-emitters] [--camera EYE:TARGET:FOV]

e.g. bevy's Cornell box lit by its own quad (it has no camera: bevy's; a
value that starts with '-' takes '='):
    /tmp/mi/bin/python tools/mitsuba_compare.py --scene ../shared/scenes/bevy_cornell_box/CornellBox.glb \
        --scene-emitters --camera=-278,273,800:-278,273,0:45 --size 64x48

Both renderers see one scene: `vplab info SCENE --export` writes the
geometry vplab loaded (world space, one PLY per draw, each with its base
colour and its emission; textures are not exported, so a textured scene
compares its base colours only, and a textured emitter is refused) and its
cameras; Mitsuba loads the PLYs as two-sided diffuse shapes (vplab shades
either side of a triangle).

What is matched, and how:
- The camera: the scene's first (or --camera), as a Mitsuba `perspective`
  sensor with fov_axis y, look_at(eye, target, up); the same size. Mitsuba
  box-filters each pixel; vplab shades the pixel's centre (its G-buffer), so
  pixels on edges differ, and so does the image's energy where an edge runs
  along a pixel row or column (a box seen square-on: bevy's Cornell box's
  direct light, 1.0085 at 128x96; 0.9998 from vplab at 512x384 averaged over
  4×4 pixels).
- The light: a spot with a hard edge (vplab --spot-inner = the outer angle;
  Mitsuba cutoff_angle = the angle, beam_width 0.01° less), since Mitsuba's
  spot falls off linearly in angle where vplab's falls as glTF's (squared in
  cosine) and the two cannot match in between; or a point light. Intensity in
  W/sr for both. Or, with --scene-emitters (the default for a scene that
  has emitters and no --spot/--point), the scene's emitters alone: vplab
  gets no light option (a scene's punctual lights would join them: refused).
- Emitters: vplab lights a scene by its emissive surfaces besides any
  --spot/--point, so each emissive mesh is a Mitsuba `area` emitter on its
  shape, in every mode: radiance = the material's emissive (W/(m²·sr), the
  same unit in both). Mitsuba's area emitter is one-sided and emits on the
  side of the shading normal; the export writes an emissive draw's normals as
  its winding's geometric normal, so it emits where vplab's does. A
  double-sided emitter is a second shape: the PLY with its winding and
  normals reversed (written here, DIR/export/draw_K_back.ply), moved back
  along its emitting normal by 1e-5 of the scene's diagonal, since of two
  coincident shapes a ray hits either, and one hit from behind emits nothing
  (coincident, bevy's Cornell box lost its quad's upper side: 3 % of the
  bounce).
- The quantity: one bounce of diffuse indirect light. Mitsuba: path tracing
  with max_depth 3 (one indirect bounce) minus max_depth 2 (direct), hidden
  emitters; radiance. vplab: indirect.exr is irradiance E; its radiance is
  albedo(x)/π · E with albedo.exr, and so is its standard error. Also the
  direct light's energy: Mitsuba's max_depth 2 against albedo/π · direct.exr
  (no efficiency: vplab writes no direct standard error). Where the camera
  sees an emitter, hide_emitters does not stop at its surface: Mitsuba (3.7.1
  on) lets camera rays pass through area emitters, where vplab shades the
  emitter's surface (it reflects by its base colour) and leaves its radiance
  out of its irradiance images. Both radiances there differ, so those pixels
  are left out of every sum (not hiding emitters instead would put their
  radiance in each depth's image, with its own noise at their edges, far
  above the bounce's): the pixels of a max_depth 1 render without hidden
  emitters (the emitters the camera sees, 256 samples per pixel) that are
  not black, and their 8 neighbours (the box filter's pixel and vplab's centre
  disagree at an edge).
- The noise: the relative RMS standard error over the pixels vplab lights,
  √mean(Y(se)²) / mean(Y), Y the luminance. vplab's from indirect_stderr.exr;
  Mitsuba's from two independent runs (seeds) of each depth: the per-pixel
  variance of one run's estimate is (a − b)²/2.
- The time: vplab's trace_ms (timings.json: the trace dispatches' GPU time);
  Mitsuba's mi.render wall time of both depths (after one unmeasured render
  that loads the scene and compiles kernels).
- Efficiency: 1 / (relative error² × time), so time to a given noise is
  inversely proportional to it; also against Mitsuba's depth-3 render alone
  (the bounce plus a direct part nearly free of noise for a punctual light:
  its own noise between seeds, its time alone), over every lit pixel and
  over the interior ones (whose 8 neighbours are lit too). And the rays per
  second: vplab's trace against Mitsuba's `depth` integrator (one camera
  ray a sample). The script prints both, their ratio, and the
  energy ratios (vplab over Mitsuba: the indirect over lit pixels, the
  direct over all; neither over an emitter's), and writes comparison.json
  and, for a look at where they differ, both radiances of each
  (mitsuba_radiance.exr, vplab_radiance.exr: the indirect; *_direct.exr).
"""
import argparse
import copy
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


PLY_VERTEX = np.dtype([("p", "<f4", 3), ("n", "<f4", 3)])
PLY_FACE = np.dtype([("count", "u1"), ("i", "<u4", 3)])


def read_ply(path):
    """The vertices and faces of a PLY that `vplab info --export` wrote."""
    data = open(path, "rb").read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    counts = {l.split()[1]: int(l.split()[2]) for l in data[:end].decode().splitlines() if l.startswith("element ")}
    vertices = np.frombuffer(data, PLY_VERTEX, counts["vertex"], end)
    faces = np.frombuffer(data, PLY_FACE, counts["face"], end + vertices.nbytes)
    return vertices, faces


def write_ply(path, vertices, faces):
    with open(path, "wb") as f:
        f.write(("ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\nproperty float y\n"
                 "property float z\nproperty float nx\nproperty float ny\nproperty float nz\nelement face {}\n"
                 "property list uchar uint vertex_indices\nend_header\n").format(len(vertices), len(faces)).encode())
        f.write(vertices.astype(PLY_VERTEX).tobytes())
        f.write(faces.astype(PLY_FACE).tobytes())


def back_side(path, out, offset):
    """A double-sided emitter's back: the draw's PLY (its normals the
    winding's, as the export writes an emitter's) with the winding and the
    normals reversed, moved `offset` along the new normals."""
    vertices, faces = read_ply(path)
    back = vertices.copy()
    back["n"] = -vertices["n"]
    back["p"] = vertices["p"] + offset * back["n"]
    flipped = faces.copy()
    flipped["i"] = faces["i"][:, ::-1]
    write_ply(out, back, flipped)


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
    light.add_argument("--scene-emitters", action="store_true",
                       help="the scene's emissive surfaces alone (default where the scene has them)")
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
    elif scene_json["cameras"]:
        camera = scene_json["cameras"][0]
    else:
        sys.exit(f"{args.scene} has no camera: give --camera EYE:TARGET:FOV")
    emissive = [m for m in scene_json["meshes"] if any(c > 0 for c in m.get("emissive", [0]))]
    for m in emissive:
        if m["emissive_textured"]:
            sys.exit(f"{m['file']} ({m['material']}) emits through a texture, which the export does not write")
    # The scene's emitters alone (on their shapes, below): vplab gets no light option.
    emitters_alone = args.scene_emitters or bool(emissive and not (args.spot or args.point))
    if emitters_alone and not emissive:
        sys.exit(f"--scene-emitters: {args.scene} has no emissive surface")
    if emitters_alone and scene_json["lights"]:
        sys.exit(f"{args.scene}'s emitters alone: it has punctual lights too, which vplab would add to them")
    light_args, emitter = [], None
    if emitters_alone:
        pass
    elif args.point:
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
    vplab_direct = albedo / math.pi * read_exr(mi, os.path.join(vplab_out, "direct.exr"))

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
    }
    if emitter:
        scene_dict["light"] = emitter
    if any(m["double_sided"] for m in emissive):
        # The scene's diagonal, for the back side's offset.
        points = np.concatenate([read_ply(os.path.join(export, m["file"]))[0]["p"] for m in scene_json["meshes"]])
        diagonal = float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))
    for k, m in enumerate(scene_json["meshes"]):
        shape = {
            "type": "ply",
            "filename": os.path.join(export, m["file"]),
            # Two-sided, as vplab shades either side of a triangle (Mitsuba's
            # diffuse alone is black from behind).
            "bsdf": {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": m["base_color"][:3]}}},
        }
        scene_dict[f"mesh_{k}"] = shape
        if m in emissive:
            # One-sided, on the side of the PLY's normals: the winding's.
            shape["emitter"] = {"type": "area", "radiance": {"type": "rgb", "value": m["emissive"]}}
            if m["double_sided"]:
                back = os.path.join(export, m["file"].replace(".ply", "_back.ply"))
                back_side(shape["filename"], back, 1e-5 * diagonal)
                scene_dict[f"mesh_{k}_back"] = dict(copy.deepcopy(shape), filename=back)
    images, seconds, seconds_by_depth = {}, 0.0, {}
    for depth in (3, 2):
        scene_dict["integrator"] = {"type": "path", "max_depth": depth, "hide_emitters": True}
        scene = mi.load_dict(scene_dict)
        mi.render(scene, spp=4, seed=99)
        for seed in (1, 2):
            start = time.perf_counter()
            image = mi.render(scene, spp=args.mitsuba_spp, seed=seed)
            images[depth, seed] = np.array(image, dtype=np.float64)[..., :3]
            if seed == 1:
                seconds_by_depth[depth] = time.perf_counter() - start
                seconds += seconds_by_depth[depth]
    runs = [images[3, s] - images[2, s] for s in (1, 2)]
    mitsuba_l = 0.5 * (runs[0] + runs[1])
    mitsuba_se = np.abs(runs[0] - runs[1]) / math.sqrt(2.0)
    mitsuba_direct = 0.5 * (images[2, 1] + images[2, 2])
    # Mitsuba's ray speed on these cores: its `depth` integrator (one camera
    # ray a sample, nothing else), timed after a warm-up render.
    scene_dict["integrator"] = {"type": "depth"}
    depth_scene = mi.load_dict(scene_dict)
    mi.render(depth_scene, spp=4, seed=99)
    start = time.perf_counter()
    mi.render(depth_scene, spp=args.mitsuba_spp, seed=1)
    camera_rays_per_second = width * height * args.mitsuba_spp / (time.perf_counter() - start)
    # The pixels where the camera sees an emitter, and their neighbours: left out.
    seen = np.zeros((height, width), dtype=bool)
    if emissive:
        scene_dict["integrator"] = {"type": "path", "max_depth": 1, "hide_emitters": False}
        image = mi.render(mi.load_dict(scene_dict), spp=256, seed=3)
        hit = np.pad(luminance(np.array(image, dtype=np.float64)[..., :3]) > 0, 1)
        for dy in (-1, 0, 1):
            for dx in (-1, 0, 1):
                seen |= hit[1 + dy:1 + dy + height, 1 + dx:1 + dx + width]
    lit = (luminance(vplab_l) > 0) & ~seen
    # Both radiances, for a look at where they differ.
    for name, image in (("mitsuba_radiance.exr", mitsuba_l), ("vplab_radiance.exr", vplab_l),
                        ("mitsuba_direct.exr", mitsuba_direct), ("vplab_direct.exr", vplab_direct)):
        mi.Bitmap(image.astype(np.float32)).write(os.path.join(args.out, name))

    def relative_error(value, se):
        return math.sqrt(np.mean(luminance(se)[lit] ** 2)) / np.mean(luminance(value)[lit])

    vplab_rel = relative_error(vplab_l, vplab_se)
    mitsuba_rel = relative_error(runs[0], mitsuba_se)
    # Mitsuba by its depth-3 render alone (it holds the bounce, and a direct
    # part nearly free of noise for a punctual light): its own noise between
    # the seeds against the bounce's mean, its time alone; and both measures
    # over the interior pixels (lit, and so are their 8 neighbours): a box
    # filter's edges add noise there that pixel centres do not have.
    depth3_se = np.abs(images[3, 1] - images[3, 2]) / math.sqrt(2.0)
    mitsuba_rel_depth3 = relative_error(runs[0], depth3_se)
    padded = np.pad(lit, 1)
    interior = lit.copy()
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            interior &= padded[1 + dy:1 + dy + height, 1 + dx:1 + dx + width]

    def interior_error(value, se):
        return math.sqrt(np.mean(luminance(se)[interior] ** 2)) / np.mean(luminance(value)[interior])
    vplab_s = gt["trace_ms"] / 1000.0
    efficiency = lambda rel, s: 1.0 / (rel * rel * s)
    energy = luminance(vplab_l)[lit].sum() / luminance(mitsuba_l)[lit].sum()
    direct_energy = luminance(vplab_direct)[~seen].sum() / luminance(mitsuba_direct)[~seen].sum()
    ratio = efficiency(vplab_rel, vplab_s) / efficiency(mitsuba_rel, seconds)
    result = {
        "scene": args.scene, "size": args.size, "light": light_args or "the scene's emitters", "camera": camera_arg, "variant": args.variant,
        "emitters": [m["file"] for m in emissive],
        "lit_pixels": int(lit.sum()), "emitter_pixels_left_out": int(seen.sum()), "energy_vplab_over_mitsuba": energy,
        "direct_energy_vplab_over_mitsuba": direct_energy,
        "vplab": {"spp": args.vplab_spp, "seconds": vplab_s, "relative_stderr": vplab_rel, "rays": gt["rays"],
                  "rays_per_second": gt["rays_per_second"], "device": timings["device"]["name"]},
        "mitsuba": {"spp": args.mitsuba_spp, "seconds": seconds, "relative_stderr": mitsuba_rel,
                    "depth_integrator_rays_per_second": camera_rays_per_second},
        "seconds_to_1_percent": {"vplab": vplab_s * (vplab_rel / 0.01) ** 2, "mitsuba": seconds * (mitsuba_rel / 0.01) ** 2},
        "efficiency_vplab_over_mitsuba": ratio,
        "mitsuba_depth3": {"seconds": seconds_by_depth[3], "relative_stderr": mitsuba_rel_depth3},
        "efficiency_vplab_over_mitsuba_depth3": efficiency(vplab_rel, vplab_s) / efficiency(mitsuba_rel_depth3, seconds_by_depth[3]),
        "interior_pixels": int(interior.sum()),
        "efficiency_vplab_over_mitsuba_depth3_interior": efficiency(interior_error(vplab_l, vplab_se), vplab_s)
        / efficiency(interior_error(runs[0], depth3_se), seconds_by_depth[3]),
    }
    with open(os.path.join(args.out, "comparison.json"), "w") as f:
        json.dump(result, f, indent=2)
    print(f"{args.scene} {args.size}: vplab {vplab_rel:.4f} relative error in {vplab_s:.2f} s ({args.vplab_spp} spp), "
          f"Mitsuba {args.variant} {mitsuba_rel:.4f} in {seconds:.2f} s ({args.mitsuba_spp} spp, both depths)")
    print(f"energy vplab / Mitsuba {energy:.4f} (direct {direct_energy:.4f}); efficiency vplab / Mitsuba {ratio:.3f} "
          f"(seconds to 1 %: vplab {result['seconds_to_1_percent']['vplab']:.1f}, Mitsuba {result['seconds_to_1_percent']['mitsuba']:.1f})")
    print(f"rays per second: vplab's trace {gt['rays_per_second'] / 1e6:.2f} M, Mitsuba's depth integrator "
          f"{camera_rays_per_second / 1e6:.2f} M (ratio {gt['rays_per_second'] / camera_rays_per_second:.3f})")
    print(f"against Mitsuba's depth-3 render alone ({seconds_by_depth[3]:.2f} s, relative error {mitsuba_rel_depth3:.4f}): "
          f"efficiency {result['efficiency_vplab_over_mitsuba_depth3']:.3f}; over the {int(interior.sum())} interior pixels "
          f"{result['efficiency_vplab_over_mitsuba_depth3_interior']:.3f}")


if __name__ == "__main__":
    sys.exit(main())

//! VPL visibility (`--vpl-visibility`, SPEC §3): shadow rays through the
//! ground truth's BVH and imperfect shadow maps, against what they must be.
//!
//! The scene is the corner with a blocker: a floor (y = 0, x and z in
//! [0, 1]), a wall (x = 0) and, at x = 0.5, a quad (y in [0, 1.2], z in
//! [−0.2, 1.2]) that hides the wall and the floor before it from every
//! point of the floor beyond it (a segment from (x, 0, z), x > 0.5, to the
//! wall crosses x = 0.5 below y = 0.5 and within the wall's z range). A
//! point light at (0.25, 0.8, 0.5) lights only what lies before the
//! blocker, so every VPL is hidden from the floor beyond it: there the
//! indirect light is exactly 0 with visibility, and positive without.
mod common;
use common::gltf_files::Mesh;
use common::{dvec, px3, render_checked_with, segment_hits, vpl_irradiance_f64};
use glam::{DVec3, Vec3};
use vplab::render::RenderRun;

const LIGHT: &str = "0.25,0.8,0.5:1";
const CAMERA: &str = "1.6,1.4,0.5:0.6,0,0.5:60";

fn blocked_corner(dir: &std::path::Path) -> String {
    let mut mesh = Mesh::default();
    mesh.quad([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 0.0, 0.0]], [0.0, 1.0, 0.0])
        .quad([[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 1.0], [0.0, 0.0, 1.0]], [1.0, 0.0, 0.0])
        .quad([[0.5, 0.0, -0.2], [0.5, 0.0, 1.2], [0.5, 1.2, 1.2], [0.5, 1.2, -0.2]], [-1.0, 0.0, 0.0]);
    mesh.write(dir, "blocked_corner.gltf")
}

fn render(scene: &str, technique: &str, extra: &[&str]) -> RenderRun {
    let mut args =
        vec!["--scene", scene, "--technique", technique, "--point", LIGHT, "--camera", CAMERA, "--frames", "1", "--warmup", "0"];
    args.extend(extra);
    render_checked_with(&args, true)
}

/// The floor pixels beyond the blocker (x > 0.55: no pixel's footprint
/// reaches the blocker's foot), by their G-buffer position and normal.
fn hidden_floor(run: &RenderRun) -> Vec<usize> {
    let o = &run.outputs;
    (0..(o.width * o.height) as usize)
        .filter(|&i| {
            let (p, n) = (px3(&o.position, i), px3(&o.normal, i));
            n[1] > 0.99 && p[1].abs() < 1e-4 && p[0] > 0.55 && (0.0..=1.0).contains(&p[2])
        })
        .collect()
}

#[test]
fn rays_hide_every_vpl_behind_an_occluder() {
    let dir = tempfile::tempdir().unwrap();
    let scene = blocked_corner(dir.path());
    let sizes = ["--size", "48x40", "--indirect-size", "24x20", "--rsm-size", "24x24"];
    for (technique, extra) in [("exhaustive", &[][..]), ("rsm", &["--vpls", "256"][..]), ("sii", &["--vpls", "256"][..])] {
        let args: Vec<&str> = sizes.iter().chain(extra).copied().collect();
        let none = render(&scene, technique, &args);
        let floor = hidden_floor(&none);
        assert!(floor.len() > 150, "{technique}: {} floor pixels beyond the blocker", floor.len());
        let mean = |run: &RenderRun| floor.iter().map(|&i| run.outputs.indirect[3 * i] as f64).sum::<f64>() / floor.len() as f64;
        let lit = none.outputs.indirect.iter().fold(0.0f32, |a, &b| a.max(b)) as f64;
        assert!(mean(&none) > 1e-3 * lit, "{technique} without visibility: {} there (largest {lit})", mean(&none));
        let rays = render(&scene, technique, &[&args[..], &["--vpl-visibility", "rays"]].concat());
        assert_eq!(hidden_floor(&rays), floor, "{technique}: the same pixels");
        let leaks: Vec<_> = floor.iter().filter(|&&i| px3(&rays.outputs.indirect, i) != [0.0; 3]).collect();
        assert!(leaks.is_empty(), "{technique} with rays: {} of {} hidden pixels lit", leaks.len(), floor.len());
        // Elsewhere light still arrives, and the rays were counted.
        assert!(rays.outputs.indirect.iter().any(|&v| v > 0.0), "{technique} with rays: no light at all");
        let counted = &rays.parameters["visibility"]["rays"];
        assert!(counted["lighting"].as_u64().unwrap() > 0, "{technique}: {counted}");
    }
}

#[test]
fn exhaustive_with_rays_is_the_f64_sum_with_visibility() {
    // Every RSM texel a VPL, each with a shadow ray, against the double-
    // precision sum over the RSM read back, visibility by segment tests
    // against the scene's triangles here, between the two points each off
    // its surface along its normal by 1e-4 (the shaders' offset is 4 float
    // steps, about 1e-7 here). A pair whose segment grazes an edge may go
    // either way: a pixel may differ by the VPLs it holds, so most pixels
    // must agree to 1e-4 and every one to 2%.
    let dir = tempfile::tempdir().unwrap();
    let scene_path = blocked_corner(dir.path());
    let sizes = ["--size", "32x24", "--indirect-size", "32x24", "--rsm-size", "12x12", "--vpl-visibility", "rays"];
    let run = render(&scene_path, "exhaustive", &sizes);
    let scene = vplab::scene::Scene::load(&scene_path).unwrap();
    let rsm = run.rsm.as_ref().unwrap();
    let o = &run.outputs;
    let p = &run.parameters["indirect"];
    let (k, d_min) = (p["vpl_disc_scale_k"].as_f64().unwrap(), p["vpl_min_distance_m"].as_f64().unwrap());
    let triangles: Vec<[Vec3; 3]> =
        scene.indices.chunks(3).map(|t| [0, 1, 2].map(|j| Vec3::from(scene.positions[t[j] as usize]))).collect();
    let visible = |a: Vec3, b: Vec3| !triangles.iter().any(|t| segment_hits(a, b - a, t[0], t[1], t[2]));
    let pixels: Vec<usize> = (0..(o.width * o.height) as usize).filter(|&i| dvec(px3(&o.normal, i)).length() > 0.5).collect();
    let (mut sums, mut unshadowed) = (Vec::new(), Vec::new());
    for &i in &pixels {
        let (x, n) = (dvec(px3(&o.position, i)), dvec(px3(&o.normal, i)).normalize());
        let (mut with, mut without) = (DVec3::ZERO, DVec3::ZERO);
        for ((pos, np), flux) in rsm.position.iter().zip(&rsm.normal).zip(&rsm.flux) {
            let e = vpl_irradiance_f64(x, n, (*pos, *np, *flux), k, d_min);
            if e == DVec3::ZERO {
                continue;
            }
            without += e;
            let from = (x + n * 1e-4).as_vec3();
            let to = (dvec([pos[0], pos[1], pos[2]]) + dvec(*np).normalize() * 1e-4).as_vec3();
            if visible(from, to) {
                with += e;
            }
        }
        sums.push(with);
        unshadowed.push(without);
    }
    let largest = sums.iter().map(|s| s.max_element()).fold(0.0, f64::max);
    assert!(largest > 0.0);
    let relative: Vec<f64> = pixels
        .iter()
        .zip(&sums)
        .map(|(&i, e)| (dvec(px3(&o.indirect, i)) - *e).abs().max_element() / (e.max_element() + 1e-4 * largest))
        .collect();
    let agreeing = relative.iter().filter(|&&r| r < 1e-4).count();
    let worst = relative.iter().fold(0.0f64, |a, &b| a.max(b));
    assert!(agreeing as f64 > 0.97 * pixels.len() as f64, "{agreeing} of {} pixels agree to 1e-4", pixels.len());
    assert!(worst < 0.02, "worst pixel off by {worst:e} (relative)");
    // Visibility matters here: it removes a fifth of the light or more from many pixels.
    let shadowed = sums.iter().zip(&unshadowed).filter(|(w, u)| w.max_element() < 0.8 * u.max_element()).count();
    assert!(shadowed > pixels.len() / 5, "only {shadowed} of {} pixels lose light to visibility", pixels.len());
}

fn rmse(a: &[f32], b: &[f32]) -> f64 {
    (a.iter().zip(b).map(|(x, y)| (*x as f64 - *y as f64).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
}

#[test]
fn imperfect_shadow_maps_converge_to_rays() {
    // The same VPLs (one seed) with ISM of more points and larger maps at
    // each step, against shadow rays: the error falls at every step, and
    // the last step removes most of what ignoring visibility costs.
    let dir = tempfile::tempdir().unwrap();
    let scene = blocked_corner(dir.path());
    let base = ["--size", "48x40", "--indirect-size", "48x40", "--rsm-size", "32x32", "--vpls", "128"];
    let rays = render(&scene, "sii", &[&base[..], &["--vpl-visibility", "rays"]].concat()).outputs.indirect;
    let none = rmse(&render(&scene, "sii", &base).outputs.indirect, &rays);
    let mut errors = Vec::new();
    for (points, size) in [("32", "4"), ("256", "16"), ("4096", "64")] {
        let ism = ["--vpl-visibility", "ism", "--ism-points-per-vpl", points, "--ism-size", size, "--ism-points", "524288"];
        errors.push(rmse(&render(&scene, "sii", &[&base[..], &ism[..]].concat()).outputs.indirect, &rays));
    }
    assert!(errors.windows(2).all(|w| w[1] < w[0]), "ISM against rays: {errors:?} (none: {none})");
    assert!(errors[2] < 0.5 * none, "ISM against rays: {errors:?}, none {none}");
}

/// The image's energy (every channel of every pixel; before the blur when
/// interleaved, where each pixel holds its own sub-buffer's estimate).
fn energy(run: &RenderRun) -> f64 {
    match &run.interleave {
        Some(il) => il.merged.chunks(4).map(|p| (p[0] + p[1] + p[2]) as f64).sum(),
        None => run.outputs.indirect.iter().map(|&v| v as f64).sum(),
    }
}

#[test]
fn interleaving_with_rays_is_unbiased() {
    // Over 48 seeds the mean energy of the RSM gather with rays, at 1x1 and
    // interleaved 2x2, equals exhaustive with rays (its converged value)
    // within 3 standard errors of the mean plus 0.5%, and the standard
    // error is small enough (≤ 0.8%) for a 3% bias to show: 4096 samples a
    // pixel at 1x1, 8192 split over the 2x2 sub-buffers (every pixel draws
    // the same offsets, so the image's energy is as noisy as one pixel's:
    // 16 seeds of 2048 samples had 1.4% and 2.0%). Their shadow rays are
    // traced in batches; traced one per sample through texel buffers, 4096
    // samples a pixel passed lavapipe's loop limit in some 4x4 blocks of
    // fragments (the count says so, and this test would fail). (SII here,
    // unbiased with unbounded splats and texel discs, had a standard error
    // of 8-10% over 16 seeds at 256-512 VPLs: its VPLs next to the seams
    // make the energy heavy-tailed, too noisy to test this way.)
    let dir = tempfile::tempdir().unwrap();
    let scene = blocked_corner(dir.path());
    // The kernel's distance clamp at 5% of the diagonal bounds a VPL next to
    // its receiver (at the seams), whose spikes would need many more seeds.
    let base = [
        "--size",
        "24x18",
        "--indirect-size",
        "24x18",
        "--rsm-size",
        "24x24",
        "--vpl-visibility",
        "rays",
        "--vpl-min-distance",
        "0.05",
    ];
    let reference = energy(&render(&scene, "exhaustive", &base));
    assert!(reference > 0.0);
    for (technique, pattern, vpls) in [("rsm", "1x1", "4096"), ("rsm", "2x2", "8192")] {
        let energies: Vec<f64> = (1..=48u64)
            .map(|seed| {
                let seed = seed.to_string();
                let extra = ["--pattern", pattern, "--vpls", vpls, "--seed", &seed, "--interleave", "always"];
                energy(&render(&scene, technique, &[&base[..], &extra[..]].concat()))
            })
            .collect();
        let n = energies.len() as f64;
        let mean = energies.iter().sum::<f64>() / n;
        let se = (energies.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt();
        let (bias, se) = (mean / reference - 1.0, se / reference);
        eprintln!("{technique} {pattern}: mean energy {bias:+.4} off exhaustive with rays, standard error {se:.4}");
        assert!(se < 0.008, "{technique} {pattern}: standard error {se:.4}");
        assert!(
            bias.abs() < 0.005 + 3.0 * se,
            "{technique} {pattern}: mean energy {bias:+.4} off exhaustive with rays (se {se:.4})"
        );
    }
}

#[test]
fn exhaustive_casts_one_ray_for_every_pair_with_a_positive_kernel() {
    // The blocked corner under a sun, every RSM texel a VPL, the indirect
    // buffer at the output's size (no upsample recomputation): the rays the
    // GPU counted are exactly the (pixel, texel) pairs whose flux, cos θ_p
    // and cos θ_x are all positive, counted here from the images read back.
    // The scene's surfaces are axis-aligned, so every sign is exact.
    let dir = tempfile::tempdir().unwrap();
    let scene = blocked_corner(dir.path());
    let args = [
        "--scene",
        &scene,
        "--technique",
        "exhaustive",
        "--sun",
        "-1,-1,-0.5:1",
        "--camera",
        CAMERA,
        "--frames",
        "1",
        "--warmup",
        "0",
        "--size",
        "32x24",
        "--indirect-size",
        "32x24",
        "--rsm-size",
        "16x16",
        "--vpl-visibility",
        "rays",
    ];
    let run = render_checked_with(&args, true);
    let (o, rsm) = (&run.outputs, run.rsm.as_ref().unwrap());
    let mut pairs = 0u64;
    for i in 0..(o.width * o.height) as usize {
        let n = dvec(px3(&o.normal, i));
        if n.length() < 0.5 {
            continue;
        }
        let (x, n) = (dvec(px3(&o.position, i)), n.normalize());
        for ((p, np), flux) in rsm.position.iter().zip(&rsm.normal).zip(&rsm.flux) {
            let v = x - DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64);
            if flux.iter().any(|&f| f > 0.0) && dvec(*np).dot(v) > 0.0 && -n.dot(v) > 0.0 {
                pairs += 1;
            }
        }
    }
    let counted = &run.parameters["visibility"]["rays"];
    assert!(pairs > 5_000, "{pairs} pairs");
    assert_eq!(counted["lighting"].as_u64(), Some(pairs), "{counted}");
    assert_eq!(counted["upsample"].as_u64(), Some(0), "{counted}");
    assert_eq!(counted["measured_frames_lighting"].as_u64(), Some(pairs), "{counted}");
}

/// The median over pixels of |a − b| / b (channels summed), over the
/// pixels where b is above 1 % of its 99th percentile.
fn median_relative_error(a: &[f32], b: &[f32]) -> f64 {
    let sums = |v: &[f32]| -> Vec<f64> { v.chunks(3).map(|c| c.iter().map(|&x| x as f64).sum()).collect() };
    let (a, b) = (sums(a), sums(b));
    let mut sorted = b.clone();
    sorted.sort_by(f64::total_cmp);
    let floor = 0.01 * sorted[sorted.len() * 99 / 100];
    let mut e: Vec<f64> = a.iter().zip(&b).filter(|(_, &r)| r > floor).map(|(x, r)| (x - r).abs() / r).collect();
    e.sort_by(f64::total_cmp);
    e[e.len() / 2]
}

#[test]
fn imperfect_shadow_maps_hold_as_vpls_grow() {
    // The spot-lit Cornell box, SII with texel discs at 256, 1024 and 4096
    // VPLs, ISM of 16² maps from 512 points per VPL out of a set of N × 512
    // (every VPL its own points; the defaults, 32² from 4096, cost 8 times
    // as much here), against shadow rays at the same VPLs (one seed: the
    // same VPLs): ISM's own error never grows with N, and stays well under
    // what ignoring visibility costs. (Subsets i + N·j of a fixed 2^19
    // points left each VPL 2^19/N distinct points once N × 512 passed it:
    // at 16384 VPLs, 32.)
    let base = [
        "--scene",
        "cornell",
        "--technique",
        "sii",
        "--frames",
        "1",
        "--warmup",
        "0",
        "--size",
        "64x48",
        "--indirect-size",
        "64x48",
        "--rsm-size",
        "64x64",
        "--vpl-disc-area",
        "texel",
        "--ism-size",
        "16",
        "--ism-points-per-vpl",
        "512",
    ];
    let (mut errors, mut none_errors) = (Vec::new(), Vec::new());
    for vpls in ["256", "1024", "4096"] {
        let args = [&base[..], &["--vpls", vpls]].concat();
        let rays = render_checked_with(&[&args[..], &["--vpl-visibility", "rays"]].concat(), false);
        let ism = render_checked_with(&[&args[..], &["--vpl-visibility", "ism"]].concat(), false);
        let none = render_checked_with(&args, false);
        let p = &ism.parameters["visibility"]["ism"];
        assert_eq!(p["points_disjoint"], true, "{p}");
        assert_eq!(p["points"].as_u64(), Some(512 * vpls.parse::<u64>().unwrap()), "{p}");
        assert_eq!(p["distinct_points_per_vpl"].as_u64(), Some(512), "{p}");
        errors.push(median_relative_error(&ism.outputs.indirect, &rays.outputs.indirect));
        let sum = |v: &[f32]| v.iter().map(|&x| x as f64).sum::<f64>();
        let (darker, brighter) =
            ism.outputs.indirect.chunks(3).zip(rays.outputs.indirect.chunks(3)).fold((0, 0), |(d, b), (i, r)| {
                let (i, r) = (i.iter().sum::<f32>(), r.iter().sum::<f32>());
                (d + (i < 0.95 * r) as usize, b + (i > 1.05 * r) as usize)
            });
        eprintln!(
            "{vpls} VPLs: ISM's energy {:.4} of rays', {darker} pixels darker by over 5 %, {brighter} brighter",
            sum(&ism.outputs.indirect) / sum(&rays.outputs.indirect)
        );
        none_errors.push(median_relative_error(&none.outputs.indirect, &rays.outputs.indirect));
    }
    eprintln!("median relative error against rays at 256, 1024, 4096 VPLs: ism {errors:?}, none {none_errors:?}");
    assert!(errors.windows(2).all(|w| w[1] <= w[0] * 1.05), "ISM against rays: {errors:?}");
    assert!(errors.iter().zip(&none_errors).all(|(e, n)| *e < 0.5 * n), "ISM {errors:?}, none {none_errors:?}");
}

#[test]
fn imperfect_shadow_maps_are_the_same_bits_from_one_or_64_invocations_per_vpl() {
    // One invocation per VPL (a CPU device's default) and a workgroup of 64
    // per VPL (a GPU's: atomicMin of the distances' bits, barriers between
    // the pull-push levels) render the same maps, so the same image.
    let dir = tempfile::tempdir().unwrap();
    let scene = blocked_corner(dir.path());
    let base = ["--size", "48x40", "--indirect-size", "24x20", "--rsm-size", "32x32", "--vpls", "256", "--vpl-visibility", "ism"];
    let one = render(&scene, "sii", &[&base[..], &["--ism-threads-per-vpl", "1"]].concat());
    let many = render(&scene, "sii", &[&base[..], &["--ism-threads-per-vpl", "64"]].concat());
    assert_eq!(one.parameters["visibility"]["ism"]["threads_per_vpl"], 1);
    assert_eq!(many.parameters["visibility"]["ism"]["threads_per_vpl"], 64);
    assert!(one.outputs.indirect.iter().any(|&v| v > 0.0));
    let bits = |r: &RenderRun| r.outputs.indirect.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert!(bits(&one) == bits(&many), "the two images differ");
    // And ISM shadows here: the hidden floor is darker than without it.
    let none = render(&scene, "sii", &base[..base.len() - 2]);
    let floor = hidden_floor(&none);
    let mean = |r: &RenderRun| floor.iter().map(|&i| r.outputs.indirect[3 * i] as f64).sum::<f64>();
    assert!(mean(&one) < 0.8 * mean(&none), "ISM {} against none {}", mean(&one), mean(&none));
}

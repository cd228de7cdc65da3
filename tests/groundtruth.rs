//! The ground truth (`--technique groundtruth`, src/trace/, shaders/trace.comp)
//! against values computed here: the corner's exact one-bounce irradiance
//! (no occluder: it must agree within its own stated standard error), and,
//! with occluders, an independent CPU estimate by brute-force ray casting
//! (under a spot, a point light, and bevy's Cornell box lit by its own quad).
mod common;
use common::{corner_exact, dvec, px3, render_checked};
use glam::DVec3;

/// Per pixel of a corner render: (exact E, traced E, its standard error).
fn corner_pixels(run: &vplab::render::RenderRun) -> Vec<(f64, f64, f64)> {
    let o = &run.outputs;
    let stderr = o.indirect_stderr.as_ref().expect("groundtruth writes indirect_stderr");
    let mut out = Vec::new();
    for i in 0..(o.width * o.height) as usize {
        let Some(exact) = corner_exact(dvec(px3(&o.position, i)), dvec(px3(&o.normal, i)), 0.02) else { continue };
        out.push((exact, px3(&o.indirect, i)[0] as f64, px3(stderr, i)[0] as f64));
    }
    out
}

#[test]
fn corner_ground_truth_matches_the_exact_irradiance_within_its_standard_error() {
    let run = render_checked(&[
        "--scene",
        "corner",
        "--technique",
        "groundtruth",
        "--size",
        "96x72",
        "--spp",
        "256",
        "--target-error",
        "0",
    ]);
    let px = corner_pixels(&run);
    eprintln!("{} pixels", px.len());
    assert!(px.len() > 1500, "{} pixels", px.len());
    // Unbiased with a right standard error (common::stated_errors: pooled,
    // as a pixel's standard error has three degrees of freedom).
    let pairs: Vec<(f64, f64)> = px.iter().map(|&(exact, got, se)| (got - exact, se)).collect();
    let e = common::stated_errors(&pairs);
    eprintln!("bias {} s.e., rms error {} s.e., within t3's 99 %: {}", e.bias, e.ratio, e.within);
    // The mean error over n pixels has a standard error of 1/√n of theirs
    // (a bias of 1% of a pixel's standard error over 2000 pixels is 0.45 of that).
    assert!(e.bias.abs() < 4.0 / (e.n as f64).sqrt() + 0.05, "bias {} standard errors", e.bias);
    assert!(e.within > 0.98, "{} of the pixels within t3's 99 % point", e.within);
    assert!((0.8..1.25).contains(&e.ratio), "rms error {} standard errors: the stated standard error is off", e.ratio);
    // And the energy: the image's sum within 0.5% of the exact.
    let (got, exact): (f64, f64) = px.iter().fold((0.0, 0.0), |(a, b), p| (a + p.1, b + p.0));
    assert!((got / exact - 1.0).abs() < 5e-3, "energy {got} vs exact {exact}");
    let gt = &run.parameters["groundtruth"];
    assert_eq!(gt["spp"], 256, "{gt}");
}

/// A scene's triangles, vertex normals and albedos in f64, for the CPU estimate.
struct CpuScene {
    tris: Vec<[DVec3; 3]>,
    normals: Vec<[DVec3; 3]>,
    albedo: Vec<DVec3>,
}

impl CpuScene {
    fn new(scene: &vplab::scene::Scene) -> CpuScene {
        let p = |i: u32| dvec(scene.positions[i as usize]);
        let tris = scene.indices.chunks(3).map(|t| [p(t[0]), p(t[1]), p(t[2])]).collect();
        let n = |i: u32| dvec(scene.normals[i as usize]);
        let normals = scene.indices.chunks(3).map(|t| [n(t[0]), n(t[1]), n(t[2])]).collect();
        let mut albedo = vec![DVec3::ZERO; scene.triangle_count()];
        for d in &scene.draws {
            let f = scene.materials[d.material as usize].base_color_factor;
            for t in d.first_index / 3..(d.first_index + d.index_count) / 3 {
                albedo[t as usize] = DVec3::new(f[0] as f64, f[1] as f64, f[2] as f64);
            }
        }
        CpuScene { tris, normals, albedo }
    }

    /// The nearest triangle the ray meets at t in (t_min, t_max), by trying
    /// every one: (t, triangle, barycentrics of its second and third vertex).
    fn nearest(&self, o: DVec3, d: DVec3, t_min: f64, t_max: f64) -> Option<(f64, usize, f64, f64)> {
        let mut best = None;
        let mut t_best = t_max;
        for (i, [a, b, c]) in self.tris.iter().enumerate() {
            let (e1, e2) = (*b - *a, *c - *a);
            let pv = d.cross(e2);
            let det = e1.dot(pv);
            if det.abs() < 1e-300 {
                continue;
            }
            let s = o - *a;
            let u = s.dot(pv) / det;
            let q = s.cross(e1);
            let v = d.dot(q) / det;
            let t = e2.dot(q) / det;
            if (0.0..=1.0).contains(&u) && v >= 0.0 && u + v <= 1.0 && t > t_min && t < t_best {
                t_best = t;
                best = Some((t, i, u, v));
            }
        }
        best
    }
}

/// SPEC §3's spot (I · falloff · cos / d²) or point light (I · cos / d²) at
/// p (unit normal n), visibility aside; and the unit direction and distance
/// to the light.
fn spot_irradiance(light: &vplab::scene::Light, p: DVec3, n: DVec3) -> (DVec3, DVec3, f64) {
    let (position, intensity, cone) = match *light {
        vplab::scene::Light::Spot { position, direction, intensity, inner_cone, outer_cone } => {
            (position, intensity, Some((direction, inner_cone, outer_cone)))
        }
        vplab::scene::Light::Point { position, intensity } => (position, intensity, None),
        _ => panic!("a spot or point light"),
    };
    let to_light = dvec(position.to_array()) - p;
    let dist = to_light.length();
    let l = to_light / dist;
    let falloff = cone.map_or(1.0, |(direction, inner_cone, outer_cone)| {
        let (cos_o, cos_i) = ((outer_cone as f64).cos(), (inner_cone.min(outer_cone) as f64).cos());
        let cd = dvec(direction.normalize().to_array()).dot(-l);
        let t = ((cd - cos_o) / (cos_i - cos_o).max(0.001)).clamp(0.0, 1.0);
        t * t
    });
    (dvec(intensity.to_array()) * falloff * n.dot(l).max(0.0) / (dist * dist), l, dist)
}

/// The mean of n samples from their sum and sum of squares, and its
/// standard error (the sample variance, n − 1).
fn mean_and_stderr(sum: f64, sum2: f64, n: u32) -> (f64, f64) {
    let n = n as f64;
    let mean = sum / n;
    let var = ((sum2 - n * mean * mean) / (n - 1.0)).max(0.0);
    (mean, (var / n).sqrt())
}

/// One cosine-weighted direction from x (unit normal n) by two uniforms
/// of `rng`, and what it meets, brute force: (the hit y, its geometric
/// normal facing the ray's origin, its shading normal on that side, its
/// triangle). The origin is off x along n by `eps`.
fn cosine_hit(
    s: &CpuScene,
    rng: &mut vplab::sampling::SplitMix64,
    x: DVec3,
    n: DVec3,
    eps: f64,
) -> Option<(DVec3, DVec3, DVec3, usize)> {
    let t_axis = if n.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
    let (u, v) = (n.cross(t_axis).normalize(), n.cross(n.cross(t_axis).normalize()));
    let (r1, r2) = (rng.next_f64(), rng.next_f64());
    let (r, phi) = (r1.sqrt(), std::f64::consts::TAU * r2);
    let d = (u * (r * phi.cos()) + v * (r * phi.sin()) + n * (1.0 - r1).max(0.0).sqrt()).normalize();
    let (t, tri, bu, bv) = s.nearest(x + n * eps, d, 0.0, f64::INFINITY)?;
    let [a, b, c] = s.tris[tri];
    let mut ng = (b - a).cross(c - a).normalize();
    if ng.dot(d) > 0.0 {
        ng = -ng;
    }
    // The shading normal, on the geometric normal's side.
    let [n0, n1, n2] = s.normals[tri];
    let mut ns = (n0 * (1.0 - bu - bv) + n1 * bu + n2 * bv).normalize();
    if ns.dot(ng) < 0.0 {
        ns = -ns;
    }
    Some((x + n * eps + d * t, ng, ns, tri))
}

/// An independent estimate of E(x): cosine-weighted directions only, brute
/// force intersection, in f64; its mean and standard error (first channel).
fn cpu_estimate(s: &CpuScene, light: &vplab::scene::Light, x: DVec3, n: DVec3, samples: u32, seed: u64) -> (f64, f64) {
    let mut rng = vplab::sampling::SplitMix64(seed);
    // Off the surface by more than the G-buffer position's f32 rounding.
    let eps = 1e-5;
    let (mut sum, mut sum2) = (0.0, 0.0);
    for _ in 0..samples {
        let mut value = 0.0;
        if let Some((y, ng, ns, tri)) = cosine_hit(s, &mut rng, x, n, eps) {
            // Lit where the light reaches the side seen (geometric normal);
            // its irradiance there by the shading normal.
            let (e, l, dist) = spot_irradiance(light, y, ng);
            if e.x > 0.0 && s.nearest(y + ng * eps, l, 0.0, dist).is_none() {
                value = s.albedo[tri].x * spot_irradiance(light, y, ns).0.x;
            }
        }
        sum += value;
        sum2 += value * value;
    }
    mean_and_stderr(sum, sum2, samples)
}

/// The ground truth of the Cornell box under `light` (extra arguments)
/// against the CPU estimate on every 4th pixel: z-scores near N(0, 1).
fn cornell_against_the_cpu(light: &[&str]) -> vplab::render::RenderRun {
    against_the_cpu("cornell", light, 4)
}

/// The ground truth of `scene` (extra arguments) against the CPU estimate
/// on every `step`th pixel.
fn against_the_cpu(scene: &str, light: &[&str], step: usize) -> vplab::render::RenderRun {
    let size = ["--size", "48x36"];
    let args = [&size[..], &["--scene", scene, "--technique", "groundtruth", "--spp", "512", "--target-error", "0"], light];
    let gt = render_checked(&args.concat());
    let scene = vplab::scene::Scene::load(scene).unwrap();
    let cpu = CpuScene::new(&scene);
    let o = &gt.outputs;
    let stderr = o.indirect_stderr.as_ref().unwrap();
    let mut z = Vec::new();
    for i in (0..(o.width * o.height) as usize).step_by(step) {
        let normal = px3(&o.normal, i);
        if normal == [0.0; 3] {
            continue;
        }
        let (x, n) = (dvec(px3(&o.position, i)), dvec(normal).normalize());
        let (mean, se) = cpu_estimate(&cpu, &gt.lights[0], x, n, 4096, i as u64);
        let (g, g_se) = (px3(&o.indirect, i)[0] as f64, px3(stderr, i)[0] as f64);
        let both = (se * se + g_se * g_se).sqrt();
        if both > 0.0 {
            z.push((g - mean) / both);
            if ((g - mean) / both).abs() > 3.0 {
                eprintln!("pixel {i} x {x} n {n}: gpu {g} ± {g_se}, cpu {mean} ± {se}");
            }
        }
    }
    assert!(z.len() > 250, "{} pixels", z.len());
    let mean_z = z.iter().sum::<f64>() / z.len() as f64;
    let rms_z = (z.iter().map(|z| z * z).sum::<f64>() / z.len() as f64).sqrt();
    eprintln!("{light:?}: {} pixels: mean z {mean_z}, rms z {rms_z}", z.len());
    assert!(mean_z.abs() < 4.0 / (z.len() as f64).sqrt() + 0.05, "{light:?}: mean z {mean_z}");
    assert!((0.75..1.3).contains(&rms_z), "{light:?}: rms z {rms_z}");
    gt
}

/// Smooth shading normals (the Cornell box is flat): an open prism of 4
/// facets with radial vertex normals (45° off the facets' at the edges) on
/// a floor, under a point light. The receivers' normals (the G-buffer's)
/// and the hits' (interpolated, the irradiance's cosine) are shading
/// normals; whether a hit is lit is its geometric side's. Measured: mean z
/// 0.01, RMS 0.91 over 493 pixels; with the hits' geometric normal in the
/// cosine instead (a mutation tried once) mean z 0.35, which fails.
#[test]
fn smooth_shading_normals_match_a_brute_force_cpu_estimate() {
    let dir = tempfile::tempdir().unwrap();
    let (segments, radius, height) = (4usize, 0.25f32, 0.5f32);
    let mut positions = vec![[-1.0, 0.0, -1.0], [1.0, 0.0, -1.0], [1.0, 0.0, 1.0], [-1.0, 0.0, 1.0]];
    let mut normals = vec![[0.0, 1.0, 0.0]; 4];
    let mut indices: Vec<u32> = vec![0, 2, 1, 0, 3, 2];
    for k in 0..segments {
        let a = std::f32::consts::TAU * k as f32 / segments as f32;
        let (c, s) = (a.cos(), a.sin());
        positions.extend([[radius * c, 0.0, radius * s], [radius * c, height, radius * s]]);
        normals.extend([[c, 0.0, s], [c, 0.0, s]]);
        let (i, j) = (4 + 2 * k as u32, 4 + 2 * ((k + 1) % segments) as u32);
        indices.extend([i, i + 1, j + 1, i, j + 1, j]);
    }
    let path = common::gltf_files::write_mesh(dir.path(), "cylinder.gltf", &positions, &normals, &indices);
    let scene = path.as_str();
    let loaded = vplab::scene::Scene::load(scene).unwrap();
    // The facets' normals differ from the vertices' by up to 45°.
    assert!(loaded.normals.iter().any(|n| n[0].abs() > 0.9), "radial normals survived loading");
    against_the_cpu(scene, &["--point", "0.6,0.7,0.4:0.5", "--camera", "1.6,1.2,1.8:0,0.2,0:50"], 1);
}

#[test]
fn a_point_light_s_ground_truth_matches_a_brute_force_cpu_estimate() {
    cornell_against_the_cpu(&["--point", "0.28,0.45,0.3:0.3"]);
}

#[test]
fn cornell_ground_truth_matches_a_brute_force_cpu_estimate_and_differs_from_exhaustive() {
    let size = ["--size", "48x36"];
    let gt = cornell_against_the_cpu(&[]);
    let o = &gt.outputs;
    let stderr = o.indirect_stderr.as_ref().unwrap();

    // The exhaustive sum has no visibility: where the blocks stand between a
    // receiver and the lit floor, it is off by many standard errors.
    let ex =
        render_checked(&[&size[..], &["--technique", "exhaustive", "--indirect-size", "48x36", "--rsm-size", "96x96"]].concat());
    let (mut apart, mut lit, mut energy_gt, mut energy_ex) = (0, 0, 0.0, 0.0);
    for i in 0..(o.width * o.height) as usize {
        let (g, e, se) = (px3(&o.indirect, i)[0] as f64, px3(&ex.outputs.indirect, i)[0] as f64, px3(stderr, i)[0] as f64);
        energy_gt += g;
        energy_ex += e;
        if g > 0.0 {
            lit += 1;
            apart += ((g - e).abs() > 5.0 * se + 0.05 * g) as usize;
        }
    }
    eprintln!("{apart} of {lit} pixels apart; energy exhaustive / groundtruth {}", energy_ex / energy_gt);
    assert!(apart * 10 > lit, "{apart} of {lit} pixels differ from exhaustive");
    assert!(energy_ex > energy_gt * 1.03, "ignoring visibility adds light: {energy_ex} vs {energy_gt}");
}

/// The ground truth of the corner written at `path` (scaled by `scale`,
/// then moved by `offset`), 48x36 at `spp`, under a sun of 1 along
/// (−1, −1, 0), from a camera scaled and moved with it.
fn corner_groundtruth(path: &std::path::Path, offset: [f32; 3], scale: f32, spp: u32) -> vplab::render::RenderRun {
    let at = |v: [f32; 3]| format!("{},{},{}", v[0] * scale + offset[0], v[1] * scale + offset[1], v[2] * scale + offset[2]);
    let camera = format!("{}:{}:60", at([1.3, 0.9, 1.5]), at([0.3, 0.3, 0.5]));
    let spp = spp.to_string();
    render_checked(&[
        "--scene",
        path.to_str().unwrap(),
        "--technique",
        "groundtruth",
        "--size",
        "48x36",
        "--spp",
        &spp,
        "--target-error",
        "0",
        "--sun",
        "-1,-1,0:1",
        "--camera",
        &camera,
    ])
}

#[test]
fn the_ground_truth_is_the_same_from_a_millimetre_to_ten_kilometres() {
    let dir = tempfile::tempdir().unwrap();
    let mut images = Vec::new();
    for scale in [1e-3f32, 1.0, 1e4] {
        let path = common::write_corner(dir.path(), scale);
        let run = corner_groundtruth(&path, [0.0; 3], scale, 64);
        let o = &run.outputs;
        images.push((o.indirect.clone(), o.indirect_stderr.clone().unwrap(), o.direct.clone()));
    }
    let (base, base_se, base_direct) = &images[1];
    let lit = base.chunks(3).filter(|c| c[0] > 0.0).count();
    assert!(lit > 400, "{lit} pixels receive indirect light");
    for (k, (image, se, direct)) in images.iter().enumerate() {
        let (sum, base_sum): (f64, f64) = (image.iter().map(|&v| v as f64).sum(), base.iter().map(|&v| v as f64).sum());
        assert!((sum / base_sum - 1.0).abs() < 0.02, "scale {k}: energy {sum} vs {base_sum}");
        let far = image
            .iter()
            .zip(base)
            .zip(se.iter().zip(base_se))
            .filter(|&((&a, &b), (&sa, &sb))| (a - b).abs() > 5.0 * (sa * sa + sb * sb).sqrt() + 1e-3 * b.abs())
            .count();
        assert!(far * 100 < image.len(), "scale {k}: {far} values apart by more than 5 standard errors");
        let direct_apart = direct.iter().zip(base_direct).filter(|(a, b)| (*a - *b).abs() > 1e-3 * b.abs().max(1e-3)).count();
        assert!(direct_apart * 100 < direct.len(), "scale {k}: {direct_apart} direct values differ");
    }
}

#[test]
fn gpu_and_cpu_traversals_agree_on_the_hit_triangle_and_distance() {
    let gpu = common::validated_gpu();
    for spec in ["cornell".to_string(), common::shared_scene("vk_sample_building/subpass_scene_opaque.gltf")] {
        let scene = vplab::scene::Scene::load(&spec).unwrap();
        let traced = vplab::trace::TraceScene::new(&gpu, &scene).unwrap();
        let bvh = vplab::trace::bvh::Bvh::build(&scene).unwrap();
        let mut rng = vplab::sampling::SplitMix64(11);
        let mut r = || rng.next_f64() as f32;
        let (lo, size) = (scene.bounds.min, scene.bounds.extent());
        let rays: Vec<(glam::Vec3, glam::Vec3)> = (0..4096)
            .map(|_| {
                let o = lo + glam::Vec3::new(r(), r(), r()) * size;
                (o, glam::Vec3::new(r() - 0.5, r() - 0.5, r() - 0.5).normalize())
            })
            .collect();
        let gpu_hits = vplab::trace::probe(&gpu, &traced, &rays).unwrap();
        let (mut hits, mut same_triangle) = (0, 0);
        for ((o, d), g) in rays.iter().zip(&gpu_hits) {
            let c = bvh.intersect(&scene, *o, *d, f32::INFINITY);
            match (g, c) {
                (Some(g), Some(c)) => {
                    let (tri, t) = (g.triangle, g.t);
                    hits += 1;
                    same_triangle += (tri == c.triangle) as usize;
                    // FMA contraction may round the GPU's differently; a tie
                    // at a shared edge may pick the neighbour.
                    assert!((t - c.t).abs() <= 1e-4 * c.t.max(1e-3 * scene.bounds.diagonal()), "{spec}: GPU t {t} vs CPU {c:?}");
                }
                (None, None) => {}
                (g, c) => panic!("{spec}: ray {o} {d}: GPU {g:?}, CPU {c:?}"),
            }
        }
        assert!(hits > 1000, "{spec}: {hits} hits");
        assert!(same_triangle * 1000 >= hits * 999, "{spec}: {same_triangle} of {hits} on the same triangle");
        assert_eq!(gpu.validation_errors(), 0);
    }
}

#[test]
fn a_target_error_stops_the_run_once_it_is_reached() {
    let args = ["--scene", "corner", "--technique", "groundtruth", "--size", "48x36"];
    let run = render_checked(&[&args[..], &["--spp", "1024", "--target-error", "0.15"]].concat());
    let gt = &run.parameters["groundtruth"];
    let (spp, error) = (gt["spp"].as_u64().unwrap(), gt["relative_stderr"].as_f64().unwrap());
    assert_eq!(gt["reached_target"], true, "{gt}");
    // Not before 64 samples (the standard error must be estimated first),
    // and as soon as a frame's 8 samples reach it.
    assert!((64..1024).contains(&spp) && spp % 8 == 0, "{gt}");
    assert!(error <= 0.15 && error > 0.0, "{gt}");
    // Without a target, every sample.
    let all = render_checked(&[&args[..], &["--spp", "96", "--target-error", "0"]].concat());
    assert_eq!(all.parameters["groundtruth"]["spp"], 96);
    assert_eq!(all.parameters["groundtruth"]["reached_target"], false);
}

/// shaders/common/random.glsl's `pcg`, on the CPU.
fn pcg(v: u32) -> u32 {
    let state = v.wrapping_mul(747796405).wrapping_add(2891336453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277803737);
    (word >> 22) ^ word
}

/// `sample_key` of random.glsl, on the CPU.
fn sample_key(x: u32, y: u32, width: u32, k: u32, seed: u32) -> u32 {
    pcg(pcg(y * width + x) ^ pcg(k.wrapping_add(pcg(seed))))
}

/// The ground truth's sample keys on the GPU (shaders/random_probe.comp):
/// one per pixel of a width × height image, for sample k.
fn gpu_keys(gpu: &std::sync::Arc<vplab::vk::Gpu>, width: u32, height: u32, k: u32, seed: u32) -> Vec<u32> {
    let pixels = (width * height) as usize;
    vplab::passes::compute::probe(
        gpu,
        "random_probe",
        &[],
        &[],
        (0, 1),
        &[width, height, k, seed],
        pixels,
        (pixels as u32).div_ceil(16),
    )
    .unwrap()
}

/// Independent sequences per pixel: no two pixels of a 3840x2160 image share
/// a key at the first or the 64th sample (so none shares its first 64), and
/// the GPU computes the keys the CPU does. The key the ground truth used
/// before, x + pcg(y) hashed, was shared by whole sequences of pixels.
#[test]
fn no_two_pixels_of_a_4k_image_share_their_sample_keys() {
    let gpu = common::validated_gpu();
    let (w, h, seed) = (3840u32, 2160u32, 1u32);
    for k in [0, 63] {
        let keys = gpu_keys(&gpu, w, h, k, seed);
        for (i, &key) in keys.iter().enumerate().step_by(997) {
            let (x, y) = (i as u32 % w, i as u32 / w);
            assert_eq!(key, sample_key(x, y, w, k, seed), "pixel ({x}, {y}), sample {k}");
        }
        let mut sorted = keys.clone();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), keys.len(), "sample {k}: {} pixels share a key", keys.len() - sorted.len());
    }
    assert_eq!(gpu.validation_errors(), 0);
    // What the test guards against: the old key of the pixel, pcg(x + pcg(y)),
    // repeats at 2560x1440 (pixels sharing it share every sample's key).
    let mut old: Vec<u32> = (0..1440u32).flat_map(|y| (0..2560u32).map(move |x| pcg(x.wrapping_add(pcg(y))))).collect();
    old.sort_unstable();
    let shared = old.windows(2).filter(|p| p[0] == p[1]).count();
    assert!(shared > 1000, "the old key collides {shared} times");
}

/// Rays are counted where they are cast: every pixel with geometry casts a
/// bounce ray and a light ray per sample (exactly), background pixels none,
/// and shadow and connection rays only where a hit can use them, so the
/// total is below the 4 per sample and pixel counted before.
#[test]
fn rays_are_counted_where_they_are_cast() {
    let spp = 16u64;
    let run = render_checked(&[
        "--scene",
        "corner",
        "--technique",
        "groundtruth",
        "--size",
        "64x48",
        "--spp",
        "16",
        "--target-error",
        "0",
        "--camera",
        "1.5,1.2,2.5:0.3,0.3,0.5:35",
    ]);
    let o = &run.outputs;
    let pixels = (o.width * o.height) as u64;
    let geometry = (0..pixels as usize).filter(|&i| px3(&o.normal, i) != [0.0; 3]).count() as u64;
    assert!(geometry > pixels / 4 && geometry < pixels, "{geometry} of {pixels} pixels see the corner: the test needs both");
    let gt = &run.parameters["groundtruth"];
    let kind = |k: &str| gt["rays_by_kind"][k].as_u64().unwrap_or_else(|| panic!("rays_by_kind.{k}: {gt}"));
    assert_eq!(kind("bounce"), geometry * spp, "{gt}");
    assert_eq!(kind("light"), geometry * spp, "{gt}");
    // The sun lights both planes: each visible pixel casts one direct shadow ray.
    assert_eq!(kind("direct"), geometry, "{gt}");
    assert!(kind("shadow") > 0 && kind("shadow") <= kind("bounce"), "{gt}");
    assert!(kind("connection") > 0 && kind("connection") <= kind("light"), "{gt}");
    let total: u64 = ["bounce", "light", "shadow", "connection", "direct"].iter().map(|k| kind(k)).sum();
    assert_eq!(gt["rays"].as_u64(), Some(total), "{gt}");
    assert!(total < pixels * spp * 4 + pixels, "{gt}");
}

/// Geometry between a surface and a point light, closer to the light than
/// a ray offset, blocks the surface's shadow ray as it blocks the rays that
/// leave the light: shadow rays run to the light itself. (They stopped a
/// ray offset short of it, so a 2 cm card 20 µm under the light left the
/// floor under it lit in direct.exr.)
#[test]
fn geometry_next_to_the_light_blocks_shadow_rays_as_it_blocks_light_rays() {
    let dir = tempfile::tempdir().unwrap();
    let (c, y) = (0.01f32, 0.5f32 - 2e-5);
    let scene = common::gltf_files::write_quads(
        dir.path(),
        "card_under_light.gltf",
        &[
            [[-1.0, 0.0, -1.0], [1.0, 0.0, -1.0], [1.0, 0.0, 1.0], [-1.0, 0.0, 1.0]],
            [[-c, y, -c], [c, y, -c], [c, y, c], [-c, y, c]],
        ],
    );
    let run = render_checked(&[
        "--scene",
        &scene,
        "--technique",
        "groundtruth",
        "--size",
        "48x48",
        "--spp",
        "8",
        "--target-error",
        "0",
        "--point",
        "0,0.5,0:1",
        "--camera",
        "0,2,0.6:0,0,0:50",
    ]);
    let o = &run.outputs;
    let floor: Vec<usize> = (0..(o.width * o.height) as usize)
        .filter(|&i| px3(&o.normal, i) != [0.0; 3] && px3(&o.position, i)[1].abs() < 1e-3)
        .collect();
    assert!(floor.len() > 1000, "{} floor pixels", floor.len());
    let lit = floor.iter().filter(|&&i| px3(&o.direct, i) != [0.0; 3]).count();
    assert_eq!(lit, 0, "{lit} of {} floor pixels see the light past the card", floor.len());
    // Nothing reaches the floor by a bounce either: every sample is zero, and
    // its standard error is the stated one-hit bound, not 0.
    let gt = &run.parameters["groundtruth"];
    let bound = gt["zero_pixel_stderr"].as_f64().unwrap() as f32;
    assert!(gt["zero_pixels"].as_u64().unwrap() as usize >= floor.len(), "{gt}");
    let stderr = o.indirect_stderr.as_ref().unwrap();
    for &i in &floor {
        assert_eq!(px3(&o.indirect, i), [0.0; 3]);
        assert!(bound > 0.0 && px3(stderr, i) == [bound; 3], "pixel {i}: {:?}, bound {bound}", px3(stderr, i));
    }
}

/// Ray offsets that follow the rounding of a point wherever the scene sits:
/// the corner translated to 1e3 and 1e5 matches its exact irradiance
/// within its standard error as it does at the origin. (Offsets of
/// 6e-5 × max|p|, 60 cm at 1e4, moved it off by a median 5.4%.)
#[test]
fn the_ground_truth_is_the_same_wherever_the_scene_sits() {
    use vplab::scene::builtin::{CORNER_FLOOR_ALBEDO, CORNER_WALL_ALBEDO};
    let dir = tempfile::tempdir().unwrap();
    for offset in [[0.0f32; 3], [1e3, 500.0, -1e3], [1e5, 5e4, -1e5]] {
        let path = common::write_corner_at(dir.path(), 1.0, offset);
        let [ox, oy, oz] = offset;
        let run = corner_groundtruth(&path, offset, 1.0, 256);
        let o = &run.outputs;
        let se = o.indirect_stderr.as_ref().unwrap();
        let mut z = Vec::new();
        for i in 0..(o.width * o.height) as usize {
            let p = px3(&o.position, i);
            let local = DVec3::new(p[0] as f64 - ox as f64, p[1] as f64 - oy as f64, p[2] as f64 - oz as f64);
            let n = dvec(px3(&o.normal, i));
            // corner_exact is the built-in corner's; this one is 0.7 throughout.
            let Some(exact) = corner_exact(local, n, 0.03) else { continue };
            let source = if n.x > 0.5 { CORNER_FLOOR_ALBEDO } else { CORNER_WALL_ALBEDO };
            let exact = exact * 0.7 / source as f64;
            z.push((px3(&o.indirect, i)[0] as f64 - exact, px3(se, i)[0] as f64));
        }
        let e = common::stated_errors(&z);
        eprintln!("offset {offset:?}: {} pixels, bias {:.3} s.e., rms error {:.3} s.e.", e.n, e.bias, e.ratio);
        assert!(e.n > 400, "offset {offset:?}: {} pixels", e.n);
        // Unbiased, with a right standard error. A bias of 1% against
        // standard errors of about 3% moves the bias by 0.3.
        assert!(e.bias.abs() < 4.0 / (e.n as f64).sqrt() + 0.05, "offset {offset:?}: bias {}", e.bias);
        assert!((0.8..1.25).contains(&e.ratio), "offset {offset:?}: rms error {} standard errors", e.ratio);
    }
}

/// The Cornell box (spot-lit, two blocks, coloured walls) written as glTF
/// at the origin and translated to 1e3 and 1e5, camera and spot moved
/// with it: the same image within the noise, pixel by pixel (z of the
/// difference against the two standard errors). The spot hangs 5 cm under
/// the ceiling instead of the box's 1 mm: at y = 5e4 a float's step is
/// 3.9 mm, and there the box's own spot rounds onto or above the ceiling
/// (tried: the indirect light lost 21 %, the shadow-mapped direct 96 %).
/// At 1e5 the box spans 70 float steps of 7.8 mm: its corners move by up
/// to 3.9 mm (0.7 % of the box) and rays leave 4 steps (3 cm) off their
/// surfaces, so the scene itself is not quite the same; the bounds there
/// are wider. Measured on lavapipe: at 1e3 mean z −0.02, RMS z 0.99,
/// energy 0.990; at 1e5 mean z −0.12, RMS z 1.35, energy 0.995; with the
/// low-discrepancy samples (issue 39: standard errors about 2.5 times
/// smaller) at 1e3 bias −0.000, RMS 1.02, energy 0.996; at 1e5 bias
/// −0.014, RMS 1.95, energy 1.002: there the scene's own rounding, not
/// the noise, is most of the difference. (The
/// offsets of 6e-5 × max|p| that came before were 6 m there.)
#[test]
fn the_cornell_box_s_ground_truth_is_the_same_wherever_it_sits() {
    use vplab::scene::builtin::cornell_box;
    let dir = tempfile::tempdir().unwrap();
    let cornell = cornell_box();
    let camera = &cornell.cameras[0].1;
    // Another seed for each: with one, the same samples make the images
    // agree far within their noise, and z would say nothing.
    let render_at = |offset: [f32; 3], seed: &str| {
        let name = format!("cornell_{}.gltf", offset[0]);
        let path = common::gltf_files::write_scene_at(dir.path(), &name, &cornell, offset);
        let at = |v: glam::Vec3| format!("{},{},{}", v.x + offset[0], v.y + offset[1], v.z + offset[2]);
        let camera = format!("{}:{}:{}", at(camera.eye), at(camera.target), camera.yfov.to_degrees());
        let spot = format!("{}:0,-1,0:26", at(glam::Vec3::new(0.278, 0.5, 0.2795)));
        render_checked(&[
            "--scene",
            &path,
            "--technique",
            "groundtruth",
            "--size",
            "64x48",
            "--spp",
            "256",
            "--target-error",
            "0",
            "--spot",
            &spot,
            "--camera",
            &camera,
            "--seed",
            seed,
        ])
    };
    let base = render_at([0.0; 3], "1");
    let (b, bse) = (&base.outputs.indirect, base.outputs.indirect_stderr.as_ref().unwrap());
    for (offset, seed) in [([1e3f32, 500.0, -1e3], "2"), ([1e5, 5e4, -1e5], "3")] {
        let run = render_at(offset, seed);
        let o = &run.outputs;
        let se = o.indirect_stderr.as_ref().unwrap();
        let mut z = Vec::new();
        for i in 0..(o.width * o.height) as usize {
            // The same surface under the pixel, and light to compare.
            let same = (0..3).all(|c| (o.normal[3 * i + c] - base.outputs.normal[3 * i + c]).abs() < 1e-3);
            if !same || b[3 * i] <= 0.0 || o.indirect[3 * i] <= 0.0 {
                continue;
            }
            for c in 0..3 {
                let s = ((se[3 * i + c] as f64).powi(2) + (bse[3 * i + c] as f64).powi(2)).sqrt();
                z.push((o.indirect[3 * i + c] as f64 - b[3 * i + c] as f64, s));
            }
        }
        let e = common::stated_errors(&z);
        let (sum, base_sum): (f64, f64) = (o.indirect.iter().map(|&v| v as f64).sum(), b.iter().map(|&v| v as f64).sum());
        eprintln!(
            "offset {offset:?}: {} samples, bias {:.3} s.e., rms {:.3} s.e., energy {:.4}",
            e.n,
            e.bias,
            e.ratio,
            sum / base_sum
        );
        assert!(e.n > 3 * 1900, "offset {offset:?}: {} pixels compared", e.n / 3);
        let (mean_bound, rms_bound) = if offset[0] < 1e4 { (0.1, 1.25) } else { (0.25, 2.4) };
        assert!(e.bias.abs() < mean_bound, "offset {offset:?}: bias {} standard errors", e.bias);
        assert!((0.8..rms_bound).contains(&e.ratio), "offset {offset:?}: rms difference {} standard errors", e.ratio);
        assert!((sum / base_sum - 1.0).abs() < 0.015, "offset {offset:?}: energy {:.4} of the origin's", sum / base_sum);
    }
}

/// An independent estimate of E(x) under a scene's emitters: a cosine
/// direction from x, brute-force intersection, then at the surface y next-
/// event estimation alone (a triangle of the emitters by flux, a uniform
/// point of it, a shadow ray), in f64; its mean and standard error (first
/// channel). No MIS and no Halton: nothing shared with shaders/trace.comp
/// but the scene.
fn cpu_emitter_estimate(s: &CpuScene, scene: &vplab::scene::Scene, x: DVec3, n: DVec3, samples: u32, seed: u64) -> (f64, f64) {
    use vplab::scene::emitters;
    let triangles: Vec<_> = emitters::emitters(scene).into_iter().flat_map(|e| e.triangles).collect();
    let total: f64 = triangles.iter().map(|t| t.weight()).sum();
    let mut rng = vplab::sampling::SplitMix64(seed);
    let eps = 1e-6 * scene.bounds.diagonal() as f64;
    let (mut sum, mut sum2) = (0.0, 0.0);
    for _ in 0..samples {
        let mut value = 0.0;
        if let Some((y, ng, ns, tri)) = cosine_hit(s, &mut rng, x, n, eps) {
            // One emitter point by flux.
            let pick = rng.next_f64() * total;
            let mut acc = 0.0;
            let e = triangles.iter().find(|t| {
                acc += t.weight();
                acc >= pick
            });
            let e = e.unwrap_or(triangles.last().unwrap());
            let (pa, pb) = emitters::square_to_triangle(rng.next_f64(), rng.next_f64());
            let [ea, eb, ec] = s.tris[e.triangle as usize];
            let z = ea + pa * (eb - ea) + pb * (ec - ea);
            let front = (eb - ea).cross(ec - ea).normalize();
            let to_z = z - y;
            let dist = to_z.length();
            let w = to_z / dist;
            let (cos_y, cos_z) = (ns.dot(w), -front.dot(w));
            let emits = e.sides == 2 || cos_z > 0.0;
            // The shadow ray stops 10 offsets short of z: not on z's own triangle.
            let origin = y + ng * eps;
            let reach = (z - origin).length() - 10.0 * eps;
            if ng.dot(w) > 0.0 && cos_y > 0.0 && emits && s.nearest(origin, (z - origin).normalize(), 0.0, reach).is_none() {
                let area_pdf = e.weight() / total / e.area;
                let radiance = scene.materials[e.material as usize].emissive[0] as f64;
                value = s.albedo[tri].x * radiance * cos_y * cos_z.abs() / (dist * dist * area_pdf);
            }
        }
        sum += value;
        sum2 += value * value;
    }
    mean_and_stderr(sum, sum2, samples)
}

/// bevy's Cornell box lit by its own double-sided quad (its blocks occlude):
/// the ground truth against the brute-force CPU estimate, unbiased (mean z
/// near 0). Its stated standard error is an upper bound there (Halton
/// directions where a scene emits), so the RMS z is at most about 1.
#[test]
fn an_emitter_s_ground_truth_matches_a_brute_force_cpu_estimate() {
    let path = common::shared_scene("bevy_cornell_box/CornellBox.glb");
    let args = ["--scene", &path, "--technique", "groundtruth", "--size", "40x30", "--spp", "512", "--target-error", "0"];
    let gt = render_checked(&args);
    let scene = vplab::scene::Scene::load(&path).unwrap();
    let cpu = CpuScene::new(&scene);
    let o = &gt.outputs;
    let stderr = o.indirect_stderr.as_ref().unwrap();
    let (mut z, mut energy, mut energy_variance) = (Vec::new(), (0.0, 0.0), 0.0);
    for i in 0..(o.width * o.height) as usize {
        let normal = px3(&o.normal, i);
        if normal == [0.0; 3] {
            continue;
        }
        let (x, n) = (dvec(px3(&o.position, i)), dvec(normal).normalize());
        let (mean, se) = cpu_emitter_estimate(&cpu, &scene, x, n, 4096, i as u64);
        let (g, g_se) = (px3(&o.indirect, i)[0] as f64, px3(stderr, i)[0] as f64);
        energy = (energy.0 + g, energy.1 + mean);
        energy_variance += se * se + g_se * g_se;
        let both = (se * se + g_se * g_se).sqrt();
        if both > 0.0 {
            z.push((g - mean) / both);
        }
    }
    assert!(z.len() > 250, "{} pixels", z.len());
    let mean_z = z.iter().sum::<f64>() / z.len() as f64;
    let rms_z = (z.iter().map(|z| z * z).sum::<f64>() / z.len() as f64).sqrt();
    // The image's energy: the difference over its standard error (a sum
    // of the pixels' independent estimates).
    let energy_z = (energy.0 - energy.1) / energy_variance.sqrt();
    eprintln!(
        "emitter: {} pixels: mean z {mean_z}, rms z {rms_z}, energy gpu/cpu {} (z {energy_z})",
        z.len(),
        energy.0 / energy.1
    );
    assert!(mean_z.abs() < 4.0 / (z.len() as f64).sqrt() + 0.05, "mean z {mean_z}");
    assert!(rms_z < 1.3, "rms z {rms_z}");
    assert!(energy_z.abs() < 4.0, "energy gpu/cpu {} is {energy_z} standard errors off", energy.0 / energy.1);
}

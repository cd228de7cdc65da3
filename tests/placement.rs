//! Rays that leave every surface wherever it lies: the analytic corner
//! (floor y = 0, wall x = 0, unit quads, sun of 1 along (−1, −1, 0))
//! mirrored in each axis, rotated by 3°, 7° and 11° and moved to 1e3, 1e4
//! and 1e5, its camera and sun placed with it. The ground truth matches the
//! exact one-bounce irradiance there as at the origin; `exhaustive` with
//! shadow rays equals `none` (nothing occludes anything: a ray that meets
//! its own surface takes light away); the blocked corner, mirrored, is
//! shadowed by rays; lit by three lights at once, each light's RSM
//! measures its exact reflected flux there as at the origin; and every
//! ray started from a finite origin and no loop was cut short
//! (`render_checked`). Before ray_offset.glsl's offset
//! along the normal, a coordinate of ±0 stepped into NaN (the corner
//! mirrored in z: the ground truth off by a median 19 %) and normal
//! components under 0.25 did not step at all (rotated 7° at 1e3: rays lost
//! 38 % of the light); with the offset and G-buffer positions interpolated
//! at their coordinates' magnitude, whole pixels at 1e3 were shadowed by
//! their own surface at 4 ulps.
mod common;
use common::gltf_files::Mesh;
use common::{corner_exact, dvec, px3, render_checked, render_checked_with};
use glam::{DMat3, DVec3};
use vplab::render::RenderRun;

/// Where the corner is put: x ↦ linear·x + offset, `linear` orthogonal
/// (a rotation, maybe with a mirror).
struct Placement {
    name: &'static str,
    linear: DMat3,
    offset: DVec3,
}

impl Placement {
    fn point(&self, p: DVec3) -> DVec3 {
        self.linear * p + self.offset
    }

    fn direction(&self, d: DVec3) -> DVec3 {
        self.linear * d
    }

    /// A world position of the placed corner in the corner's own frame.
    fn local_point(&self, p: DVec3) -> DVec3 {
        self.linear.transpose() * (p - self.offset)
    }

    fn local_direction(&self, d: DVec3) -> DVec3 {
        self.linear.transpose() * d
    }

    fn arg(&self, p: DVec3) -> String {
        let w = self.point(p);
        format!("{},{},{}", w.x, w.y, w.z)
    }

    /// The camera of the corner tests, placed.
    fn camera(&self) -> String {
        format!("{}:{}:60", self.arg(DVec3::new(1.3, 0.9, 1.5)), self.arg(DVec3::new(0.3, 0.3, 0.5)))
    }

    fn sun(&self) -> String {
        let d = self.direction(DVec3::new(-1.0, -1.0, 0.0));
        format!("{},{},{}:1", d.x, d.y, d.z)
    }

    /// Writes `quads` (corners in the corner's frame, counter-clockwise
    /// seen from their normals) placed: each vertex computed in f64 and
    /// rounded once, the winding reversed where the placement mirrors.
    fn write(&self, dir: &std::path::Path, name: &str, quads: &[([DVec3; 4], DVec3)]) -> String {
        let mut mesh = Mesh::default();
        let mirrored = self.linear.determinant() < 0.0;
        for (corners, normal) in quads {
            let mut c = corners.map(|p| self.point(p).as_vec3().to_array());
            if mirrored {
                c.reverse();
            }
            mesh.quad(c, self.direction(*normal).as_vec3().to_array());
        }
        mesh.write(dir, name)
    }
}

fn mirror(axis: usize) -> DMat3 {
    let mut d = DVec3::ONE;
    d[axis] = -1.0;
    DMat3::from_diagonal(d)
}

/// The placements every test here runs: each axis mirrored, the three
/// rotations (about z, about x, about an oblique axis: every normal
/// component nonzero) at the three distances, and a mirror with all three.
fn placements() -> Vec<Placement> {
    let deg = |a: f64| a.to_radians();
    let oblique = DVec3::new(1.0, 2.0, 3.0).normalize();
    vec![
        Placement { name: "mirrored in x", linear: mirror(0), offset: DVec3::ZERO },
        Placement { name: "mirrored in y", linear: mirror(1), offset: DVec3::ZERO },
        Placement { name: "mirrored in z", linear: mirror(2), offset: DVec3::ZERO },
        Placement {
            name: "rotated 3° about z at x = 1e3",
            linear: DMat3::from_rotation_z(deg(3.0)),
            offset: DVec3::new(1e3, 0.0, 0.0),
        },
        Placement {
            name: "rotated 7° about x at (1e4, 3e3, -1e4)",
            linear: DMat3::from_rotation_x(deg(7.0)),
            offset: DVec3::new(1e4, 3e3, -1e4),
        },
        Placement {
            name: "rotated 11° about (1, 2, 3) at (-1e5, 5e4, 1e5)",
            linear: DMat3::from_axis_angle(oblique, deg(11.0)),
            offset: DVec3::new(-1e5, 5e4, 1e5),
        },
        Placement {
            name: "mirrored in z, rotated 7° about z at x = 1e3",
            linear: DMat3::from_rotation_z(deg(7.0)) * mirror(2),
            offset: DVec3::new(1e3, 0.0, 0.0),
        },
    ]
}

const FLOOR: ([DVec3; 4], DVec3) =
    ([DVec3::new(0.0, 0.0, 0.0), DVec3::new(0.0, 0.0, 1.0), DVec3::new(1.0, 0.0, 1.0), DVec3::new(1.0, 0.0, 0.0)], DVec3::Y);
const WALL: ([DVec3; 4], DVec3) =
    ([DVec3::new(0.0, 0.0, 0.0), DVec3::new(0.0, 1.0, 0.0), DVec3::new(0.0, 1.0, 1.0), DVec3::new(0.0, 0.0, 1.0)], DVec3::X);
/// The albedo `Mesh::write` gives every surface.
const ALBEDO: f64 = 0.8;

/// Per pixel of a placed corner's render: its position and normal in the
/// corner's own frame.
fn local_pixels<'a>(run: &'a RenderRun, p: &'a Placement) -> impl Iterator<Item = (usize, DVec3, DVec3)> + 'a {
    let o = &run.outputs;
    (0..(o.width * o.height) as usize).filter_map(move |i| {
        let n = dvec(px3(&o.normal, i));
        (n.length() > 0.5).then(|| (i, p.local_point(dvec(px3(&o.position, i))), p.local_direction(n).normalize()))
    })
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[test]
fn the_ground_truth_of_a_placed_corner_is_its_exact_irradiance() {
    use vplab::scene::builtin::{CORNER_FLOOR_ALBEDO, CORNER_WALL_ALBEDO};
    let dir = tempfile::tempdir().unwrap();
    for p in placements() {
        let scene = p.write(dir.path(), "corner.gltf", &[FLOOR, WALL]);
        let (camera, sun) = (p.camera(), p.sun());
        let args = ["--technique", "groundtruth", "--size", "48x36", "--spp", "256", "--target-error", "0"];
        let run = render_checked(&[&args[..], &["--scene", &scene, "--camera", &camera, "--sun", &sun]].concat());
        let o = &run.outputs;
        let se = o.indirect_stderr.as_ref().unwrap();
        let (mut z, mut relative) = (Vec::new(), Vec::new());
        for (i, x, n) in local_pixels(&run, &p) {
            let Some(exact) = corner_exact(x, n, 0.03) else { continue };
            let source = if n.x > 0.5 { CORNER_FLOOR_ALBEDO } else { CORNER_WALL_ALBEDO };
            let exact = exact * ALBEDO / source as f64;
            let traced = px3(&o.indirect, i)[0] as f64;
            z.push((traced - exact, px3(se, i)[0] as f64));
            relative.push(traced / exact - 1.0);
        }
        let e = common::stated_errors(&z);
        let (n, mean, rms) = (e.n as f64, e.bias, e.ratio);
        let bias = relative.iter().sum::<f64>() / n;
        let median_error = median(relative.iter().map(|e| e.abs()).collect());
        eprintln!(
            "{}: {} pixels, bias {mean:.3} s.e., rms error {rms:.3} s.e., mean error {bias:+.4}, median |error| {median_error:.4} (noise at 256 spp)",
            p.name,
            z.len()
        );
        assert!(z.len() > 400, "{}: {} pixels", p.name, z.len());
        // Unbiased with a right standard error (common::stated_errors): a
        // bias of 1 % against standard errors of about 3 % moves it by 0.3.
        // At 1e5 the scene itself is not quite the corner (below: −0.8 %),
        // which against the low-discrepancy samples' standard errors
        // (about 2 % there) moves it by up to 0.34: that much more there.
        let scene_own = if p.offset.abs().max_element() >= 1e5 { 0.4 } else { 0.0 };
        assert!(mean.abs() < 4.0 / n.sqrt() + 0.05 + scene_own, "{}: bias {mean} standard errors", p.name);
        assert!((0.8..1.25).contains(&rms), "{}: rms error {rms} standard errors", p.name);
        // And the mean relative error, whose noise is about 0.15 % here. At
        // 1e5 a float's step is 7.8 mm, 0.8 % of the corner: its vertices
        // round by up to 3.9 mm and rays leave 2 steps weighted by the
        // normal (up to 2.7 cm) off their surfaces, so the scene itself is
        // not quite the corner (measured there: −0.8 %; 1e4 −0.5 %; with
        // 4 steps −1.4 %, with 8 −2.5 %).
        assert!(bias.abs() < 0.01, "{}: mean relative error {bias}", p.name);
    }
}

/// `exhaustive` on a placed scene, every RSM texel a VPL, with `visibility`.
fn exhaustive(scene: &str, p: &Placement, visibility: &str, light: &[&str]) -> RenderRun {
    let camera = p.camera();
    // 64x64 texels, each a shadow ray, per pixel: in one band a pixel's
    // loops would iterate past lavapipe's 65535 (every test fails on a cut
    // loop, tests/common).
    let sizes = ["--size", "40x30", "--indirect-size", "40x30", "--rsm-size", "64x64", "--frames", "1", "--warmup", "0"];
    let args = [&["--scene", scene, "--technique", "exhaustive", "--camera", &camera, "--vpl-visibility", visibility][..], light];
    render_checked_with(&[&args.concat()[..], &sizes[..]].concat(), true)
}

#[test]
fn rays_take_no_light_where_nothing_occludes_wherever_the_corner_lies() {
    // Every (receiver, VPL) pair of the corner sees each other: with rays
    // the image is `none`'s. A ray that meets the surface it leaves (or
    // the one it aims at) darkens its pixel.
    let dir = tempfile::tempdir().unwrap();
    for p in placements() {
        let scene = p.write(dir.path(), "corner.gltf", &[FLOOR, WALL]);
        let sun = p.sun();
        let light = ["--sun", &sun];
        let none = exhaustive(&scene, &p, "none", &light);
        let rays = exhaustive(&scene, &p, "rays", &light);
        let energy = |r: &RenderRun| r.outputs.indirect.iter().map(|&v| v as f64).sum::<f64>();
        let ratio = energy(&rays) / energy(&none);
        let darker = (0..none.outputs.indirect.len() / 3)
            .filter(|&i| (px3(&rays.outputs.indirect, i)[0] as f64) < 0.99 * px3(&none.outputs.indirect, i)[0] as f64)
            .count();
        let cast = rays.parameters["visibility"]["rays"]["lighting"].as_u64().unwrap();
        eprintln!("{}: energy with rays {ratio:.5} of none's, {darker} pixels darker by over 1 %, {cast} rays", p.name);
        assert!(energy(&none) > 0.0, "{}: no light", p.name);
        assert!(cast > 10_000, "{}: {cast} rays", p.name);
        assert!((ratio - 1.0).abs() < 0.005, "{}: energy with rays {ratio} of none's", p.name);
        assert!(darker * 200 < none.outputs.indirect.len() / 3, "{}: {darker} pixels darker by over 1 %", p.name);
    }
}

#[test]
fn rays_shadow_the_blocked_corner_mirrored() {
    // The corner with a blocker at x = 0.5 (tests/visibility.rs), lit by a
    // point light before it, mirrored in each axis: beyond the blocker the
    // floor sees no lit VPL, so rays leave it exactly dark, where `none`
    // lights it.
    let blocker: ([DVec3; 4], DVec3) = (
        [DVec3::new(0.5, 0.0, -0.2), DVec3::new(0.5, 0.0, 1.2), DVec3::new(0.5, 1.2, 1.2), DVec3::new(0.5, 1.2, -0.2)],
        DVec3::NEG_X,
    );
    let dir = tempfile::tempdir().unwrap();
    for p in placements().into_iter().take(3) {
        let scene = p.write(dir.path(), "blocked.gltf", &[FLOOR, WALL, blocker]);
        let light = format!("{}:1", p.arg(DVec3::new(0.25, 0.8, 0.5)));
        let light = ["--point", &light];
        let none = exhaustive(&scene, &p, "none", &light);
        let rays = exhaustive(&scene, &p, "rays", &light);
        let hidden: Vec<usize> = local_pixels(&none, &p)
            .filter(|(_, x, n)| n.y > 0.99 && x.y.abs() < 1e-4 && x.x > 0.55 && (0.0..=1.0).contains(&x.z))
            .map(|(i, _, _)| i)
            .collect();
        assert!(hidden.len() > 100, "{}: {} floor pixels beyond the blocker", p.name, hidden.len());
        let lit_without = hidden.iter().filter(|&&i| px3(&none.outputs.indirect, i)[0] > 0.0).count();
        assert!(lit_without * 2 > hidden.len(), "{}: without visibility only {lit_without} of {} lit", p.name, hidden.len());
        let leaks = hidden.iter().filter(|&&i| px3(&rays.outputs.indirect, i) != [0.0; 3]).count();
        assert_eq!(leaks, 0, "{}: {leaks} of {} hidden pixels lit through the blocker", p.name, hidden.len());
    }
}

/// The flux the floor and wall reflect (W) under a point light of
/// intensity `i` at `p` (the corner's frame; both quads in its view):
/// albedo × I × ∫ cos θ / r² dA, by the midpoint rule on 600² points.
fn point_reflected_flux(p: DVec3, i: f64) -> f64 {
    let n = 600;
    let mut sum = 0.0;
    for a in 0..n {
        for b in 0..n {
            let (u, v) = ((a as f64 + 0.5) / n as f64, (b as f64 + 0.5) / n as f64);
            for (x, normal) in [(DVec3::new(u, 0.0, v), DVec3::Y), (DVec3::new(0.0, u, v), DVec3::X)] {
                let d = p - x;
                sum += d.dot(normal) / (d.length_squared() * d.length());
            }
        }
    }
    ALBEDO * i * sum / (n * n) as f64
}

#[test]
fn every_light_measures_and_lights_alike_wherever_the_corner_lies() {
    // The corner lit by a sun, a spot and a point light at once, placed
    // with it. Each light's reflected flux, measured in its own RSM (what
    // shares the VPLs out), is the exact one where that is known (the sun:
    // albedo × cos 45° × 2 m²; the point light: point_reflected_flux) and
    // the unplaced corner's for the spot; the frame's indirect energy is
    // the unplaced corner's; with shadow rays nothing is lost (nothing
    // occludes), whichever light's RSM a VPL came from. The tolerances are
    // the 32² RSM's texels: the sun's map, fitted to the corner's bounds,
    // spans ~30 texels of it, and an edge texel counts whole or not at all
    // (measured: 3.2 % under at the origin, at most 1.6 % placed); the
    // point light's cube faces err by at most 0.9 %, the spot's placed
    // by 0.3 %, the energy by 0.9 %.
    let dir = tempfile::tempdir().unwrap();
    let origin = Placement { name: "at the origin", linear: DMat3::IDENTITY, offset: DVec3::ZERO };
    let point_at = DVec3::new(0.4, 0.3, 0.8);
    let run = |p: &Placement, visibility: &str| {
        let scene = p.write(dir.path(), "corner.gltf", &[FLOOR, WALL]);
        let sun = p.sun();
        let spot_dir = p.direction(DVec3::new(-0.4, -1.0, 0.0));
        let spot = format!("{}:{},{},{}:50:0.5", p.arg(DVec3::new(0.7, 0.9, 0.5)), spot_dir.x, spot_dir.y, spot_dir.z);
        let point = format!("{}:0.2", p.arg(point_at));
        let camera = p.camera();
        let mut args: Vec<&str> = Vec::new();
        args.extend(["--scene", &scene, "--technique", "exhaustive", "--camera", &camera, "--vpl-visibility", visibility]);
        args.extend(["--sun", &sun, "--spot", &spot, "--point", &point, "--rsm-size", "32x32"]);
        args.extend(["--size", "40x30", "--indirect-size", "40x30", "--frames", "1", "--warmup", "0"]);
        render_checked_with(&args, false)
    };
    let flux = |r: &RenderRun| -> Vec<f64> {
        let lights = r.parameters["lights"].as_array().expect("timings' lights");
        lights.iter().map(|l| l["reflected_flux_w"][0].as_f64().expect("each light's flux")).collect()
    };
    let energy = |r: &RenderRun| r.outputs.indirect.iter().map(|&v| v as f64).sum::<f64>();
    let sun_exact = ALBEDO * std::f64::consts::FRAC_1_SQRT_2 * 2.0;
    let point_exact = point_reflected_flux(point_at, 0.2);
    let base = run(&origin, "none");
    let (base_flux, base_energy) = (flux(&base), energy(&base));
    for p in std::iter::once(origin).chain(placements()) {
        let none = run(&p, "none");
        let rays = run(&p, "rays");
        let f = flux(&none);
        let errors = [f[0] / sun_exact - 1.0, f[1] / base_flux[1] - 1.0, f[2] / point_exact - 1.0];
        let energy_err = energy(&none) / base_energy - 1.0;
        let rays_ratio = energy(&rays) / energy(&none);
        eprintln!(
            "{}: flux off by {:+.2e} (sun, of the exact {sun_exact:.4} W), {:+.2e} (spot, of the origin's {:.4} W), \
             {:+.2e} (point, of the exact {point_exact:.4} W); energy by {energy_err:+.2e}; rays/none {rays_ratio:.5}",
            p.name, errors[0], errors[1], base_flux[1], errors[2]
        );
        for (light, err, bound) in [("sun", errors[0], 0.045), ("spot", errors[1], 0.015), ("point", errors[2], 0.02)] {
            assert!(err.abs() < bound, "{}: the {light}'s reflected flux off by {err:+.3e}", p.name);
        }
        assert!(energy_err.abs() < 0.02, "{}: indirect energy off the origin's by {energy_err:+.3e}", p.name);
        assert!((rays_ratio - 1.0).abs() < 0.005, "{}: energy with rays {rays_ratio} of none's", p.name);
    }
}

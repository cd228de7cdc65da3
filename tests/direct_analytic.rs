//! Direct irradiance against closed-form values (SPEC §3), on lavapipe with
//! validation: the Cornell floor under the spot light, the corner scene under
//! a sun and under a point light (whose six cube faces must not shadow
//! anything they should not); a surface whose shading normal leans towards
//! a light behind it.
mod common;
use common::{px3, render_checked, visible};
use glam::Vec3;
use vplab::scene::{builtin, Light, Scene};

/// Irradiance I·cosθ/d² (× the glTF cone falloff for a spot), computed here
/// independently of the shaders.
fn point_or_spot_irradiance(p: Vec3, n: Vec3, light: &Light) -> f32 {
    let (position, intensity, cone) = match *light {
        Light::Spot { position, direction, intensity, inner_cone, outer_cone } => {
            (position, intensity.x, Some((direction, inner_cone, outer_cone)))
        }
        Light::Point { position, intensity } => (position, intensity.x, None),
        Light::Directional { .. } | Light::Patch { .. } => unreachable!(),
    };
    let to_light = position - p;
    let d2 = to_light.length_squared();
    let l = to_light / d2.sqrt();
    let falloff = match cone {
        Some((direction, inner, outer)) => {
            let t = ((direction.dot(-l) - outer.cos()) / (inner.cos() - outer.cos())).clamp(0.0, 1.0);
            t * t
        }
        None => 1.0,
    };
    intensity * falloff * n.dot(l).max(0.0) / d2
}

fn light_position(light: &Light) -> Vec3 {
    match *light {
        Light::Spot { position, .. } | Light::Point { position, .. } => position,
        Light::Directional { .. } | Light::Patch { .. } => unreachable!(),
    }
}

/// Renders the Cornell box with `extra` light arguments and checks every
/// floor pixel: within 1% of the closed form where a ray cast says it is lit
/// (and lit 1 cm around it), dark where it is occluded (and around it);
/// penumbrae are skipped. Returns (lit, shadowed) pixel counts.
fn check_cornell_floor(extra: &[&str], light: Light) -> (usize, usize) {
    let mut args = vec!["--scene", "cornell", "--size", "480x288", "--frames", "2", "--warmup", "1"];
    args.extend(extra);
    let run = render_checked(&args);
    let scene = Scene::load("cornell").unwrap();
    let light_pos = light_position(&light);
    let o = &run.outputs;
    let max_e = point_or_spot_irradiance(Vec3::new(light_pos.x, 0.0, light_pos.z), Vec3::Y, &light);
    let (mut lit, mut shadowed, mut worst) = (0, 0, 0.0f32);
    for i in 0..(o.width * o.height) as usize {
        let n = Vec3::from(px3(&o.normal, i));
        let p = Vec3::from(px3(&o.position, i));
        // Floor pixels only: normal +y, on the plane y = 0.
        if (n - Vec3::Y).length() > 1e-2 || p.y.abs() > 1e-4 {
            continue;
        }
        let expected = point_or_spot_irradiance(p, Vec3::Y, &light);
        if expected < 0.02 * max_e {
            continue;
        }
        let e = px3(&o.direct, i)[0];
        let probes = [Vec3::ZERO, Vec3::X, -Vec3::X, Vec3::Z, -Vec3::Z].map(|d| visible(&scene, p + d * 0.01, light_pos));
        if probes.iter().all(|&v| v) {
            let rel = (e - expected).abs() / expected;
            worst = worst.max(rel);
            assert!(rel < 0.01, "{extra:?}: pixel {i} at {p}: direct {e}, analytic {expected} ({:.2}% off)", rel * 100.0);
            lit += 1;
        } else if probes.iter().all(|&v| !v) {
            assert!(
                e < 0.01 * expected,
                "{extra:?}: pixel {i} at {p} is behind a block but has irradiance {e} (unshadowed {expected})"
            );
            shadowed += 1;
        }
    }
    eprintln!("{extra:?}: checked {lit} lit floor pixels (worst {:.3}% off) and {shadowed} shadowed ones", worst * 100.0);
    (lit, shadowed)
}

#[test]
fn cornell_floor_matches_the_spot_light_analytically() {
    let (lit, shadowed) = check_cornell_floor(&[], builtin::cornell_light());
    assert!(lit > 1500, "only {lit} lit floor pixels were checked");
    assert!(shadowed > 200, "only {shadowed} shadowed floor pixels were checked");
    // The walls are outside the cone: no direct light reaches them.
    let run = render_checked(&["--scene", "cornell", "--size", "240x144", "--frames", "1", "--warmup", "0"]);
    let o = &run.outputs;
    for i in 0..(o.width * o.height) as usize {
        let n = Vec3::from(px3(&o.normal, i));
        let p = Vec3::from(px3(&o.position, i));
        let on_wall = (n.x.abs() > 0.99 || n.z.abs() > 0.99) && (p.x < 1e-3 || p.x > 0.549 || p.z > 0.559);
        if on_wall {
            assert_eq!(px3(&o.direct, i), [0.0; 3], "wall pixel {i} at {p} is lit directly");
        }
    }
}

#[test]
fn cornell_floor_under_a_point_light_across_cube_seams() {
    // Six shadow-map faces. The light hangs 0.2 m above the floor, just in
    // front of the tall block, so the seams between the -y face and the side
    // faces cross the floor (45° from the light, 0.2 m from its foot) right
    // through the blocks' shadows.
    let position = Vec3::new(0.278, 0.2, 0.2795);
    let light = Light::Point { position, intensity: Vec3::ONE };
    let (lit, shadowed) = check_cornell_floor(&["--point", "0.278,0.2,0.2795:1", "--shadow-size", "512"], light);
    assert!(lit > 1500 && shadowed > 500, "lit {lit}, shadowed {shadowed}");
}

#[test]
fn cornell_floor_under_a_wide_spot_uses_the_cube_map() {
    // 75° is wider than one perspective shadow map covers well.
    let outer = 75f32.to_radians();
    let light = Light::Spot {
        position: builtin::CORNELL_SPOT_POSITION,
        direction: Vec3::NEG_Y,
        intensity: Vec3::ONE,
        inner_cone: 0.8 * outer,
        outer_cone: outer,
    };
    assert_eq!(vplab::view::shadow_layers(&light), 6);
    let (lit, shadowed) = check_cornell_floor(&["--spot", "0.278,0.5478,0.2795:0,-1,0:75:1", "--shadow-size", "1024"], light);
    assert!(lit > 1500 && shadowed > 500, "lit {lit}, shadowed {shadowed}");
}

#[test]
fn corner_under_a_sun_receives_e_cos_theta_everywhere() {
    let run = render_checked(&["--scene", "corner", "--size", "256x160", "--frames", "1", "--warmup", "0"]);
    let o = &run.outputs;
    let expected = std::f32::consts::FRAC_1_SQRT_2; // E_L = 1, cos 45° on both planes
    let mut checked = 0;
    for i in 0..(o.width * o.height) as usize {
        if o.normal[3 * i..3 * i + 3] == [0.0; 3] {
            assert_eq!(px3(&o.direct, i), [0.0; 3], "background pixel {i} has irradiance");
            continue;
        }
        let e = px3(&o.direct, i);
        for c in e {
            assert!((c - expected).abs() < 0.01 * expected, "pixel {i}: {e:?}, expected {expected}");
        }
        checked += 1;
    }
    assert!(checked > 5000, "only {checked} pixels covered");
}

#[test]
fn corner_under_a_point_light_is_unshadowed_on_every_cube_face() {
    // A point light inside the corner: every floor and wall point sees it, so
    // any darkening would be a wrong cube face or a biased lookup.
    let light_pos = Vec3::new(0.3, 0.25, 0.5);
    let light = Light::Point { position: light_pos, intensity: Vec3::ONE };
    let scene = Scene::load("corner").unwrap();
    let gpu = common::validated_gpu();
    let camera = scene.camera().unwrap();
    let settings = vplab::renderer::Settings { width: 256, height: 160, shadow_size: 512, ..Default::default() };
    let mut r = vplab::renderer::Renderer::new(&gpu, scene, vec![light], camera, settings).unwrap();
    r.render(1, 0).unwrap();
    let o = r.read_back().unwrap();
    drop(r);
    gpu.wait_idle().unwrap();
    assert_eq!(gpu.validation_errors(), 0);
    assert!(gpu.live_allocations().is_empty());
    assert!(vplab::render::non_finite(&o).is_empty());
    let mut checked = 0;
    for i in 0..(o.width * o.height) as usize {
        let n = Vec3::from(px3(&o.normal, i));
        if n == Vec3::ZERO {
            continue;
        }
        let p = Vec3::from(px3(&o.position, i));
        let to_light = light_pos - p;
        let d2 = to_light.length_squared();
        let expected = n.dot(to_light / d2.sqrt()).max(0.0) / d2;
        let e = px3(&o.direct, i)[0];
        assert!(e.is_finite());
        // Skip the corner line itself, where the lookup offset of one plane
        // reaches into the other.
        if p.x.max(p.y) < 0.02 {
            continue;
        }
        assert!((e - expected).abs() < 0.01 * expected, "pixel {i} at {p} (n {n}): {e}, expected {expected}");
        checked += 1;
    }
    assert!(checked > 5000, "only {checked} pixels checked");
}

/// A quad (y = 0, geometric normal +y, seen from above) whose vertex normals
/// lean 60° towards +x. Lit from the seen side, it receives E·(n·l) with
/// the shading normal, in the direct pass and the ground truth alike. Lit
/// from behind (the light 17° below the plane), the side seen receives
/// nothing, though n·l = 0.69: the ground truth's shadow rays meet the quad
/// itself, and the direct pass must agree rather than light it through its
/// own surface (as a leaf with bent normals was, by 2.06 W/m²).
#[test]
fn a_light_behind_the_side_seen_gives_no_direct_light_whatever_the_shading_normal() {
    use common::gltf_files::{one_mesh, Builder};
    let dir = tempfile::tempdir().unwrap();
    let n = Vec3::new(60f32.to_radians().sin(), 60f32.to_radians().cos(), 0.0);
    let mut b = Builder::default();
    let position = b.vec3(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 1.0], [0.0, 0.0, 1.0]]);
    let normal = b.vec3(&[n.to_array(); 4]);
    let indices = b.indices(&[0, 2, 1, 0, 3, 2], 5123);
    let mut doc = one_mesh(serde_json::json!({"attributes": {"POSITION": position, "NORMAL": normal}, "indices": indices}));
    doc["materials"] = serde_json::json!([{"doubleSided": true}]);
    let path = b.write_gltf(dir.path(), "leaning.gltf", doc);
    let path = path.to_str().unwrap();
    for (to_light, lit) in [(Vec3::new(1.0, 1.0, 0.0), true), (Vec3::new(1.0, -0.3, 0.0), false)] {
        let l = to_light.normalize();
        let sun = format!("{},{},{}:3", -l.x, -l.y, -l.z);
        let want = if lit { 3.0 * n.dot(l) } else { 0.0 };
        assert!(!lit || want > 2.8, "{want}");
        assert!(lit || n.dot(l) > 0.6, "the shading normal faces the light behind");
        for technique in ["direct", "groundtruth"] {
            let mut args = vec!["--scene", path, "--technique", technique, "--size", "48x48", "--sun", &sun];
            args.extend(["--camera", "0.5,2,0.55:0.5,0,0.5:40"]);
            args.extend(if technique == "direct" { ["--frames", "1", "--warmup", "0"] } else { ["--spp", "8", "--seed", "1"] });
            let o = render_checked(&args).outputs;
            let mut checked = 0;
            for i in 0..(o.width * o.height) as usize {
                let p = px3(&o.position, i);
                if px3(&o.normal, i) == [0.0; 3] || !(0.1..0.9).contains(&p[0]) || !(0.1..0.9).contains(&p[2]) {
                    continue;
                }
                let e = px3(&o.direct, i)[1];
                assert!((e - want).abs() < 0.01, "{technique}, light towards {l}: E {e} at {p:?}, want {want}");
                checked += 1;
            }
            assert!(checked > 500, "{technique}: {checked} pixels");
        }
    }
}

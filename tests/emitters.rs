//! Emissive surfaces as lights (SPEC §3): an open corner (floor y = 0 of
//! albedo 0.8, wall x = 0 of albedo 0.6, unit quads) lit only by a black
//! rectangle that emits L = 1 W/(m²·sr) downwards, x and z in [0.3, 0.7] at
//! y = 0.9. Nothing occludes anything below it, so the reference is
//! computed independently of vplab: the direct irradiance of a uniform
//! polygon in closed form (Lambert's, `form_factor`), the one bounce from
//! the other quad by a midpoint quadrature of that closed form. The ground
//! truth and `exhaustive` (as --emitter-samples grows) are held to it; a
//! one-sided emitter lights one side alone; a textured one emits its
//! texels; an emitter and a sun together are the sum of each alone.
mod common;
use common::gltf_files::Builder;
use common::{form_factor, px3, render_checked};
use glam::DVec3;
use serde_json::json;
use std::path::Path;

const FLOOR_ALBEDO: f64 = 0.8;
const WALL_ALBEDO: f64 = 0.6;
const PANEL_Y: f64 = 0.9;
const PANEL: [DVec3; 4] =
    [DVec3::new(0.3, PANEL_Y, 0.3), DVec3::new(0.7, PANEL_Y, 0.3), DVec3::new(0.7, PANEL_Y, 0.7), DVec3::new(0.3, PANEL_Y, 0.7)];
const CAMERA: &str = "1.3,0.9,1.5:0.3,0.3,0.5:60";

/// How the panel is written.
struct Panel {
    /// emissiveFactor × KHR_materials_emissive_strength.
    strength: f32,
    double_sided: bool,
    /// An emissiveTexture: 2x2 RGBA8 texels (sRGB), stretched over the panel.
    texture: Option<[[u8; 4]; 4]>,
}

const PLAIN: Panel = Panel { strength: 1.0, double_sided: false, texture: None };

/// The corner and its panel as a .gltf in `dir`; its path.
fn write_corner(dir: &Path, name: &str, panel: &Panel) -> String {
    let mut b = Builder::default();
    // Counter-clockwise seen from the side each normal faces.
    let quads: [([[f32; 3]; 4], [f32; 3]); 3] = [
        ([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 0.0, 0.0]], [0.0, 1.0, 0.0]),
        ([[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 1.0], [0.0, 0.0, 1.0]], [1.0, 0.0, 0.0]),
        (PANEL.map(|p| p.as_vec3().to_array()), [0.0, -1.0, 0.0]),
    ];
    let mut primitives = Vec::new();
    for (m, (corners, normal)) in quads.iter().enumerate() {
        let position = b.vec3(corners);
        let normal = b.vec3(&[*normal; 4]);
        let uv = b.vec2(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
        let index = b.indices(&[0, 1, 2, 0, 2, 3], 5125);
        primitives.push(
            json!({"attributes": {"POSITION": position, "NORMAL": normal, "TEXCOORD_0": uv}, "indices": index, "material": m}),
        );
    }
    let diffuse = |a: f64| json!({"pbrMetallicRoughness": {"baseColorFactor": [a, a, a, 1.0], "metallicFactor": 0.0}});
    let mut emitter = json!({
        "name": "panel",
        "pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0], "metallicFactor": 0.0},
        "emissiveFactor": [1.0, 1.0, 1.0],
        "doubleSided": panel.double_sided,
        "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": panel.strength}},
    });
    let mut extra = json!({
        "extensionsUsed": ["KHR_materials_emissive_strength"],
        "materials": [diffuse(FLOOR_ALBEDO), diffuse(WALL_ALBEDO)],
        "meshes": [{"primitives": primitives}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
        "scene": 0,
    });
    if let Some(texels) = panel.texture {
        let png = png_2x2(&texels);
        let uri = format!("data:image/png;base64,{}", common::base64(&png));
        emitter["emissiveTexture"] = json!({"index": 0});
        emitter["pbrMetallicRoughness"]["baseColorTexture"] = json!({"index": 0});
        extra["images"] = json!([{"uri": uri}]);
        extra["textures"] = json!([{"source": 0, "sampler": 0}]);
        // Nearest: each texel a quarter of the panel (the trace reads level 0).
        extra["samplers"] = json!([{"magFilter": 9728, "minFilter": 9728}]);
    }
    extra["materials"].as_array_mut().unwrap().push(emitter);
    b.write_gltf(dir, name, extra).display().to_string()
}

fn png_2x2(texels: &[[u8; 4]; 4]) -> Vec<u8> {
    let mut img = image::RgbaImage::new(2, 2);
    for (i, t) in texels.iter().enumerate() {
        img.put_pixel(i as u32 % 2, i as u32 / 2, image::Rgba(*t));
    }
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

/// The panel's direct irradiance at x (normal n): π L × its form factor
/// where x lies below it (it emits downwards), else 0.
fn panel_irradiance(x: DVec3, n: DVec3) -> f64 {
    if x.y >= PANEL_Y {
        return 0.0;
    }
    std::f64::consts::PI * form_factor(x, n, &PANEL)
}

/// The one bounce at x (normal n) from the other quad: midpoint quadrature
/// (g × g cells) of ρ/π · E_panel(q) · cosθ_x cosθ_q / r² over it.
fn bounce(x: DVec3, n: DVec3, on_floor: bool, g: usize) -> f64 {
    let (albedo, normal) = if on_floor { (WALL_ALBEDO, DVec3::X) } else { (FLOOR_ALBEDO, DVec3::Y) };
    let mut sum = 0.0;
    for i in 0..g {
        for j in 0..g {
            let (a, b) = ((i as f64 + 0.5) / g as f64, (j as f64 + 0.5) / g as f64);
            // The floor receives from the wall (x = 0), the wall from the floor (y = 0).
            let q = if on_floor { DVec3::new(0.0, a, b) } else { DVec3::new(a, 0.0, b) };
            let d = q - x;
            let r2 = d.length_squared();
            let w = d / r2.sqrt();
            let (cx, cq) = (n.dot(w), -normal.dot(w));
            if cx > 0.0 && cq > 0.0 {
                sum += albedo / std::f64::consts::PI * panel_irradiance(q, normal) * cx * cq / r2;
            }
        }
    }
    sum / (g * g) as f64
}

/// The reference at every receiver pixel a seam's `margin` off the corner
/// and below the panel: (pixel, direct, indirect).
fn references(run: &vplab::render::RenderRun, margin: f64) -> Vec<(usize, f64, f64)> {
    let o = &run.outputs;
    (0..(o.width * o.height) as usize)
        .filter_map(|i| {
            let x = DVec3::from(px3(&o.position, i).map(|c| c as f64));
            let n = DVec3::from(px3(&o.normal, i).map(|c| c as f64));
            let on_floor = (n - DVec3::Y).length() < 1e-2 && x.x > margin;
            let on_wall = (n - DVec3::X).length() < 1e-2 && x.y > margin && x.y < PANEL_Y - margin;
            (on_floor || on_wall).then(|| (i, panel_irradiance(x, n), bounce(x, n, on_floor, 64)))
        })
        .collect()
}

/// Median |relative error| of the red channel against the references
/// (direct, indirect), over pixels whose reference is above 1 % of its largest.
fn median_errors(run: &vplab::render::RenderRun, refs: &[(usize, f64, f64)]) -> (f64, f64) {
    median_errors_of(run, refs, 100)
}

/// From a reference (pixel, direct, indirect): (vplab's value, the reference's).
type Pick<'a> = dyn Fn(&(usize, f64, f64)) -> (f64, f64) + 'a;

/// `median_errors` over at least `least` pixels.
fn median_errors_of(run: &vplab::render::RenderRun, refs: &[(usize, f64, f64)], least: usize) -> (f64, f64) {
    let median = |pick: &Pick| {
        let top = refs.iter().map(|r| pick(r).1).fold(0.0, f64::max);
        let mut e: Vec<f64> =
            refs.iter().map(pick).filter(|&(_, want)| want > 0.01 * top).map(|(got, want)| (got / want - 1.0).abs()).collect();
        assert!(e.len() > least, "{} pixels compared", e.len());
        e.sort_by(f64::total_cmp);
        e[e.len() / 2]
    };
    let o = &run.outputs;
    let direct = median(&|r| (o.direct[3 * r.0] as f64, r.1));
    let indirect = median(&|r| (o.indirect[3 * r.0] as f64, r.2));
    (direct, indirect)
}

#[test]
fn the_ground_truth_matches_the_closed_form_under_a_rectangle() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_corner(dir.path(), "corner_panel", &PLAIN);
    let args = ["--scene", &scene, "--technique", "groundtruth", "--size", "96x64", "--camera", CAMERA];
    let run = render_checked(&[&args[..], &["--spp", "2048", "--target-error", "0"]].concat());
    let refs = references(&run, 0.05);
    let (direct, indirect) = median_errors(&run, &refs);
    let near: Vec<_> = refs.iter().filter(|r| px3(&run.outputs.position, r.0)[1] > 0.75).copied().collect();
    let (near_direct, near_indirect) = median_errors_of(&run, &near, 10);
    eprintln!(
        "ground truth: median |error| direct {:.2} %, indirect {:.2} %; near the panel {:.2} %, {:.2} %",
        100.0 * direct,
        100.0 * indirect,
        100.0 * near_direct,
        100.0 * near_indirect
    );
    assert!(direct < 0.02, "direct off by a median {:.2} %", 100.0 * direct);
    assert!(indirect < 0.03, "indirect off by a median {:.2} %", 100.0 * indirect);
    // Bounce, shadow and direct rays; none leaves a light (the scene has
    // no punctual light: the panel's patches are not traced).
    let rays = run.groundtruth.as_ref().unwrap().rays_by_kind;
    assert!(rays[0] > 0 && rays[2] > 0 && rays[4] > 0 && rays[1] == 0 && rays[3] == 0, "{rays:?}");
}

#[test]
fn exhaustive_converges_to_the_closed_form_as_the_samples_grow() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_corner(dir.path(), "corner_panel", &PLAIN);
    let mut errors = Vec::new();
    let mut refs = None;
    // 1, 4 and the default (EMITTER_SAMPLES_CURVE lists others: the curve of docs/techniques.md).
    let default = vplab::domain::settings::DEFAULT_EMITTER_SAMPLES.to_string();
    let ks = std::env::var("EMITTER_SAMPLES_CURVE").unwrap_or(format!("1,4,{default}"));
    for k in ks.split(',') {
        let args = ["--scene", &scene, "--technique", "exhaustive", "--size", "96x64", "--camera", CAMERA];
        let run =
            render_checked(&[&args[..], &["--rsm-size", "32x32", "--indirect-size", "96x64", "--emitter-samples", k]].concat());
        let refs = refs.get_or_insert_with(|| references(&run, 0.05));
        let e = median_errors(&run, refs);
        // Near the emitter (the wall from 0.15 below the panel to it), where a point is not a surface.
        let near: Vec<_> = refs.iter().filter(|r| px3(&run.outputs.position, r.0)[1] > 0.75).copied().collect();
        let (near_direct, near_indirect) = median_errors_of(&run, &near, 10);
        eprintln!(
            "exhaustive, {k} samples: median |error| direct {:.2} %, indirect {:.2} %; near the panel {:.2} %, {:.2} % ({} pixels), {} ms",
            100.0 * e.0,
            100.0 * e.1,
            100.0 * near_direct,
            100.0 * near_indirect,
            near.len(),
            run.timings.frame_ms.as_ref().map_or(f64::NAN, |f| f.median)
        );
        errors.push(e);
    }
    assert!(errors[2].0 < errors[0].0 && errors[2].1 < errors[0].1, "{errors:?}");
    assert!(errors[2].0 < 0.03, "direct at the default samples: {:.2} %", 100.0 * errors[2].0);
    assert!(errors[2].1 < 0.05, "indirect at the default samples: {:.2} %", 100.0 * errors[2].1);
}

/// Light reaching the floor point under the panel's centre and the same
/// point of a ceiling above it, by the ground truth's direct light.
#[test]
fn a_one_sided_emitter_lights_one_side_and_a_double_sided_both() {
    let dir = tempfile::tempdir().unwrap();
    // Seen from below (the camera under the panel, looking up), and from above.
    let below = "0.5,0.2,0.5:0.5,1,0.6:40";
    let above = "0.5,1.6,0.5:0.5,0,0.6:40";
    let centre = |run: &vplab::render::RenderRun| {
        let o = &run.outputs;
        let i = (o.height / 2 * o.width + o.width / 2) as usize;
        (o.final_rgb8[3 * i] as f32, o.direct[3 * i])
    };
    for (double_sided, name) in [(false, "one_sided"), (true, "double_sided")] {
        let panel = Panel { double_sided, ..PLAIN };
        let scene = write_corner(dir.path(), name, &panel);
        let base = ["--scene", &scene, "--technique", "groundtruth", "--size", "32x32", "--spp", "64", "--exposure", "1"];
        let from_below = render_checked(&[&base[..], &["--camera", below]].concat());
        let from_above = render_checked(&[&base[..], &["--camera", above]].concat());
        // The panel fills the centre of both views: its emission shows
        // from the side that emits (the image at L·exposure = 1 is bright).
        let (seen_below, _) = centre(&from_below);
        let (seen_above, _) = centre(&from_above);
        assert!(seen_below > 100.0, "{name}: the emitting side looks {seen_below}");
        if double_sided {
            assert!(seen_above > 100.0, "{name}: its back looks {seen_above}");
        } else {
            assert_eq!(seen_above, 0.0, "{name}: the back of a black one-sided emitter looks lit");
        }
    }
    // The energy: only the floor under the panel receives direct light from
    // a one-sided panel; the wall above it does not.
    let scene = write_corner(dir.path(), "one_sided_again", &PLAIN);
    let run =
        render_checked(&["--scene", &scene, "--technique", "groundtruth", "--size", "64x48", "--spp", "64", "--camera", CAMERA]);
    let o = &run.outputs;
    for i in 0..(o.width * o.height) as usize {
        let x = DVec3::from(px3(&o.position, i).map(|c| c as f64));
        let n = DVec3::from(px3(&o.normal, i).map(|c| c as f64));
        if (n - DVec3::X).length() < 1e-2 && x.y > PANEL_Y + 0.02 {
            assert_eq!(o.direct[3 * i], 0.0, "the wall above a downward panel at {x} receives direct light");
        }
    }
}

/// A texture of one grey: the emission is the factor times that grey,
/// exactly as an untextured panel of the product (the same alias table,
/// the same points); a texture of one white and three black texels: the
/// flux of a quarter, and the K patches all lie in its quarter.
#[test]
fn a_textured_emitter_emits_its_texels() {
    let dir = tempfile::tempdir().unwrap();
    let grey = 188u8;
    let linear = common::srgb_to_linear(grey) as f32;
    let textured = write_corner(dir.path(), "grey", &Panel { texture: Some([[grey, grey, grey, 255]; 4]), ..PLAIN });
    let plain = write_corner(dir.path(), "plain", &Panel { strength: linear, ..PLAIN });
    let render = |scene: &str| {
        render_checked(&["--scene", scene, "--technique", "groundtruth", "--size", "48x32", "--spp", "32", "--camera", CAMERA])
    };
    let (a, b) = (render(&textured), render(&plain));
    let energy = |v: &[f32]| v.iter().map(|&c| c as f64).sum::<f64>();
    for (name, x, y) in [("direct", &a.outputs.direct, &b.outputs.direct), ("indirect", &a.outputs.indirect, &b.outputs.indirect)]
    {
        let (ex, ey) = (energy(x), energy(y));
        assert!(ey > 0.0 && (ex / ey - 1.0).abs() < 1e-4, "{name}: textured {ex} vs plain {ey}");
    }
    // One white texel of four: a quarter of the flux, all of it in its quarter.
    let white = [255, 255, 255, 255];
    let black = [0, 0, 0, 255];
    let quarter = write_corner(dir.path(), "quarter", &Panel { texture: Some([white, black, black, black]), ..PLAIN });
    let scene = vplab::scene::Scene::load(&quarter).unwrap();
    let emitters = vplab::scene::emitters::emitters(&scene);
    let full = std::f64::consts::PI * 0.16;
    let flux = emitters[0].flux()[0];
    // The mean over 8x8 points per triangle: a quarter of the texels by area, to the grid's edge.
    assert!((flux / full - 0.25).abs() < 0.03, "flux {flux} of {full}");
    let patches = vplab::scene::emitters::patch_lights(&scene, &emitters[0], 16);
    let mut total = 0.0;
    for p in &patches {
        let vplab::scene::Light::Patch { position, intensity, .. } = *p else { panic!("{p:?}") };
        // The white texel (0, 0) covers uv [0, ½]²: x in [0.3, 0.5], z in [0.3, 0.5].
        if intensity.x > 0.0 {
            assert!(position.x <= 0.5 + 1e-6 && position.z <= 0.5 + 1e-6, "a lit patch at {position}");
        }
        total += vplab::lights::power(p, &scene.bounds);
    }
    assert!(total > 0.0 && (total / flux - 1.0).abs() < 0.35, "patches emit {total} of {flux}");
}

#[test]
fn the_patches_conserve_the_flux_and_stratify_the_surface() {
    let dir = tempfile::tempdir().unwrap();
    for double_sided in [false, true] {
        let path = write_corner(dir.path(), "plain", &Panel { double_sided, ..PLAIN });
        let scene = vplab::scene::Scene::load(&path).unwrap();
        let emitters = vplab::scene::emitters::emitters(&scene);
        assert_eq!(emitters.len(), 1);
        let flux = emitters[0].flux()[0];
        let sides = if double_sided { 2.0 } else { 1.0 };
        assert!((flux - sides * std::f64::consts::PI * 0.16).abs() < 1e-6, "{flux}");
        for k in [1, 2, 7, 16, 64] {
            let patches = vplab::scene::emitters::patch_lights(&scene, &emitters[0], k);
            assert_eq!(patches.len(), k as usize);
            let total: f64 = patches.iter().map(|p| vplab::lights::power(p, &scene.bounds)).sum();
            assert!((total / flux - 1.0).abs() < 1e-5, "{k} patches emit {total} of {flux}");
            // Every patch on the panel, its normal the panel's, the sides its.
            for p in &patches {
                let vplab::scene::Light::Patch { position, normal, two_sided, .. } = *p else { panic!() };
                assert!((position.y as f64 - PANEL_Y).abs() < 1e-6 && (0.3..=0.7).contains(&position.x), "{position}");
                assert!((normal - glam::Vec3::NEG_Y).length() < 1e-6 && two_sided == double_sided);
            }
        }
        // 16 patches: each quarter of the panel holds four.
        let patches = vplab::scene::emitters::patch_lights(&scene, &emitters[0], 16);
        for (qx, qz) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
            let inside = patches
                .iter()
                .filter(|p| {
                    let vplab::scene::Light::Patch { position, .. } = **p else { return false };
                    ((position.x > 0.5) as i32, (position.z > 0.5) as i32) == (qx, qz)
                })
                .count();
            assert!((3..=5).contains(&inside), "quarter {qx},{qz}: {inside} of 16");
        }
    }
}

/// An emitter and a sun together light as the sum of each alone: exhaustive
/// (deterministic) to the half floats' rounding of the RSM's flux.
#[test]
fn an_emitter_and_a_sun_add() {
    let dir = tempfile::tempdir().unwrap();
    let lit = write_corner(dir.path(), "lit", &PLAIN);
    let dark = write_corner(dir.path(), "dark", &Panel { strength: 0.0, ..PLAIN });
    let sun = "-1,-1,-0.2:0.5";
    let base = |scene: &str| -> Vec<String> {
        ["--scene", scene, "--technique", "exhaustive", "--size", "64x48", "--rsm-size", "32x32", "--indirect-size", "64x48"]
            .iter()
            .chain(&["--camera", CAMERA, "--emitter-samples", "4"])
            .map(|s| s.to_string())
            .collect()
    };
    let run = |extra: &[&str], scene: &str| {
        let mut a = base(scene);
        a.extend(extra.iter().map(|s| s.to_string()));
        render_checked(&a.iter().map(String::as_str).collect::<Vec<_>>())
    };
    let both = run(&["--sun", sun], &lit);
    let panel = run(&[], &lit);
    let sun_alone = run(&["--sun", sun], &dark);
    let energy = |v: &[f32]| v.iter().map(|&c| c as f64).sum::<f64>();
    for (name, f) in [("direct", 0usize), ("indirect", 1)] {
        let pick = |r: &vplab::render::RenderRun| if f == 0 { energy(&r.outputs.direct) } else { energy(&r.outputs.indirect) };
        let (b, p, s) = (pick(&both), pick(&panel), pick(&sun_alone));
        assert!(p > 0.0 && s > 0.0, "{name}: {p} {s}");
        assert!((b / (p + s) - 1.0).abs() < 2e-3, "{name}: together {b}, apart {p} + {s}");
    }
}

/// SII and the RSM gather at 1024 VPLs, the panel as its default patches
/// sharing them: their indirect light within 10 % (median) of the closed form.
#[test]
fn sii_and_the_gather_light_the_corner_as_the_closed_form() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_corner(dir.path(), "corner_panel", &PLAIN);
    let mut refs = None;
    for technique in ["sii", "rsm"] {
        let run = render_checked(&[
            "--scene",
            &scene,
            "--technique",
            technique,
            "--size",
            "96x64",
            "--indirect-size",
            "96x64",
            "--rsm-size",
            "64x64",
            "--vpls",
            "1024",
            "--camera",
            CAMERA,
            "--frames",
            "1",
            "--warmup",
            "0",
        ]);
        let refs = refs.get_or_insert_with(|| references(&run, 0.05));
        let (direct, indirect) = median_errors(&run, refs);
        eprintln!("{technique}: median |error| direct {:.2} %, indirect {:.2} %", 100.0 * direct, 100.0 * indirect);
        assert!(indirect < 0.10, "{technique}: indirect off by a median {:.2} %", 100.0 * indirect);
    }
}

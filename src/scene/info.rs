//! `vplab info SCENE`: what a scene holds (triangles, bounds, materials,
//! textures, lights, cameras) and what the loader approximated or ignored,
//! so that a user knows what is rendered before rendering it.
use super::{Light, Mipmaps, Sampler, Scene, Wrap};
use std::fmt::Write;

fn v3(v: glam::Vec3) -> String {
    format!("({:.4}, {:.4}, {:.4})", v.x, v.y, v.z)
}

/// A sampler in words, or None for the default (repeat, linear, mipmaps).
fn sampler_words(s: &Sampler) -> Option<String> {
    if *s == Sampler::default() {
        return None;
    }
    let wrap = |w: Wrap| match w {
        Wrap::Repeat => "repeat",
        Wrap::MirroredRepeat => "mirrored repeat",
        Wrap::ClampToEdge => "clamp to edge",
    };
    let filter = |nearest: bool| if nearest { "nearest" } else { "linear" };
    let mipmaps = match s.mipmaps {
        Mipmaps::None => "no mipmaps",
        Mipmaps::Nearest => "nearest mipmap",
        Mipmaps::Linear => "linear mipmaps",
    };
    Some(format!(
        "wrap {} × {}, magnified {}, minified {} with {mipmaps}",
        wrap(s.wrap_s),
        wrap(s.wrap_t),
        filter(s.mag_nearest),
        filter(s.min_nearest)
    ))
}

/// The description `vplab info` prints.
pub fn describe(spec: &str, scene: &Scene) -> String {
    let mut s = String::new();
    let b = &scene.bounds;
    // Writing to a String cannot fail.
    let _ = writeln!(
        s,
        "scene {spec}: {} triangles, {} vertices{}, {} draws",
        scene.triangle_count(),
        scene.positions.len(),
        if scene.colors.is_empty() { "" } else { " with COLOR_0 vertex colours" },
        scene.draws.len()
    );
    let _ = writeln!(s, "bounds: min {}, max {}, diagonal {:.4} m", v3(b.min), v3(b.max), b.diagonal());
    let _ = writeln!(s, "materials ({}):", scene.materials.len());
    for (i, m) in scene.materials.iter().enumerate() {
        let texture = match m.base_color_texture {
            Some(t) => {
                let t2 = &scene.textures[t as usize];
                let sampler = sampler_words(&m.sampler).map(|w| format!(", {w}")).unwrap_or_default();
                format!("texture {t} '{}' ({}x{}{sampler})", t2.name, t2.width, t2.height)
            }
            None => "no texture".to_string(),
        };
        let alpha = match m.alpha_cutoff {
            Some(c) => format!("alpha masked below {c}"),
            None => "opaque".to_string(),
        };
        let emission = if m.is_emissive() {
            let texture = m.emissive_texture.map(|t| format!(" × texture {t}")).unwrap_or_default();
            let sides = if m.double_sided { "both sides" } else { "one side" };
            format!(", emits {} W/(m²·sr){texture} from {sides}", v3(glam::Vec3::from(m.emissive)))
        } else {
            String::new()
        };
        let _ = writeln!(s, "  {i} '{}': baseColorFactor {:?}, {texture}, {alpha}{emission}", m.name, m.base_color_factor);
    }
    let emitters = crate::scene::emitters::emitters(scene);
    let _ = writeln!(s, "emitters ({}):", emitters.len());
    if emitters.is_empty() {
        let _ = writeln!(s, "  none");
    }
    for e in &emitters {
        let flux = e.flux();
        let _ = writeln!(
            s,
            "  material {} '{}': {} triangles, {:.4e} m², {}, flux ({:.4e}, {:.4e}, {:.4e}) W (π·A·L{})",
            e.material,
            e.name,
            e.triangles.len(),
            e.area(),
            if e.double_sided() { "both sides" } else { "one side" },
            flux[0],
            flux[1],
            flux[2],
            if e.double_sided() { " per side, both" } else { "" }
        );
    }
    if !emitters.is_empty() {
        let _ = writeln!(
            s,
            "  the ground truth samples their triangles; rsm, sii and exhaustive light by --emitter-samples points of each"
        );
    }
    let _ = writeln!(s, "lights ({}):", scene.lights.len());
    if scene.lights.is_empty() && emitters.is_empty() {
        let _ = writeln!(s, "  none: renders use the default sun (--sun 0.3,-1,-0.4:3) unless given one");
    } else if scene.lights.is_empty() {
        let _ = writeln!(s, "  none: the emitters light the scene");
    }
    for (i, (l, name)) in scene.lights.iter().zip(&scene.light_names).enumerate() {
        let what = match *l {
            Light::Directional { direction, irradiance } => {
                format!("directional, travelling {}, irradiance {} W/m²", v3(direction), v3(irradiance))
            }
            Light::Spot { position, direction, intensity, inner_cone, outer_cone } => format!(
                "spot at {}, towards {}, intensity {} W/sr, cone {:.1}°–{:.1}°",
                v3(position),
                v3(direction),
                v3(intensity),
                inner_cone.to_degrees(),
                outer_cone.to_degrees()
            ),
            Light::Point { position, intensity } => format!("point at {}, intensity {} W/sr", v3(position), v3(intensity)),
            Light::Patch { position, normal, intensity, two_sided } => format!(
                "emitter patch at {}, normal {}, intensity {} W/sr × cosθ{}",
                v3(position),
                v3(normal),
                v3(intensity),
                if two_sided { " (both sides)" } else { "" }
            ),
        };
        let power = crate::lights::power(l, &scene.bounds);
        let _ = writeln!(s, "  {i} '{name}': {what}, emitting {power:.4e} W towards the scene");
    }
    if scene.lights.len() > 1 {
        let _ = writeln!(s, "  every light lights a render by default; --light LIST chooses some");
    }
    let _ = writeln!(s, "cameras ({}):", scene.cameras.len());
    if scene.cameras.is_empty() {
        let _ = writeln!(s, "  none: renders frame the bounds automatically unless given --camera");
    }
    for (i, (name, c)) in scene.cameras.iter().enumerate() {
        let used = if i == 0 { " (used by default; --gltf-camera chooses)" } else { "" };
        let _ = writeln!(
            s,
            "  {i} '{name}': eye {}, looking towards {}, up {}, vertical field of view {:.1}°{used}",
            v3(c.eye),
            v3(c.target),
            v3(c.up),
            c.yfov.to_degrees()
        );
    }
    let _ = writeln!(s, "approximated or ignored ({}):", scene.notes.len());
    if scene.notes.is_empty() {
        let _ = writeln!(s, "  nothing");
    }
    for n in &scene.notes {
        let _ = writeln!(s, "  - {n}");
    }
    s
}

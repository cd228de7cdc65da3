//! `vplab info SCENE --export DIR`: the scene as vplab loaded it, for
//! another renderer (tools/mitsuba_compare.py): one binary little-endian
//! PLY per draw (world-space positions and shading normals, after every
//! node transform) and `scene.json` naming each file with its material's
//! base colour, plus the scene's lights and cameras. Textures, vertex
//! colours and alpha masks are not exported; `scene.json` says where a
//! material has them.
use super::{Light, Scene};
use crate::output::write_atomic;
use crate::Result;
use serde_json::json;
use std::io::Write;
use std::path::Path;

fn v3(v: glam::Vec3) -> serde_json::Value {
    json!([v.x, v.y, v.z])
}

/// The light as `scene.json` holds it (the units of scene::Light).
pub fn light_json(light: &Light) -> serde_json::Value {
    match *light {
        Light::Directional { direction, irradiance } => {
            json!({"type": "directional", "direction": v3(direction), "irradiance": v3(irradiance)})
        }
        Light::Spot { position, direction, intensity, inner_cone, outer_cone } => json!({
            "type": "spot", "position": v3(position), "direction": v3(direction), "intensity": v3(intensity),
            "inner_cone_degrees": inner_cone.to_degrees(), "outer_cone_degrees": outer_cone.to_degrees(),
        }),
        Light::Point { position, intensity } => json!({"type": "point", "position": v3(position), "intensity": v3(intensity)}),
    }
}

/// Writes DIR/draw_K.ply for every draw and DIR/scene.json.
pub fn export(scene: &Scene, dir: &Path) -> Result<()> {
    let mut meshes = Vec::new();
    for (k, draw) in scene.draws.iter().enumerate() {
        let range = draw.first_index as usize..(draw.first_index + draw.index_count) as usize;
        let indices = &scene.indices[range];
        // The draw's vertices, renumbered from 0.
        let mut remap = std::collections::HashMap::new();
        let mut vertices = Vec::new();
        let faces: Vec<u32> = indices
            .iter()
            .map(|&i| {
                *remap.entry(i).or_insert_with(|| {
                    vertices.push(i as usize);
                    vertices.len() as u32 - 1
                })
            })
            .collect();
        let name = format!("draw_{k}.ply");
        write_atomic(&dir.join(&name), |w| {
            write!(
                w,
                "ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\n\
                 property float nx\nproperty float ny\nproperty float nz\nelement face {}\nproperty list uchar uint vertex_indices\nend_header\n",
                vertices.len(),
                faces.len() / 3
            )?;
            for &v in &vertices {
                for c in scene.positions[v].iter().chain(&scene.normals[v]) {
                    w.write_all(&c.to_le_bytes())?;
                }
            }
            for f in faces.chunks(3) {
                w.write_all(&[3u8])?;
                for i in f {
                    w.write_all(&i.to_le_bytes())?;
                }
            }
            Ok(())
        })?;
        let m = &scene.materials[draw.material as usize];
        meshes.push(json!({
            "file": name,
            "material": m.name,
            "base_color": m.base_color_factor,
            "textured": m.base_color_texture.is_some(),
            "alpha_mask": m.alpha_cutoff.is_some(),
        }));
    }
    let cameras: Vec<_> = scene
        .cameras
        .iter()
        .map(|(name, c)| json!({"name": name, "eye": v3(c.eye), "target": v3(c.target), "up": v3(c.up), "yfov_degrees": c.yfov.to_degrees()}))
        .collect();
    let lights: Vec<_> = scene.lights.iter().map(light_json).collect();
    let doc = json!({
        "scene": scene.name,
        "meshes": meshes,
        "lights": lights,
        "cameras": cameras,
        "vertex_colors": !scene.colors.is_empty(),
    });
    write_atomic(&dir.join("scene.json"), |w| {
        serde_json::to_writer_pretty(&mut *w, &doc).map_err(std::io::Error::other)?;
        writeln!(w)
    })
}

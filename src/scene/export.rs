//! `vplab info SCENE --export DIR`: the scene as vplab loaded it, for
//! another renderer (tools/mitsuba_compare.py): one binary little-endian
//! PLY per draw (world-space positions and shading normals, after every
//! node transform) and `scene.json` naming each file with its material's
//! base colour, plus the scene's lights and cameras. Textures, vertex
//! colours and alpha masks are not exported; `scene.json` says where a
//! material has them. Lights and cameras are written as timings.json
//! writes them (`Light::to_json`, `Camera::to_json`).
use super::Scene;
use crate::output::write_atomic;
use crate::Result;
use serde_json::json;
use std::io::Write;
use std::path::Path;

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
        .map(|(name, c)| {
            let mut c = c.to_json();
            c["name"] = json!(name);
            c
        })
        .collect();
    let lights: Vec<_> = scene.lights.iter().map(|l| l.to_json()).collect();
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

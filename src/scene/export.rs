//! `vplab info SCENE --export DIR`: the scene as vplab loaded it, for
//! another renderer (tools/mitsuba_compare.py): one binary little-endian
//! PLY per draw (world-space positions and shading normals, after every
//! node transform) and `scene.json` naming each file with its material's
//! base colour, plus the scene's lights and cameras. Textures, vertex
//! colours and alpha masks are not exported; `scene.json` says where a
//! material has them. Lights and cameras are written as timings.json
//! writes them (`Light::to_json`, `Camera::to_json`).
//!
//! Emissive surfaces: each mesh entry carries its material's `emissive`
//! radiance (rgb, W/(m²·sr)), `emissive_textured` and `double_sided`. An
//! emissive draw's PLY has three vertices of its own per triangle, each
//! with the triangle's geometric normal (v1−v0)×(v2−v0), normalised: the
//! side a one-sided emitter emits from is its winding's, and Mitsuba's area
//! emitter emits on the side of the shading normal (`area.cpp` tests
//! cos θ in the shading frame; `Mesh::sample_position` interpolates the
//! vertex normals), so the glTF's normals must not decide it.
use super::Scene;
use crate::output::write_atomic;
use crate::Result;
use serde_json::json;
use std::io::Write;
use std::path::Path;

/// Writes DIR/draw_K.ply for every draw and DIR/scene.json; an emissive
/// draw's normals are its triangles' winding normals (the module's doc).
pub fn export(scene: &Scene, dir: &Path) -> Result<()> {
    let mut meshes = Vec::new();
    for (k, draw) in scene.draws.iter().enumerate() {
        let m = &scene.materials[draw.material as usize];
        let range = draw.first_index as usize..(draw.first_index + draw.index_count) as usize;
        let indices = &scene.indices[range];
        // The draw's vertices (position, normal), renumbered from 0: shared
        // with their shading normals, or, for an emitter, three per triangle
        // with its geometric normal (a degenerate one keeps its normals: it
        // emits nothing).
        let mut vertices: Vec<([f32; 3], [f32; 3])> = Vec::new();
        let faces: Vec<u32> = if m.is_emissive() {
            for t in indices.chunks_exact(3) {
                let p = [t[0], t[1], t[2]].map(|i| glam::Vec3::from(scene.positions[i as usize]));
                let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
                for &i in t {
                    let normal = if n == glam::Vec3::ZERO { scene.normals[i as usize] } else { n.to_array() };
                    vertices.push((scene.positions[i as usize], normal));
                }
            }
            (0..indices.len() as u32).collect()
        } else {
            let mut remap = std::collections::HashMap::new();
            indices
                .iter()
                .map(|&i| {
                    *remap.entry(i).or_insert_with(|| {
                        vertices.push((scene.positions[i as usize], scene.normals[i as usize]));
                        vertices.len() as u32 - 1
                    })
                })
                .collect()
        };
        let name = format!("draw_{k}.ply");
        write_atomic(&dir.join(&name), |w| {
            write!(
                w,
                "ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\n\
                 property float nx\nproperty float ny\nproperty float nz\nelement face {}\nproperty list uchar uint vertex_indices\nend_header\n",
                vertices.len(),
                faces.len() / 3
            )?;
            for (position, normal) in &vertices {
                for c in position.iter().chain(normal) {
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
        meshes.push(json!({
            "file": name,
            "material": m.name,
            "base_color": m.base_color_factor,
            "textured": m.base_color_texture.is_some(),
            "alpha_mask": m.alpha_cutoff.is_some(),
            "emissive": m.emissive,
            "emissive_textured": m.emissive_texture.is_some(),
            "double_sided": m.double_sided,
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

//! What timings.json's `parameters` say of the frame's lights, its
//! emitters and its interleaving (render/mod.rs writes the rest).
use crate::domain::Technique;
use crate::renderer::Renderer;
use serde_json::json;

/// timings.json's `lights`: each light as `Light::to_json` records it, with
/// its name, where its maps' layers are, what a texel of them measures, and
/// its shares of the frame's work: of the reflected flux and of the VPLs
/// (techniques with an RSM), of the ground truth's light choices.
pub(super) fn lights_json(renderer: &Renderer, names: &[String]) -> serde_json::Value {
    let s = &renderer.settings;
    let shares = renderer.budget.as_ref().map(|b| b.flux_shares());
    let entries: Vec<serde_json::Value> = renderer
        .lights
        .iter()
        .zip(&renderer.frame_lights.lights)
        .enumerate()
        .map(|(i, (light, g))| {
            let mut entry = light.to_json();
            entry["index"] = json!(i);
            entry["name"] = json!(names[i]);
            entry["layers"] = json!([g.first_layer, g.layers]);
            if s.technique.uses_rsm() {
                entry["rsm_texel_measure"] = json!(g.texel_measure);
                entry["rsm_texel_measure_unit"] = json!(if g.kind == crate::gpu_types::LIGHT_DIRECTIONAL {
                    "m² perpendicular to the light"
                } else {
                    "m² on the plane at 1 m along the layer's axis (Ω = measure·cos³θ sr)"
                });
                entry["rsm_flux_scale"] = json!(g.flux_scale);
            }
            if let (Some(b), Some(shares)) = (&renderer.budget, &shares) {
                let n: u32 = b.counts.iter().sum();
                entry["reflected_flux_w"] = json!(b.flux[i]);
                entry["flux_share"] = json!(shares[i]);
                entry["vpls"] = json!(b.counts[i]);
                entry["vpl_share"] = json!(b.counts[i] as f64 / n.max(1) as f64);
                entry["sii_importance_scale"] = json!(g.importance_scale);
                entry["gather_weight_scale"] = json!(g.gather_scale);
            }
            if s.technique == Technique::Rsm {
                entry["gather_radius"] = json!(g.gather_radius);
                entry["gather_radius_unit"] = json!(if g.layers > 1 {
                    "radians of the cap around the receiver's direction from the light (cube RSM; rsm_radius × π)"
                } else {
                    "RSM texels (rsm_radius × the RSM's diagonal)"
                });
            }
            if s.technique == Technique::Groundtruth {
                entry["power_w"] = json!(crate::lights::power(light, &renderer.scene.bounds));
                entry["select_probability"] = json!(g.select_probability);
            }
            entry
        })
        .collect();
    json!(entries)
}

/// How the frame models the scene's emitters, in a sentence's words.
pub(super) fn emitter_model(emitters: &[crate::scene::emitters::Emitter], s: &crate::domain::Settings) -> String {
    let names: Vec<String> = emitters.iter().map(|e| format!("'{}' ({} triangles)", e.name, e.triangles.len())).collect();
    let how = if s.technique == Technique::Groundtruth {
        "their triangles sampled by flux (next-event estimation and cosine rays, balance heuristic)".to_string()
    } else {
        format!(
            "{} patch lights each (cosine lobes on the surface stratified by flux, each with its own cube of maps)",
            s.emitter_samples
        )
    };
    format!("{} lit by {how}", names.join(", "))
}

/// timings.json's `parameters.emitters`: each emitter and how it is modelled.
pub(super) fn emitters_json(emitters: &[crate::scene::emitters::Emitter], s: &crate::domain::Settings) -> serde_json::Value {
    let entries: Vec<serde_json::Value> = emitters
        .iter()
        .map(|e| {
            json!({
                "name": e.name,
                "material": e.material,
                "triangles": e.triangles.len(),
                "area_m2": e.area(),
                "double_sided": e.double_sided(),
                "flux_w": e.flux(),
                "modelled_as": if s.technique == Technique::Groundtruth {
                    "its triangles, sampled by flux (alias table) with next-event estimation and cosine rays, balance heuristic".to_string()
                } else {
                    format!("{} patch lights (parameters.lights[] of type patch)", s.emitter_samples)
                },
            })
        })
        .collect();
    json!(entries)
}

/// timings.json's `interleave`: what the interleaving stages did (null when
/// they did not run).
pub(super) fn interleave_json(renderer: &Renderer) -> serde_json::Value {
    let s = &renderer.settings;
    let Some(il) = renderer.interleave() else { return serde_json::Value::Null };
    let (lookups, intermediates) = il.remap_memory();
    let sizes: Vec<usize> = renderer.subsets().iter().map(|r| r.len()).collect();
    json!({
        "pattern": [s.pattern.0, s.pattern.1],
        "sub_buffers": s.pattern.0 * s.pattern.1,
        "stages": s.interleave,
        "split": s.split,
        "split_lookup_bytes": lookups,
        "split_intermediate_bytes": intermediates,
        "split_layout": "sub-buffer (i,j) holds the pixels x≡i mod N, y≡j mod M in order; tile i starts at i·⌊W/N⌋+min(i, W mod N)",
        "split_region": if s.split == crate::domain::SplitMethod::Remap { json!([il.layout.x.region(), il.layout.y.region()]) } else { serde_json::Value::Null },
        "vpl_assign": s.vpl_assign,
        "subset_weights": s.subset_weights,
        "subset_sizes": { "min": sizes.iter().min(), "max": sizes.iter().max() },
        "discontinuity": "another surface: normals apart by more than edge_normal_cos, or the chord between the two points farther from perpendicular to their normals' bisector than upsample_plane_tolerance × their mean camera distance (a sphere's or cylinder's chords are perpendicular to it); background; the buffer's edge",
        "edge_normal_cos": s.edge_normal_cos,
        "reconstruction": s.reconstruction,
        "blur": match s.reconstruction {
            crate::domain::Reconstruction::Box => "separable, one pass per axis, per residue mod the pattern's size n: the pixel's own residue is its value; each other residue on the pixel's surface is interpolated linearly between its nearest pixels either side, or is its nearest on the one side there is; the residues present are averaged (in the open, the tent n − |k|); the horizontal pass reads the lit sub-buffers in place",
            crate::domain::Reconstruction::Gaussian => "separable Gaussian, one pass per axis, walking out from each pixel until a discontinuity or the radius; normalised by the weights used",
        },
        "blur_sigma_fraction_of_pattern": (s.reconstruction == crate::domain::Reconstruction::Gaussian).then_some(s.blur_sigma),
        "blur_dispatches": il.blur.describe(),
    })
}

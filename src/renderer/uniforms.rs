//! The frame's uniform block (`FrameUniforms`, shaders/common/frame.glsl)
//! from the scene, its lights, the camera and the settings.
use crate::domain::{GatherWeights, Settings, SplatCoverage, SplitMethod, Technique, VplDiscArea};
use crate::gpu_types::{
    FrameUniforms, ESTIMATOR_EXHAUSTIVE, ESTIMATOR_GATHER, RECEIVERS_GBUFFER, RECEIVERS_IN_PLACE, RECEIVERS_SPLIT,
};
use crate::lights::{FrameLights, TRACE_EVERY_LIGHT_MAX};
use crate::scene::{Camera, Scene};
use crate::view;

fn mat(m: glam::Mat4) -> [[f32; 4]; 4] {
    m.to_cols_array_2d()
}

/// The uniforms of a frame: camera, the lights' layers and flux unit, parameters.
pub fn frame_uniforms(scene: &Scene, lights: &FrameLights, camera: &Camera, s: &Settings) -> FrameUniforms {
    let bounds = &scene.bounds;
    let (map_w, map_h) = s.light_map_size();
    let diagonal = bounds.diagonal();
    let min_distance = s.vpl_min_distance * diagonal;
    FrameUniforms {
        view_proj: mat(view::camera_view_proj(camera, s.width as f32 / s.height as f32, bounds)),
        camera_position: camera.eye.to_array(),
        exposure: s.exposure,
        output_size: [s.width, s.height],
        indirect_size: [s.indirect_width, s.indirect_height],
        light_map_size: [map_w, map_h],
        light_layers: lights.layer_count(),
        light_count: lights.lights.len() as u32,
        shadow_normal_offset: s.shadow_normal_offset,
        direct_min_distance: s.direct_min_distance * diagonal,
        scene_diagonal: diagonal,
        rsm_flux_unit: lights.flux_unit,
        vpl_disc_scale: s.vpl_disc_scale,
        vpl_min_distance2: min_distance * min_distance,
        vpl_count: s.vpls,
        // Counting the lights the trace lights by: not the emitters' patches.
        trace_every_light: (lights.lights.iter().filter(|l| l.kind != crate::gpu_types::LIGHT_PATCH).count()
            <= TRACE_EVERY_LIGHT_MAX) as u32,
        gather_paper_weights: (s.gather_weights == GatherWeights::Paper) as u32,
        upsample_estimator: if s.technique == Technique::Exhaustive { ESTIMATOR_EXHAUSTIVE } else { ESTIMATOR_GATHER },
        same_surface_normal_cos: s.upsample_normal_cos,
        same_surface_plane_tolerance: s.upsample_plane_tolerance,
        splat_threshold: s.splat_threshold,
        scene_area: scene.surface_area() as f32,
        vpl_texel_disc: (s.vpl_disc_area == VplDiscArea::Texel) as u32,
        splat_whole_buffer: (s.splat_coverage == SplatCoverage::Screen) as u32,
        lighting_receivers: match (s.interleaved(), s.split) {
            (false, _) => RECEIVERS_GBUFFER,
            (true, SplitMethod::InPlace) => RECEIVERS_IN_PLACE,
            (true, _) => RECEIVERS_SPLIT,
        },
        edge_normal_cos: s.edge_normal_cos,
        interleave_pattern: [s.pattern.0, s.pattern.1],
        ism_size: s.ism_size,
        ism_map_texels: crate::passes::ism::map_texels(s.ism_size),
        ism_bias: s.ism_bias * diagonal,
        emission_unit: scene.emission_unit(),
    }
}

//! The frame's uniform block (`FrameUniforms`, shaders/common/frame.glsl)
//! from the scene, light, camera and settings.
use crate::domain::{GatherWeights, Settings, SplatCoverage, SplitMethod, Technique, VplDiscArea};
use crate::gpu_types::{
    FrameUniforms, ESTIMATOR_EXHAUSTIVE, ESTIMATOR_GATHER, LIGHT_DIRECTIONAL, LIGHT_POINT, LIGHT_SPOT, RECEIVERS_GBUFFER,
    RECEIVERS_IN_PLACE, RECEIVERS_SPLIT,
};
use crate::scene::{Camera, Light, Scene};
use crate::view;

fn mat(m: glam::Mat4) -> [[f32; 4]; 4] {
    m.to_cols_array_2d()
}

/// The uniforms of a frame: camera, light and its frustum, parameters.
pub fn frame_uniforms(scene: &Scene, light: &Light, camera: &Camera, s: &Settings) -> FrameUniforms {
    let bounds = &scene.bounds;
    let (map_w, map_h) = s.light_map_size();
    let frustum = view::light_frustum(light, bounds, map_w, map_h);
    let mut light_view_proj = [[[0.0; 4]; 4]; 6];
    for (dst, m) in light_view_proj.iter_mut().zip(&frustum.view_proj) {
        *dst = mat(*m);
    }
    // Position, type, direction, cos(outer cone), colour, cos(inner cone).
    let (light_position, light_type, light_direction, light_cos_outer, light_color, light_cos_inner) = match *light {
        Light::Directional { direction, irradiance } => (glam::Vec3::ZERO, LIGHT_DIRECTIONAL, direction, -1.0, irradiance, 1.0),
        Light::Spot { position, direction, intensity, inner_cone, outer_cone } => {
            (position, LIGHT_SPOT, direction.normalize(), outer_cone.cos(), intensity, inner_cone.min(outer_cone).cos())
        }
        Light::Point { position, intensity } => (position, LIGHT_POINT, glam::Vec3::NEG_Y, -1.0, intensity, 1.0),
    };
    let diagonal = bounds.diagonal();
    let strength = light_color.max_element();
    let layers = frustum.view_proj.len() as u32;
    let min_distance = s.vpl_min_distance * diagonal;
    FrameUniforms {
        view_proj: mat(view::camera_view_proj(camera, s.width as f32 / s.height as f32, bounds)),
        light_view_proj,
        camera_position: camera.eye.to_array(),
        exposure: s.exposure,
        light_position: light_position.to_array(),
        light_type,
        light_direction: light_direction.to_array(),
        light_cos_outer,
        light_color: light_color.to_array(),
        light_cos_inner,
        output_size: [s.width, s.height],
        indirect_size: [s.indirect_width, s.indirect_height],
        light_map_size: [map_w, map_h],
        light_layers: layers,
        light_texel_size: frustum.texel_size,
        shadow_normal_offset: s.shadow_normal_offset,
        direct_min_distance: s.direct_min_distance * diagonal,
        scene_diagonal: diagonal,
        rsm_texel_measure: frustum.texel_measure,
        rsm_flux_unit: strength * frustum.texel_measure,
        vpl_disc_scale: s.vpl_disc_scale,
        vpl_min_distance2: min_distance * min_distance,
        vpl_count: s.vpls,
        gather_radius: s.gather_radius(layers),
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
        interleave_pattern: [s.pattern.0, s.pattern.1],
        edge_normal_cos: s.edge_normal_cos,
        ism_size: s.ism_size,
        ism_map_texels: crate::passes::ism::map_texels(s.ism_size),
        ism_bias: s.ism_bias * diagonal,
    }
}

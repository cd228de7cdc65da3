//! The frame's uniform block (`FrameUniforms`, shaders/common/frame.glsl)
//! from the scene, light, camera and settings.
use crate::domain::{GatherWeights, Settings, SplatCoverage, Technique, VplDiscArea};
use crate::gpu_types::{FrameUniforms, ESTIMATOR_EXHAUSTIVE, ESTIMATOR_GATHER, LIGHT_DIRECTIONAL, LIGHT_POINT, LIGHT_SPOT};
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
    let (position, direction, color) = match *light {
        Light::Directional { direction, irradiance } => {
            ([0.0, 0.0, 0.0, LIGHT_DIRECTIONAL], direction.extend(-1.0).to_array(), irradiance.extend(1.0).to_array())
        }
        Light::Spot { position, direction, intensity, inner_cone, outer_cone } => (
            position.extend(LIGHT_SPOT).to_array(),
            direction.normalize().extend(outer_cone.cos()).to_array(),
            intensity.extend(inner_cone.min(outer_cone).cos()).to_array(),
        ),
        Light::Point { position, intensity } => {
            (position.extend(LIGHT_POINT).to_array(), [0.0, -1.0, 0.0, -1.0], intensity.extend(1.0).to_array())
        }
    };
    let diagonal = bounds.diagonal();
    let strength = color[0].max(color[1]).max(color[2]);
    let estimator = if s.technique == Technique::Exhaustive { ESTIMATOR_EXHAUSTIVE } else { ESTIMATOR_GATHER };
    let weights = if s.gather_weights == GatherWeights::Paper { 1.0 } else { 0.0 };
    let min_distance = s.vpl_min_distance * diagonal;
    FrameUniforms {
        view_proj: mat(view::camera_view_proj(camera, s.width as f32 / s.height as f32, bounds)),
        light_view_proj,
        camera_position: camera.eye.extend(1.0).to_array(),
        light_position: position,
        light_direction: direction,
        light_color: color,
        shadow: [s.shadow_normal_offset, frustum.texel_size, s.direct_min_distance * diagonal, frustum.view_proj.len() as f32],
        params: [s.exposure, diagonal, 0.0, 0.0],
        sizes: [s.width, s.height, map_w, map_h],
        rsm: [frustum.texel_measure, strength * frustum.texel_measure, s.vpl_disc_scale, min_distance * min_distance],
        gather: [s.vpls as f32, s.gather_radius(frustum.view_proj.len() as u32), weights, estimator],
        upsample: [s.upsample_normal_cos, s.upsample_plane_tolerance, 0.0, 0.0],
        indirect_sizes: [s.indirect_width, s.indirect_height, s.rsm_width, s.rsm_height],
        splat: [
            s.splat_threshold,
            scene.surface_area() as f32,
            (s.vpl_disc_area == VplDiscArea::Texel) as u32 as f32,
            (s.splat_coverage == SplatCoverage::Screen) as u32 as f32,
        ],
        interleave: [s.pattern.0, s.pattern.1, s.interleaved() as u32, 0],
    }
}

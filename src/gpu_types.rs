//! Structs shared between Rust and GLSL, `#[repr(C)]` with std140-compatible
//! layouts (vec4-sized members only, so no implicit padding). The test in
//! tests/gpu_layout.rs checks each against the SPIR-V member offsets.
//! `bytemuck::Pod` proves there is no padding to leak into push constants
//! or buffers.

/// `FrameUniforms` of shaders/common/frame.glsl: one field per quantity,
/// scalars packed four to a 16-byte row (std140 puts a float after a vec3
/// in the vec3's row, and a uvec2 on 8 bytes), so there is no padding.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FrameUniforms {
    pub view_proj: [[f32; 4]; 4],
    pub camera_position: [f32; 3],
    /// Multiplier on outgoing radiance before the tone map.
    pub exposure: f32,
    pub output_size: [u32; 2],
    pub indirect_size: [u32; 2],
    /// The shadow map's (direct) or the RSM's size.
    pub light_map_size: [u32; 2],
    /// The layers of every light's maps together (`GpuLightLayer`s): each
    /// light's one, or six cube faces for point lights and wide spots.
    pub light_layers: u32,
    /// The lights (`GpuLight`s).
    pub light_count: u32,
    /// Shadow lookup offset along the normal, in light-map texels.
    pub shadow_normal_offset: f32,
    /// Nearest light distance the direct term's 1/d² sees (m).
    pub direct_min_distance: f32,
    pub scene_diagonal: f32,
    /// Φ_unit in W: the RSM's flux image holds Φ/Φ_unit, one unit for every
    /// light's layers (`lights::flux_unit`).
    pub rsm_flux_unit: f32,
    /// k of the regularised VPL kernel (shaders/common/vpl.glsl).
    pub vpl_disc_scale: f32,
    /// The kernel's d² clamp (m²).
    pub vpl_min_distance2: f32,
    /// N: the gather's samples per pixel, or SII's VPLs.
    pub vpl_count: u32,
    /// The ground truth: 1 to cast a shadow ray to every light from each
    /// surface a bounce ray meets, 0 to one light chosen by power
    /// (`lights::TRACE_EVERY_LIGHT_MAX`).
    pub trace_every_light: u32,
    /// 1: the paper's ξ1² weights; 0: consistent.
    pub gather_paper_weights: u32,
    /// `ESTIMATOR_*`: what the upsample recomputes a pixel with.
    pub upsample_estimator: u32,
    /// Same-surface test of the upsample and the discontinuity pass: least
    /// cosine between two normals.
    pub same_surface_normal_cos: f32,
    /// … and largest distance from the other's tangent plane, as a fraction
    /// of the camera distance.
    pub same_surface_plane_tolerance: f32,
    /// t: a bounded splat's cut (0: unbounded splats; shaders/common/sii.glsl).
    pub splat_threshold: f32,
    /// The scene's surface area (m²).
    pub scene_area: f32,
    /// 1: SII's VPL disc is its texel's patch; 0: the patches it stands for.
    pub vpl_texel_disc: u32,
    /// 1: every bounded splat covers the whole buffer (the same image).
    pub splat_whole_buffer: u32,
    /// Where the lighting reads its receivers: `RECEIVERS_*`.
    pub lighting_receivers: u32,
    /// The discontinuity pass's least cosine between neighbours' normals.
    pub edge_normal_cos: f32,
    pub interleave_pattern: [u32; 2],
    /// ISM: each VPL's map side (texels), the floats of one map with its
    /// pull-push pyramid ((4 size² − 1)/3), and the depth test's bias (m).
    pub ism_size: u32,
    pub ism_map_texels: u32,
    pub ism_bias: f32,
    /// gbuffer.emission's unit, W/(m²·sr): the largest channel of any
    /// material's emission (1 where none emits).
    pub emission_unit: f32,
}

/// `Light` of shaders/common/frame.glsl (std430, in the frame's `lights`
/// buffer): one punctual light, with the radiometric meaning of SPEC §3,
/// where its layers lie in the shadow map or RSM, and its shares of the
/// frame's work.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuLight {
    pub position: [f32; 3],
    /// `LIGHT_*`.
    pub kind: u32,
    /// The unit direction the light travels (spot, directional).
    pub direction: [f32; 3],
    /// cos of a spot's outer cone (-1 for other lights).
    pub cos_outer: f32,
    /// Irradiance E_L (directional) or intensity I (spot, point), W/m² or W/sr.
    pub color: [f32; 3],
    /// cos of a spot's inner cone (1 for other lights).
    pub cos_inner: f32,
    /// Its first layer among `FrameUniforms::light_layers`, and how many.
    pub first_layer: u32,
    pub layers: u32,
    /// World size of a light-map texel (directional), or per unit distance (spot, point).
    pub texel_size: f32,
    /// Area of an RSM texel: m² perpendicular to a directional light; on the
    /// plane at unit distance along the layer's axis for a spot or point
    /// light (a texel θ off the axis subtends measure·cos³θ sr).
    pub texel_measure: f32,
    /// Its RSM flux's unit over the frame's: max(colour)·texel_measure / Φ_unit.
    pub flux_scale: f32,
    /// SII's importance multiplier on its texels' flux (1 under the flux
    /// budget, where the VPLs follow the flux of every RSM together).
    pub importance_scale: f32,
    /// The gather's weight multiplier N / n_i (n_i its samples of the N).
    pub gather_scale: f32,
    /// The ground truth: the probability of choosing it (its share of the
    /// lights' power) and the sum of those of the lights up to it.
    pub select_probability: f32,
    pub select_cdf: f32,
    /// The gather's radius: RSM texels (one layer) or radians of the cap (cube).
    pub gather_radius: f32,
    pub _pad: [u32; 2],
    /// A sun's rectangle, upstream of the scene and perpendicular to its
    /// light: a corner and its two edges (xyz; w unused).
    pub sun_origin: [f32; 4],
    pub sun_edge_u: [f32; 4],
    pub sun_edge_v: [f32; 4],
}

/// `LightLayer` of shaders/common/frame.glsl (std430, in the frame's
/// `light_layers` buffer): one layer of the shadow map or RSM.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuLightLayer {
    pub view_proj: [[f32; 4]; 4],
    /// The unit view axis (a cube face's, or the light's direction).
    pub axis: [f32; 3],
    /// The light it belongs to.
    pub light: u32,
}

/// `MaterialPush` of shaders/gbuffer.frag.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct MaterialPush {
    pub base_color: [f32; 4],
    /// rgb: the emission over `FrameUniforms::emission_unit`; w: the sides
    /// that emit (0, 1 the front, 2).
    pub emissive: [f32; 4],
    /// `Material::shader_alpha_cutoff`.
    pub alpha_cutoff: f32,
    pub _pad: [u32; 3],
}

/// `ShadowPush` of shaders/shadow.vert.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ShadowPush {
    pub layer: u32,
}

/// `RsmPush` of shaders/rsm.vert and shaders/rsm.frag.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct RsmPush {
    pub base_color: [f32; 4],
    pub layer: u32,
    /// `Material::shader_alpha_cutoff`.
    pub alpha_cutoff: f32,
    pub _pad: [u32; 2],
}

/// `IsmPush` of shaders/ism.comp.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct IsmPush {
    /// Points in the scene's set.
    pub points: u32,
    /// Points each VPL's map is rendered from.
    pub points_per_vpl: u32,
    /// The first VPL of the dispatch (a frame's maps are split into dispatches).
    pub first_vpl: u32,
    pub _pad: u32,
}

/// `ExhaustivePush` of shaders/exhaustive.comp: the RSM rows one dispatch
/// sums, and whether it adds to what earlier dispatches wrote.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ExhaustivePush {
    pub layer: u32,
    pub row_begin: u32,
    pub row_end: u32,
    pub accumulate: u32,
}

/// `UpsamplePush` of shaders/common/upsample.glsl: the frame slot whose
/// counter of recomputed pixels it increments, and the dispatch's band of
/// RSM rows (the exhaustive recomputation is split like the exhaustive pass).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct UpsamplePush {
    pub slot: u32,
    pub layer: u32,
    pub row_begin: u32,
    pub row_end: u32,
    pub band: u32,
    pub _pad: [u32; 3],
}

/// `TracePush` of shaders/trace.comp: the samples already accumulated, the
/// dispatch's samples per pixel and band of rows, and the seed.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct TracePush {
    pub sample_base: u32,
    pub samples: u32,
    pub row_begin: u32,
    pub row_end: u32,
    pub seed: u32,
    /// Emissive triangles in `trace.emitters` (0: none).
    pub emitters: u32,
    pub _pad: [u32; 2],
}

/// `HierarchyPush` of shaders/vpl_hierarchy.comp: the RSM atlas (width,
/// height × layers), one layer's height, and the level one dispatch builds.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct HierarchyPush {
    pub atlas: [u32; 2],
    pub layer_height: u32,
    pub level: u32,
}

/// `SelectPush` of shaders/vpl_select.comp.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct SelectPush {
    pub atlas: [u32; 2],
    pub count: u32,
    /// Index of the hierarchy's root level.
    pub top: u32,
    /// 0: grid, 1: importance.
    pub importance: u32,
    /// 1: R16G16_SFLOAT positions, 0: R32G32_SFLOAT.
    pub half_positions: u32,
    pub _pad: [u32; 2],
}

/// `SubsetPush` of shaders/common/subset.glsl: the VPL slots a lighting
/// draw uses and the scale of their weights, and the draw's tile: where
/// it starts in the lighting's target (x, y) and the residue (i, j) its
/// pixels hold (zero when not interleaved).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct SubsetPush {
    pub first: u32,
    pub count: u32,
    pub scale: f32,
    pub _pad: u32,
    pub tile: [u32; 4],
}

/// `BlurPush` of shaders/blur.comp: the axis (one pixel along it), the
/// radius in pixels, the Gaussian's σ, or the box's tent and the pattern's
/// size it is built for, and whether the source is the lit sub-buffers
/// (read where each pixel lies in them).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct BlurPush {
    pub step: [i32; 2],
    pub radius: i32,
    pub sigma: f32,
    pub box_weights: u32,
    pub box_size: u32,
    pub source_split: u32,
    pub _pad: u32,
}

/// Indirect estimators, as `FrameUniforms::gather[3]` names them to shaders.
pub const ESTIMATOR_GATHER: u32 = 0;
pub const ESTIMATOR_EXHAUSTIVE: u32 = 1;

/// Where the lighting reads its receivers (`FrameUniforms::lighting_receivers`,
/// shaders/common/vpl.glsl's `receiver_pixel`): the G-buffer under each
/// indirect pixel (not interleaved), the split G-buffer, or the G-buffer at
/// each sub-buffer pixel's place (interleaved without a split pass).
pub const RECEIVERS_GBUFFER: u32 = 0;
pub const RECEIVERS_SPLIT: u32 = 1;
pub const RECEIVERS_IN_PLACE: u32 = 2;

pub const LIGHT_DIRECTIONAL: u32 = 0;
pub const LIGHT_SPOT: u32 = 1;
pub const LIGHT_POINT: u32 = 2;
/// A point of an emissive surface (`scene::Light::Patch`): a cosine lobe.
pub const LIGHT_PATCH: u32 = 3;

/// `DisplayPush` of shaders/display.frag: how the viewer shows one buffer.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct DisplayPush {
    /// xyz: the scene bounds' minimum (positions map to [0,1]³ over the bounds).
    pub bounds_min: [f32; 4],
    /// xyz: the bounds' maximum.
    pub bounds_max: [f32; 4],
    /// x: mode (`DISPLAY_*`), y: which binding (0 2D, 1 array, 2 unsigned),
    /// z: layer of an array, w: 0.
    pub mode: [u32; 4],
    /// x: scale (irradiance: the exposure over π), yzw: 0.
    pub scale: [f32; 4],
    /// The overlay: xy the box its text covers (px from the top left), z 1
    /// to show it; w 1 to encode sRGB in the shader (a UNORM target).
    pub overlay: [u32; 4],
}

/// Display modes of shaders/display.frag.
pub const DISPLAY_COLOR: u32 = 0;
pub const DISPLAY_POSITION: u32 = 1;
pub const DISPLAY_NORMAL: u32 = 2;
pub const DISPLAY_IRRADIANCE: u32 = 3;
pub const DISPLAY_EDGES: u32 = 4;
pub const DISPLAY_FLUX: u32 = 5;

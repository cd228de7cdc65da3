//! Structs shared between Rust and GLSL, `#[repr(C)]` with std140-compatible
//! layouts (vec4-sized members only, so no implicit padding). The test in
//! tests/gpu_layout.rs checks each against the SPIR-V member offsets.
//! `bytemuck::Pod` proves there is no padding to leak into push constants
//! or buffers.

/// `FrameUniforms` of shaders/common/frame.glsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FrameUniforms {
    pub view_proj: [[f32; 4]; 4],
    pub light_view_proj: [[[f32; 4]; 4]; 6],
    pub camera_position: [f32; 4],
    pub light_position: [f32; 4],
    pub light_direction: [f32; 4],
    pub light_color: [f32; 4],
    pub shadow: [f32; 4],
    pub params: [f32; 4],
    pub sizes: [u32; 4],
    pub rsm: [f32; 4],
    pub gather: [f32; 4],
    pub upsample: [f32; 4],
    pub indirect_sizes: [u32; 4],
    pub splat: [f32; 4],
    pub interleave: [u32; 4],
}

/// `MaterialPush` of shaders/gbuffer.frag.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct MaterialPush {
    pub base_color: [f32; 4],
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
    pub _pad: [u32; 3],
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
/// draw uses and the scale of their weights.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct SubsetPush {
    pub first: u32,
    pub count: u32,
    pub scale: f32,
    pub _pad: u32,
}

/// `BlurPush` of shaders/blur.comp: the axis (one pixel along it), the
/// radius in pixels and the Gaussian's σ.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct BlurPush {
    pub step: [i32; 2],
    pub radius: i32,
    pub sigma: f32,
}

/// Indirect estimators, as `FrameUniforms::gather[3]` names them to shaders.
pub const ESTIMATOR_GATHER: f32 = 0.0;
pub const ESTIMATOR_EXHAUSTIVE: f32 = 1.0;

pub const LIGHT_DIRECTIONAL: f32 = 0.0;
pub const LIGHT_SPOT: f32 = 1.0;
pub const LIGHT_POINT: f32 = 2.0;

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

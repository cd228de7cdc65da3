//! The formats of the images between passes, below both the passes that
//! write them and the renderer that wires them.
use ash::vk;

/// Formats of the images between passes (the smallest that keep the error
/// down: position needs float32 on large scenes; normals fit half floats;
/// irradiance is float32 because physical units overflow half floats (a sun
/// of 10⁵ lux, 65504 being the largest half); albedo is 8-bit like the
/// textures it comes from).
pub const POSITION_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
pub const NORMAL_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
pub const ALBEDO_FORMAT: vk::Format = vk::Format::R8G8B8A8_UNORM;
pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;
pub const IRRADIANCE_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
pub const FINAL_FORMAT: vk::Format = vk::Format::R8G8B8A8_SRGB;

/// Bytes per texel of the formats the renderer creates (readbacks, memory
/// accounting).
pub fn texel_bytes(format: vk::Format) -> u64 {
    match format {
        vk::Format::R32G32B32A32_SFLOAT => 16,
        vk::Format::R16G16B16A16_SFLOAT => 8,
        vk::Format::R8G8B8A8_UNORM | vk::Format::R8G8B8A8_SRGB | vk::Format::R16G16_SFLOAT | vk::Format::R16G16_UINT => 4,
        vk::Format::R8_UINT => 1,
        vk::Format::R32G32_SFLOAT => 8,
        f => unreachable!("no texel size for {f:?}"),
    }
}

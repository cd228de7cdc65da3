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
/// gbuffer.emission: radiance over the frame's emission unit (≤ 1 but for
/// a texture's texels: a half float's 11 bits are far below the tone map's).
pub const EMISSION_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;
pub const IRRADIANCE_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
pub const FINAL_FORMAT: vk::Format = vk::Format::R8G8B8A8_SRGB;

/// Bytes per texel of the formats the renderer creates (readbacks, memory
/// accounting).
pub fn texel_bytes(format: vk::Format) -> u64 {
    texel_bytes_of(format).unwrap_or_else(|| unreachable!("no texel size for {format:?}"))
}

/// `texel_bytes` of any format vplab creates images in, depth and
/// swapchain formats too (None for others).
pub fn texel_bytes_of(format: vk::Format) -> Option<u64> {
    use vk::Format as F;
    Some(match format {
        F::R32G32B32A32_SFLOAT => 16,
        F::R16G16B16A16_SFLOAT | F::R16G16B16A16_UNORM | F::R32G32_SFLOAT | F::D32_SFLOAT_S8_UINT => 8,
        F::R8G8B8A8_UNORM | F::R8G8B8A8_SRGB | F::B8G8R8A8_UNORM | F::B8G8R8A8_SRGB => 4,
        F::R16G16_SFLOAT | F::R16G16_UINT | F::D32_SFLOAT | F::D24_UNORM_S8_UINT => 4,
        F::R32G32B32_SFLOAT => 12,
        F::D16_UNORM => 2,
        F::R8_UINT | F::R8_UNORM => 1,
        _ => return None,
    })
}

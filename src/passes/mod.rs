//! One file per pass. Each pass owns its pipeline, render target and
//! descriptor sets, and records itself through `frame::Recorder::pass`.
pub mod blur;
pub mod composite;
pub mod compute;
pub mod direct;
pub mod display;
pub mod exhaustive;
pub mod fullscreen;
pub mod gather;
pub mod gbuffer;
pub mod ism;
pub mod merge;
pub mod rsm;
pub mod shadow;
pub mod splat;
pub mod split;
pub mod trace;
pub mod upsample;
pub mod visibility;
pub mod vpl_select;

use crate::domain::Precision;
use crate::vk::{self, Gpu, Image, ImageDesc, Owned};
use ash::vk as avk;
use std::sync::Arc;

/// An image passes render into and later passes sample (and copy back).
pub fn target_image(gpu: &Arc<Gpu>, name: &str, format: avk::Format, width: u32, height: u32) -> crate::Result<Image> {
    let usage = avk::ImageUsageFlags::COLOR_ATTACHMENT | avk::ImageUsageFlags::SAMPLED | avk::ImageUsageFlags::TRANSFER_SRC;
    Image::new(gpu, name, ImageDesc::new_2d(format, width, height, usage))
}

/// The Vulkan formats of a stored quantity at each precision.
impl Precision {
    pub fn rgba(self) -> avk::Format {
        match self {
            Precision::F16 => avk::Format::R16G16B16A16_SFLOAT,
            Precision::F32 => avk::Format::R32G32B32A32_SFLOAT,
        }
    }

    pub fn rg(self) -> avk::Format {
        match self {
            Precision::F16 => avk::Format::R16G16_SFLOAT,
            Precision::F32 => avk::Format::R32G32_SFLOAT,
        }
    }
}

/// Samplers shared by the passes.
pub struct Samplers {
    /// Exact texel reads of screen-sized buffers.
    pub nearest: Owned<avk::Sampler>,
    /// Depth comparison with bilinear PCF for shadow maps.
    pub shadow_compare: Owned<avk::Sampler>,
}

/// Bilinear comparisons where the depth format supports linear filtering
/// (Vulkan does not guarantee it for D32_SFLOAT), else nearest.
fn shadow_filter(gpu: &Gpu) -> avk::Filter {
    let props = unsafe { gpu.instance.get_physical_device_format_properties(gpu.physical_device, crate::formats::DEPTH_FORMAT) };
    if props.optimal_tiling_features.contains(avk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR) {
        avk::Filter::LINEAR
    } else {
        avk::Filter::NEAREST
    }
}

impl Samplers {
    pub fn new(gpu: &Arc<Gpu>) -> crate::Result<Samplers> {
        Ok(Samplers {
            nearest: vk::sampler(gpu, "sampler.nearest", avk::Filter::NEAREST, avk::SamplerAddressMode::CLAMP_TO_EDGE, false)?,
            shadow_compare: vk::sampler(
                gpu,
                "sampler.shadow_compare",
                shadow_filter(gpu),
                avk::SamplerAddressMode::CLAMP_TO_BORDER,
                true,
            )?,
        })
    }
}

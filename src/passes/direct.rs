//! `direct`: deferred direct irradiance with shadows (shaders/direct.frag),
//! into an RGBA16F target (relative precision 2⁻¹¹, far below the 1% the
//! analytic test allows).
use super::fullscreen::FullscreenPass;
use crate::vk::{Gpu, Image, SetLayout};
use crate::Result;
use ash::vk;
use std::sync::Arc;

pub fn new(
    gpu: &Arc<Gpu>,
    output: &Image,
    frame_layout: &SetLayout,
    position: &Image,
    normal: &Image,
    shadow_map: &Image,
    nearest: vk::Sampler,
    shadow_compare: vk::Sampler,
) -> Result<FullscreenPass> {
    FullscreenPass::new(
        gpu,
        "direct",
        "direct.frag",
        &[output],
        frame_layout,
        &[(position.view, nearest), (normal.view, nearest), (shadow_map.view, shadow_compare)],
    )
}

//! `direct`: deferred direct irradiance with shadows (shaders/direct.frag),
//! into a float32 target (`formats::IRRADIANCE_FORMAT`).
use super::fullscreen::FullscreenPass;
use super::Samplers;
use crate::vk::{Gpu, Image, SetLayout};
use crate::Result;
use std::sync::Arc;

/// `inputs`: G-buffer position, G-buffer normal, shadow map.
pub fn new(
    gpu: &Arc<Gpu>,
    frame_layout: &SetLayout,
    samplers: &Samplers,
    output: &Image,
    inputs: [&Image; 3],
) -> Result<FullscreenPass> {
    let [position, normal, shadow_map] = inputs;
    FullscreenPass::new(
        gpu,
        "direct",
        "direct.frag",
        &[output],
        frame_layout,
        &[
            (position.view, samplers.nearest.raw),
            (normal.view, samplers.nearest.raw),
            (shadow_map.view, samplers.shadow_compare.raw),
        ],
    )
}

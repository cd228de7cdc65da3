//! `composite`: radiance ρ(E_direct + E_indirect)/π, exposure and ACES tone
//! map into the sRGB final image (shaders/composite.frag).
use super::fullscreen::FullscreenPass;
use super::Samplers;
use crate::vk::{Gpu, Image, SetLayout};
use crate::Result;
use std::sync::Arc;

/// `inputs`: direct irradiance, indirect irradiance, G-buffer albedo, G-buffer normal, G-buffer emission.
pub fn new(
    gpu: &Arc<Gpu>,
    frame_layout: &SetLayout,
    samplers: &Samplers,
    output: &Image,
    inputs: [&Image; 5],
) -> Result<FullscreenPass> {
    let views: Vec<_> = inputs.iter().map(|i| (i.view, samplers.nearest.raw)).collect();
    FullscreenPass::new(gpu, "composite", "composite.frag", &[output], frame_layout, &views)
}

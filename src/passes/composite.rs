//! `composite`: radiance ρ(E_direct + E_indirect)/π, exposure and ACES tone
//! map into the sRGB final image (shaders/composite.frag).
use super::fullscreen::FullscreenPass;
use crate::vk::{Gpu, Image, SetLayout};
use crate::Result;
use ash::vk;
use std::sync::Arc;

pub fn new(
    gpu: &Arc<Gpu>,
    output: &Image,
    frame_layout: &SetLayout,
    direct: &Image,
    indirect: &Image,
    albedo: &Image,
    normal: &Image,
    nearest: vk::Sampler,
) -> Result<FullscreenPass> {
    FullscreenPass::new(
        gpu,
        "composite",
        "composite.frag",
        &[output],
        frame_layout,
        &[(direct.view, nearest), (indirect.view, nearest), (albedo.view, nearest), (normal.view, nearest)],
    )
}

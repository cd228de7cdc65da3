//! `split`: the G-buffer as the lighting reads it (each indirect pixel's
//! position and normal: the output pixel under its centre) rearranged
//! into the pattern's N·M sub-buffers (crate::interleave), which the
//! lighting then reads pixel for pixel.
//!
//! `--split remap` is Segovia et al.'s (and the thesis') two passes, each
//! a copy driven by a lookup texture of source texels (R16G16_UINT, exact
//! for any size a Vulkan image can have): `split.regions` splits each
//! region of about 32×32 pixels on its own (its reads stay local), and
//! `split.tiles` moves each region's tiles into place (block copies).
//! `--split direct` is one compute pass that computes every address from
//! the pattern (shaders/common/interleave.glsl): no lookup textures and no
//! intermediate images.
use super::compute::ComputePass;
use super::fullscreen::FullscreenPass;
use super::Samplers;
use crate::frame::{begin_label, end_label};
use crate::interleave::{Layout, SplitMethod};
use crate::vk::{one_shot, Access, Buffer, Gpu, Image, ImageDesc, Resource, SetLayout};
use crate::Result;
use ash::vk;
use std::sync::Arc;

/// Uploads a lookup table (per pixel, row 0 first, the texel to copy) as
/// an R16G16_UINT texture.
pub fn upload_lookup(gpu: &Arc<Gpu>, name: &str, width: u32, height: u32, table: &[[u16; 2]]) -> Result<Image> {
    let usage = vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST;
    let image = Image::new(gpu, name, ImageDesc::new_2d(vk::Format::R16G16_UINT, width, height, usage))?;
    let staging = Buffer::with_data(gpu, &format!("{name}.staging"), vk::BufferUsageFlags::TRANSFER_SRC, table)?;
    one_shot(gpu, &format!("{name}.upload"), |cb| {
        image.transition(cb, Access::TransferDst);
        image.copy_from(cb, &staging);
        image.transition(cb, Access::SampledFragment);
    })?;
    Ok(image)
}

/// Bytes of the images a pass owns (lookup tables and intermediates).
pub fn image_bytes(images: &[&Image]) -> u64 {
    images
        .iter()
        .map(|i| {
            let texel = match i.desc.format {
                vk::Format::R32G32B32A32_SFLOAT => 16,
                vk::Format::R16G16B16A16_SFLOAT => 8,
                _ => 4,
            };
            i.desc.width as u64 * i.desc.height as u64 * texel
        })
        .sum()
}

pub enum SplitPass {
    Direct(ComputePass),
    Remap(Box<SplitRemap>),
}

pub struct SplitRemap {
    /// Per regional pixel, the G-buffer texel; per split pixel, the regional one.
    lookups: [Image; 2],
    /// Position and normal in regional order.
    regional: [Image; 2],
    regions: FullscreenPass,
    tiles: FullscreenPass,
}

impl SplitPass {
    /// `gbuffer`: position and normal at output resolution; `output`: the
    /// split position and normal, at indirect resolution.
    pub fn new(
        gpu: &Arc<Gpu>,
        frame_layout: &SetLayout,
        samplers: &Samplers,
        method: SplitMethod,
        layout: &Layout,
        gbuffer: [&Image; 2],
        output: [&Image; 2],
    ) -> Result<SplitPass> {
        let s = samplers.nearest.raw;
        match method {
            SplitMethod::Direct => Ok(SplitPass::Direct(ComputePass::new(
                gpu,
                "split",
                "split.comp",
                frame_layout,
                &[
                    (0, Resource::Sampled(gbuffer[0].view, s)),
                    (1, Resource::Sampled(gbuffer[1].view, s)),
                    (2, Resource::StorageImage(output[0].view)),
                    (3, Resource::StorageImage(output[1].view)),
                ],
                0,
            )?)),
            SplitMethod::Remap => {
                let (w, h) = (layout.x.size, layout.y.size);
                let (full_w, full_h) = (gbuffer[0].desc.width, gbuffer[0].desc.height);
                // The output pixel under the centre of indirect pixel (x, y), as
                // frame.glsl's indirect_source_pixel.
                let source = |x: u32, y: u32| {
                    [
                        ((2 * x as u64 + 1) * full_w as u64 / (2 * w as u64)) as u32,
                        ((2 * y as u64 + 1) * full_h as u64 / (2 * h as u64)) as u32,
                    ]
                };
                let tables = layout.remap_tables(source);
                let lookups = [
                    upload_lookup(gpu, "split.lookup_regions", w, h, &tables.split_regions)?,
                    upload_lookup(gpu, "split.lookup_tiles", w, h, &tables.split_tiles)?,
                ];
                let regional = [
                    super::target_image(gpu, "split.regional_position", output[0].desc.format, w, h)?,
                    super::target_image(gpu, "split.regional_normal", output[1].desc.format, w, h)?,
                ];
                let inputs = |lookup: &Image, src: [&Image; 2]| [(lookup.view, s), (src[0].view, s), (src[1].view, s)];
                let regions = FullscreenPass::new(
                    gpu,
                    "split.regions",
                    "remap_gbuffer.frag",
                    &[&regional[0], &regional[1]],
                    frame_layout,
                    &inputs(&lookups[0], gbuffer),
                )?;
                let tiles = FullscreenPass::new(
                    gpu,
                    "split.tiles",
                    "remap_gbuffer.frag",
                    &output,
                    frame_layout,
                    &inputs(&lookups[1], [&regional[0], &regional[1]]),
                )?;
                Ok(SplitPass::Remap(Box::new(SplitRemap { lookups, regional, regions, tiles })))
            }
        }
    }

    pub fn is_compute(&self) -> bool {
        matches!(self, SplitPass::Direct(_))
    }

    /// The accesses the stage opens with (the remap's second pass
    /// transitions its own).
    pub fn accesses<'a>(&'a self, gbuffer: [&'a Image; 2], output: [&'a Image; 2]) -> Vec<(&'a Image, Access)> {
        match self {
            SplitPass::Direct(_) => vec![
                (gbuffer[0], Access::SampledCompute),
                (gbuffer[1], Access::SampledCompute),
                (output[0], Access::StorageCompute),
                (output[1], Access::StorageCompute),
            ],
            SplitPass::Remap(r) => vec![
                (gbuffer[0], Access::SampledFragment),
                (gbuffer[1], Access::SampledFragment),
                (&r.lookups[0], Access::SampledFragment),
                (&r.regional[0], Access::ColorAttachment),
                (&r.regional[1], Access::ColorAttachment),
            ],
        }
    }

    pub fn record(&self, gpu: &Gpu, cb: vk::CommandBuffer, frame_set: vk::DescriptorSet, output: [&Image; 2]) {
        match self {
            SplitPass::Direct(pass) => {
                pass.bind(gpu, cb, frame_set);
                pass.dispatch_2d(gpu, cb, output[0].desc.width, output[0].desc.height);
            }
            SplitPass::Remap(r) => {
                let SplitRemap { lookups, regional, regions, tiles } = &**r;
                begin_label(gpu, cb, "split.regions");
                regions.record(gpu, cb, frame_set);
                end_label(gpu, cb);
                begin_label(gpu, cb, "split.tiles");
                for (image, access) in [
                    (&regional[0], Access::SampledFragment),
                    (&regional[1], Access::SampledFragment),
                    (&lookups[1], Access::SampledFragment),
                    (output[0], Access::ColorAttachment),
                    (output[1], Access::ColorAttachment),
                ] {
                    image.transition(cb, access);
                }
                tiles.record(gpu, cb, frame_set);
                end_label(gpu, cb);
            }
        }
    }

    /// Bytes of the lookup tables, and of the intermediate images.
    pub fn memory(&self) -> (u64, u64) {
        match self {
            SplitPass::Direct(_) => (0, 0),
            SplitPass::Remap(r) => (image_bytes(&[&r.lookups[0], &r.lookups[1]]), image_bytes(&[&r.regional[0], &r.regional[1]])),
        }
    }
}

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
//! intermediate images. `merge` (merge.rs) is the same kind of pass.
use super::compute::ComputePass;
use super::fullscreen::FullscreenPass;
use super::Samplers;
use crate::domain::SplitMethod;
use crate::frame::{begin_label, end_label};
use crate::interleave::Layout;
use crate::vk::{Access, Gpu, Image, ImageDesc, Resource, SetLayout, StageKind};
use crate::Result;
use ash::vk;
use std::sync::Arc;

/// Uploads a lookup table (per pixel, row 0 first, the texel to copy) as
/// an R16G16_UINT texture.
pub fn upload_lookup(gpu: &Arc<Gpu>, name: &str, width: u32, height: u32, table: &[[u16; 2]]) -> Result<Image> {
    let desc = ImageDesc::new_2d(vk::Format::R16G16_UINT, width, height, vk::ImageUsageFlags::empty());
    Image::sampled_from(gpu, name, desc, table)
}

/// Bytes of the images a pass owns (lookup tables and intermediates).
fn image_bytes(images: &[Image]) -> u64 {
    images.iter().map(|i| i.desc.width as u64 * i.desc.height as u64 * crate::formats::texel_bytes(i.desc.format)).sum()
}

/// A pass that moves pixels from its sources to its outputs (all of one
/// size): `split` and `merge`.
pub enum Rearrange {
    /// One compute dispatch that computes the addresses.
    Direct(ComputePass),
    /// Two copies driven by lookup textures.
    Remap(Box<Remap>),
}

/// The remap: `first` copies the sources into `regional` at the texels
/// `lookups[0]` names; `second` copies `regional` into the outputs at the
/// texels `lookups[1]` names.
pub struct Remap {
    lookups: [Image; 2],
    regional: Vec<Image>,
    first: FullscreenPass,
    second: FullscreenPass,
    labels: [&'static str; 2],
}

impl Remap {
    /// `tables`: the two passes' names (also their labels) and lookup
    /// tables; `regional`: the intermediate images' names, one per source;
    /// `fragments`: each pass's shader (lookup at binding 0, the sources after it).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        gpu: &Arc<Gpu>,
        frame_layout: &SetLayout,
        samplers: &Samplers,
        fragments: [&str; 2],
        tables: [(&'static str, &[[u16; 2]]); 2],
        regional: &[&str],
        sources: &[&Image],
        outputs: &[&Image],
    ) -> Result<Remap> {
        let (w, h) = (outputs[0].desc.width, outputs[0].desc.height);
        let s = samplers.nearest.raw;
        let lookups = [
            upload_lookup(gpu, &format!("{}.lookup", tables[0].0), w, h, tables[0].1)?,
            upload_lookup(gpu, &format!("{}.lookup", tables[1].0), w, h, tables[1].1)?,
        ];
        let regional = regional
            .iter()
            .zip(outputs)
            .map(|(name, out)| super::target_image(gpu, name, out.desc.format, w, h))
            .collect::<Result<Vec<_>>>()?;
        let inputs = |lookup: &Image, src: &[&Image]| {
            std::iter::once((lookup.view, s)).chain(src.iter().map(|i| (i.view, s))).collect::<Vec<_>>()
        };
        let regional_refs: Vec<&Image> = regional.iter().collect();
        let first =
            FullscreenPass::new(gpu, tables[0].0, fragments[0], &regional_refs, frame_layout, &inputs(&lookups[0], sources))?;
        let second =
            FullscreenPass::new(gpu, tables[1].0, fragments[1], outputs, frame_layout, &inputs(&lookups[1], &regional_refs))?;
        Ok(Remap { lookups, regional, first, second, labels: [tables[0].0, tables[1].0] })
    }
}

impl Rearrange {
    /// The direct implementation: `shader` reads `sources` at bindings
    /// 0, 1, … and writes the storage images `outputs` at the next ones.
    pub fn direct(
        gpu: &Arc<Gpu>,
        frame_layout: &SetLayout,
        samplers: &Samplers,
        name: &str,
        shader: &str,
        sources: &[&Image],
        outputs: &[&Image],
    ) -> Result<Rearrange> {
        let s = samplers.nearest.raw;
        let resources: Vec<(u32, Resource)> = sources
            .iter()
            .map(|i| Resource::Sampled(i.view, s))
            .chain(outputs.iter().map(|i| Resource::StorageImage(i.view)))
            .enumerate()
            .map(|(b, r)| (b as u32, r))
            .collect();
        Ok(Rearrange::Direct(ComputePass::new(gpu, name, shader, frame_layout, &resources, 0)?))
    }

    /// A compute stage (direct) or a graphics one (remap).
    pub fn kind(&self) -> StageKind {
        match self {
            Rearrange::Direct(_) => StageKind::Compute,
            Rearrange::Remap(_) => StageKind::Graphics,
        }
    }

    /// The accesses the stage opens with (the remap's second pass
    /// transitions its own).
    pub fn accesses<'a>(&'a self, sources: &[&'a Image], outputs: &[&'a Image]) -> Vec<(&'a Image, Access)> {
        match self {
            Rearrange::Direct(_) => sources
                .iter()
                .map(|&i| (i, Access::SampledCompute))
                .chain(outputs.iter().map(|&i| (i, Access::StorageCompute)))
                .collect(),
            Rearrange::Remap(r) => sources
                .iter()
                .copied()
                .chain([&r.lookups[0]])
                .map(|i| (i, Access::SampledFragment))
                .chain(r.regional.iter().map(|i| (i, Access::ColorAttachment)))
                .collect(),
        }
    }

    pub fn record(&self, gpu: &Gpu, cb: vk::CommandBuffer, frame_set: vk::DescriptorSet, outputs: &[&Image]) {
        match self {
            Rearrange::Direct(pass) => {
                pass.bind(gpu, cb, frame_set);
                pass.dispatch_2d(gpu, cb, outputs[0].desc.width, outputs[0].desc.height);
            }
            Rearrange::Remap(r) => {
                begin_label(gpu, cb, r.labels[0]);
                r.first.record(gpu, cb, frame_set);
                end_label(gpu, cb);
                begin_label(gpu, cb, r.labels[1]);
                for image in r.regional.iter().chain([&r.lookups[1]]) {
                    image.transition(cb, Access::SampledFragment);
                }
                for image in outputs {
                    image.transition(cb, Access::ColorAttachment);
                }
                r.second.record(gpu, cb, frame_set);
                end_label(gpu, cb);
            }
        }
    }

    /// Bytes of the lookup tables, and of the intermediate images.
    pub fn memory(&self) -> (u64, u64) {
        match self {
            Rearrange::Direct(_) => (0, 0),
            Rearrange::Remap(r) => (image_bytes(&r.lookups), image_bytes(&r.regional)),
        }
    }
}

/// The split of `gbuffer` (position and normal at output resolution) into
/// `output` (the split position and normal, at indirect resolution).
pub fn split(
    gpu: &Arc<Gpu>,
    frame_layout: &SetLayout,
    samplers: &Samplers,
    method: SplitMethod,
    layout: &Layout,
    gbuffer: [&Image; 2],
    output: [&Image; 2],
) -> Result<Rearrange> {
    match method {
        // (In place, the renderer splits nothing; asked, it gets the direct pass.)
        SplitMethod::Direct | SplitMethod::InPlace => {
            Rearrange::direct(gpu, frame_layout, samplers, "split", "split.comp", &gbuffer, &output)
        }
        SplitMethod::Remap => {
            // The first pass maps each indirect pixel to the G-buffer pixel
            // under its centre itself (split_regions.frag).
            let tables = layout.remap_tables();
            let remap = Remap::new(
                gpu,
                frame_layout,
                samplers,
                ["split_regions.frag", "remap_gbuffer.frag"],
                [("split.regions", &tables.split_regions), ("split.tiles", &tables.split_tiles)],
                &["split.regional_position", "split.regional_normal"],
                &gbuffer,
                &output,
            )?;
            Ok(Rearrange::Remap(Box::new(remap)))
        }
    }
}

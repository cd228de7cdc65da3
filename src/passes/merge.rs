//! `merge`: the lit sub-buffers back in pixel order (the split's inverse),
//! so that each NxM block holds one estimate of every subset. `remap`
//! reverses the split's two passes (`merge.tiles`: tiles back into their
//! regions; `merge.regions`: each region back in pixel order), each a copy
//! driven by a lookup texture; `direct` is one compute pass.
use super::compute::ComputePass;
use super::fullscreen::FullscreenPass;
use super::split::{image_bytes, upload_lookup};
use super::Samplers;
use crate::frame::{begin_label, end_label};
use crate::interleave::{Layout, SplitMethod};
use crate::vk::{Access, Gpu, Image, Resource, SetLayout};
use crate::Result;
use ash::vk;
use std::sync::Arc;

pub enum MergePass {
    Direct(ComputePass),
    Remap(Box<MergeRemap>),
}

pub struct MergeRemap {
    lookups: [Image; 2],
    regional: Image,
    tiles: FullscreenPass,
    regions: FullscreenPass,
}

impl MergePass {
    pub fn new(
        gpu: &Arc<Gpu>,
        frame_layout: &SetLayout,
        samplers: &Samplers,
        method: SplitMethod,
        layout: &Layout,
        lit: &Image,
        merged: &Image,
    ) -> Result<MergePass> {
        let s = samplers.nearest.raw;
        match method {
            SplitMethod::Direct => Ok(MergePass::Direct(ComputePass::new(
                gpu,
                "merge",
                "merge.comp",
                frame_layout,
                &[(0, Resource::Sampled(lit.view, s)), (1, Resource::StorageImage(merged.view))],
                0,
            )?)),
            SplitMethod::Remap => {
                let (w, h) = (layout.x.size, layout.y.size);
                let tables = layout.remap_tables(|x, y| [x, y]);
                let lookups = [
                    upload_lookup(gpu, "merge.lookup_tiles", w, h, &tables.merge_tiles)?,
                    upload_lookup(gpu, "merge.lookup_regions", w, h, &tables.merge_regions)?,
                ];
                let regional = super::target_image(gpu, "merge.regional", lit.desc.format, w, h)?;
                let tiles = FullscreenPass::new(
                    gpu,
                    "merge.tiles",
                    "remap.frag",
                    &[&regional],
                    frame_layout,
                    &[(lookups[0].view, s), (lit.view, s)],
                )?;
                let regions = FullscreenPass::new(
                    gpu,
                    "merge.regions",
                    "remap.frag",
                    &[merged],
                    frame_layout,
                    &[(lookups[1].view, s), (regional.view, s)],
                )?;
                Ok(MergePass::Remap(Box::new(MergeRemap { lookups, regional, tiles, regions })))
            }
        }
    }

    pub fn is_compute(&self) -> bool {
        matches!(self, MergePass::Direct(_))
    }

    pub fn accesses<'a>(&'a self, lit: &'a Image, merged: &'a Image) -> Vec<(&'a Image, Access)> {
        match self {
            MergePass::Direct(_) => vec![(lit, Access::SampledCompute), (merged, Access::StorageCompute)],
            MergePass::Remap(r) => {
                vec![
                    (lit, Access::SampledFragment),
                    (&r.lookups[0], Access::SampledFragment),
                    (&r.regional, Access::ColorAttachment),
                ]
            }
        }
    }

    pub fn record(&self, gpu: &Gpu, cb: vk::CommandBuffer, frame_set: vk::DescriptorSet, merged: &Image) {
        match self {
            MergePass::Direct(pass) => {
                pass.bind(gpu, cb, frame_set);
                pass.dispatch_2d(gpu, cb, merged.desc.width, merged.desc.height);
            }
            MergePass::Remap(r) => {
                let MergeRemap { lookups, regional, tiles, regions } = &**r;
                begin_label(gpu, cb, "merge.tiles");
                tiles.record(gpu, cb, frame_set);
                end_label(gpu, cb);
                begin_label(gpu, cb, "merge.regions");
                for (image, access) in [
                    (regional, Access::SampledFragment),
                    (&lookups[1], Access::SampledFragment),
                    (merged, Access::ColorAttachment),
                ] {
                    image.transition(cb, access);
                }
                regions.record(gpu, cb, frame_set);
                end_label(gpu, cb);
            }
        }
    }

    /// Bytes of the lookup tables, and of the intermediate image.
    pub fn memory(&self) -> (u64, u64) {
        match self {
            MergePass::Direct(_) => (0, 0),
            MergePass::Remap(r) => (image_bytes(&[&r.lookups[0], &r.lookups[1]]), image_bytes(&[&r.regional])),
        }
    }
}

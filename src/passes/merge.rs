//! `merge`: the lit sub-buffers back in pixel order (the split's inverse),
//! so that each NxM block holds one estimate of every subset. `remap`
//! reverses the split's two passes (`merge.tiles`: tiles back into their
//! regions; `merge.regions`: each region back in pixel order), each a copy
//! driven by a lookup texture; `direct` is one compute pass
//! (shaders/merge.comp). Both are a `split::Rearrange`.
use super::split::{Rearrange, Remap};
use super::Samplers;
use crate::domain::SplitMethod;
use crate::interleave::Layout;
use crate::vk::{Gpu, Image, SetLayout};
use crate::Result;
use std::sync::Arc;

pub fn merge(
    gpu: &Arc<Gpu>,
    frame_layout: &SetLayout,
    samplers: &Samplers,
    method: SplitMethod,
    layout: &Layout,
    lit: &Image,
    merged: &Image,
) -> Result<Rearrange> {
    match method {
        // Without a split pass, the merge is the direct one.
        SplitMethod::Direct | SplitMethod::InPlace => {
            Rearrange::direct(gpu, frame_layout, samplers, "merge", "merge.comp", &[lit], &[merged])
        }
        SplitMethod::Remap => {
            let tables = layout.remap_tables();
            let remap = Remap::new(
                gpu,
                frame_layout,
                samplers,
                ["remap.frag", "remap.frag"],
                [("merge.tiles", &tables.merge_tiles), ("merge.regions", &tables.merge_regions)],
                &["merge.regional"],
                &[lit],
                &[merged],
            )?;
            Ok(Rearrange::Remap(Box::new(remap)))
        }
    }
}

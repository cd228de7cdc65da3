//! A compute pass: one pipeline, the frame's set at 0 and the pass's own
//! resources at set 1.
use crate::vk::{write_set, DescriptorSets, Gpu, Pipeline, Resource, SetLayout};
use crate::Result;
use ash::vk;
use std::sync::Arc;

pub struct ComputePass {
    pub pipeline: Pipeline,
    _layout: SetLayout,
    set: DescriptorSets,
}

impl ComputePass {
    /// `resources[i]` = (binding, what is bound there) in set 1.
    pub fn new(
        gpu: &Arc<Gpu>,
        name: &str,
        shader: &str,
        frame_layout: &SetLayout,
        resources: &[(u32, Resource)],
        push_bytes: u32,
    ) -> Result<ComputePass> {
        let bindings: Vec<_> = resources.iter().map(|(b, r)| (*b, r.descriptor_type(), vk::ShaderStageFlags::COMPUTE)).collect();
        let layout = SetLayout::new(gpu, &format!("{name}.inputs_layout"), &bindings)?;
        let set = DescriptorSets::new(gpu, &format!("{name}.inputs"), &layout, 1)?;
        write_set(gpu, set.sets[0], resources);
        let pipeline = Pipeline::compute(gpu, name, shader, &[frame_layout, &layout], push_bytes)?;
        Ok(ComputePass { pipeline, _layout: layout, set })
    }

    pub fn bind(&self, gpu: &Gpu, cb: vk::CommandBuffer, frame_set: vk::DescriptorSet) {
        self.pipeline.bind(gpu, cb, &[frame_set, self.set.sets[0]]);
    }

    /// Dispatches enough 8x8 groups to cover `width`×`height` invocations.
    pub fn dispatch_2d(&self, gpu: &Gpu, cb: vk::CommandBuffer, width: u32, height: u32) {
        unsafe { gpu.device.cmd_dispatch(cb, width.div_ceil(8), height.div_ceil(8), 1) };
    }
}

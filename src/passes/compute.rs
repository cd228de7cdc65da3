//! A compute pass: one pipeline, the frame's set at 0 and the pass's own
//! resources at set 1; and `probe`, which runs a test shader once.
use super::visibility::Visibility;
use crate::vk::{one_shot, write_set, Buffer, DescriptorSets, Gpu, Pipeline, Resource, SetLayout};
use crate::Result;
use ash::vk;
use std::sync::Arc;

pub struct ComputePass {
    pub pipeline: Pipeline,
    _layout: SetLayout,
    set: DescriptorSets,
    /// Set 2, where the pass reads VPL visibility (passes/visibility.rs).
    visibility: Option<vk::DescriptorSet>,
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
        Self::specialized(gpu, name, shader, frame_layout, resources, push_bytes, &[])
    }

    /// `new`, with the shader's specialization constants (constant_id i =
    /// `constants[i]`, see `Pipeline::compute_specialized`).
    pub fn specialized(
        gpu: &Arc<Gpu>,
        name: &str,
        shader: &str,
        frame_layout: &SetLayout,
        resources: &[(u32, Resource)],
        push_bytes: u32,
        constants: &[u32],
    ) -> Result<ComputePass> {
        Self::build(gpu, name, shader, frame_layout, resources, push_bytes, constants, None)
    }

    /// `new`, with `visibility`'s set 2, its shader variant of `shader` and
    /// its specialization constants (none: `new`).
    pub fn with_visibility(
        gpu: &Arc<Gpu>,
        name: &str,
        shader: &str,
        frame_layout: &SetLayout,
        resources: &[(u32, Resource)],
        push_bytes: u32,
        visibility: Option<&Visibility>,
    ) -> Result<ComputePass> {
        match visibility {
            None => Self::new(gpu, name, shader, frame_layout, resources, push_bytes),
            Some(v) => Self::build(gpu, name, &v.shader(shader), frame_layout, resources, push_bytes, v.constants(), Some(v)),
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn build(
        gpu: &Arc<Gpu>,
        name: &str,
        shader: &str,
        frame_layout: &SetLayout,
        resources: &[(u32, Resource)],
        push_bytes: u32,
        constants: &[u32],
        visibility: Option<&Visibility>,
    ) -> Result<ComputePass> {
        let bindings: Vec<_> = resources.iter().map(|(b, r)| (*b, r.descriptor_type(), vk::ShaderStageFlags::COMPUTE)).collect();
        let layout = SetLayout::new(gpu, &format!("{name}.inputs_layout"), &bindings)?;
        let set = DescriptorSets::new(gpu, &format!("{name}.inputs"), &layout, 1)?;
        write_set(gpu, set.sets[0], resources);
        let mut layouts = vec![frame_layout, &layout];
        layouts.extend(visibility.map(|v| v.layout()));
        let pipeline = Pipeline::compute_specialized(gpu, name, shader, &layouts, push_bytes, constants)?;
        Ok(ComputePass { pipeline, _layout: layout, set, visibility: visibility.map(|v| v.set()) })
    }

    pub fn bind(&self, gpu: &Gpu, cb: vk::CommandBuffer, frame_set: vk::DescriptorSet) {
        let mut sets = vec![frame_set, self.set.sets[0]];
        sets.extend(self.visibility);
        self.pipeline.bind(gpu, cb, &sets);
    }

    /// Dispatches `groups` workgroups.
    pub fn dispatch(&self, gpu: &Gpu, cb: vk::CommandBuffer, groups: [u32; 3]) {
        // SAFETY: `cb` is recording, with this pass bound (`bind`).
        unsafe { gpu.device.cmd_dispatch(cb, groups[0], groups[1], groups[2]) };
    }

    /// Dispatches enough 8x8 groups to cover `width`×`height` invocations.
    pub fn dispatch_2d(&self, gpu: &Gpu, cb: vk::CommandBuffer, width: u32, height: u32) {
        unsafe { gpu.device.cmd_dispatch(cb, width.div_ceil(8), height.div_ceil(8), 1) };
    }
}

/// Runs the test shader `{name}.comp` once (`invocations` threads in groups of
/// 64) with `resources`, specialization `constants` and `input` (set 1,
/// binding `bindings.0`, a storage buffer) and returns `output_words` words
/// of its output (binding `bindings.1`). Its frame set holds a zeroed
/// uniform buffer: a probe reads no frame uniforms. For tests, which compare
/// shared shader code with the CPU's.
#[allow(clippy::too_many_arguments)]
pub fn probe(
    gpu: &Arc<Gpu>,
    name: &str,
    resources: &[(u32, Resource)],
    constants: &[u32],
    bindings: (u32, u32),
    input: &[u32],
    output_words: usize,
    invocations: u32,
) -> Result<Vec<u32>> {
    let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
    let input = Buffer::with_data(gpu, &format!("{name}.input"), storage, if input.is_empty() { &[0] } else { input })?;
    let bytes = 4 * output_words.max(1) as u64;
    let output = Buffer::new(gpu, &format!("{name}.output"), bytes, storage, gpu_allocator::MemoryLocation::GpuToCpu)?;
    let stages = vk::ShaderStageFlags::COMPUTE;
    let frame_layout = SetLayout::new(gpu, &format!("{name}.frame_layout"), &[(0, vk::DescriptorType::UNIFORM_BUFFER, stages)])?;
    let frame_ubo = Buffer::with_data(gpu, &format!("{name}.frame"), vk::BufferUsageFlags::UNIFORM_BUFFER, &[[0u32; 4]])?;
    let frame_set = DescriptorSets::new(gpu, &format!("{name}.frame_set"), &frame_layout, 1)?;
    write_set(gpu, frame_set.sets[0], &[(0, Resource::Uniform(frame_ubo.handle))]);
    let mut all = resources.to_vec();
    all.push((bindings.0, Resource::Storage(input.handle)));
    all.push((bindings.1, Resource::Storage(output.handle)));
    let pass = ComputePass::specialized(gpu, name, &format!("{name}.comp"), &frame_layout, &all, 0, constants)?;
    one_shot(gpu, name, |cb| {
        pass.bind(gpu, cb, frame_set.sets[0]);
        // SAFETY: `cb` is recording; the pipeline and its sets are bound.
        unsafe { gpu.device.cmd_dispatch(cb, invocations.div_ceil(64), 1, 1) };
        use vk::{AccessFlags as A, PipelineStageFlags as S};
        crate::vk::memory_barrier(&gpu.device, cb, (S::COMPUTE_SHADER, A::SHADER_WRITE), (S::HOST, A::HOST_READ));
    })?;
    let words = output.read_bytes().chunks_exact(4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect::<Vec<u32>>();
    Ok(words.into_iter().take(output_words).collect())
}

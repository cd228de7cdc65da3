//! `Owned<T>`: a Vulkan handle destroyed through the deferred-deletion list
//! when dropped. Used for objects without memory of their own (pipelines,
//! layouts, render passes, framebuffers, samplers, pools, query pools).
use super::Gpu;
use ash::vk;
use std::sync::Arc;

pub struct Owned<T: vk::Handle + Copy + Send + 'static> {
    gpu: Arc<Gpu>,
    pub raw: T,
    destroy: fn(&ash::Device, T),
}

impl<T: vk::Handle + Copy + Send + 'static> Owned<T> {
    /// Takes ownership of `raw`, names it, and destroys it with `destroy`.
    pub fn new(gpu: &Arc<Gpu>, raw: T, name: &str, destroy: fn(&ash::Device, T)) -> Self {
        gpu.set_name(raw, name);
        Owned { gpu: gpu.clone(), raw, destroy }
    }
}

impl<T: vk::Handle + Copy + Send + 'static> Drop for Owned<T> {
    fn drop(&mut self) {
        let (raw, destroy) = (self.raw, self.destroy);
        self.gpu.defer(move |device, _| destroy(device, raw));
    }
}

// SAFETY (all below): each destroys a handle created from `device` that no
// command buffer in flight uses any more (deferred until its frame retired).
pub fn destroy_pipeline(d: &ash::Device, h: vk::Pipeline) {
    unsafe { d.destroy_pipeline(h, None) }
}
pub fn destroy_pipeline_layout(d: &ash::Device, h: vk::PipelineLayout) {
    unsafe { d.destroy_pipeline_layout(h, None) }
}
pub fn destroy_render_pass(d: &ash::Device, h: vk::RenderPass) {
    unsafe { d.destroy_render_pass(h, None) }
}
pub fn destroy_framebuffer(d: &ash::Device, h: vk::Framebuffer) {
    unsafe { d.destroy_framebuffer(h, None) }
}
pub fn destroy_buffer_view(d: &ash::Device, h: vk::BufferView) {
    unsafe { d.destroy_buffer_view(h, None) }
}
pub fn destroy_sampler(d: &ash::Device, h: vk::Sampler) {
    unsafe { d.destroy_sampler(h, None) }
}
pub fn destroy_descriptor_set_layout(d: &ash::Device, h: vk::DescriptorSetLayout) {
    unsafe { d.destroy_descriptor_set_layout(h, None) }
}
pub fn destroy_descriptor_pool(d: &ash::Device, h: vk::DescriptorPool) {
    unsafe { d.destroy_descriptor_pool(h, None) }
}
pub fn destroy_query_pool(d: &ash::Device, h: vk::QueryPool) {
    unsafe { d.destroy_query_pool(h, None) }
}
pub fn destroy_command_pool(d: &ash::Device, h: vk::CommandPool) {
    unsafe { d.destroy_command_pool(h, None) }
}
pub fn destroy_fence(d: &ash::Device, h: vk::Fence) {
    unsafe { d.destroy_fence(h, None) }
}
pub fn destroy_shader_module(d: &ash::Device, h: vk::ShaderModule) {
    unsafe { d.destroy_shader_module(h, None) }
}
pub fn destroy_semaphore(d: &ash::Device, h: vk::Semaphore) {
    unsafe { d.destroy_semaphore(h, None) }
}

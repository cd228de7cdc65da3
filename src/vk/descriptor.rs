//! Descriptor set layouts, pools and sets, and the writes that fill them.
use super::owned::{destroy_descriptor_pool, destroy_descriptor_set_layout, Owned};
use super::Gpu;
use crate::Result;
use ash::vk;
use std::sync::Arc;

/// One binding of a set layout: (binding, type, shader stages).
pub type Binding = (u32, vk::DescriptorType, vk::ShaderStageFlags);

pub struct SetLayout {
    pub raw: Owned<vk::DescriptorSetLayout>,
    pub bindings: Vec<Binding>,
}

impl SetLayout {
    pub fn new(gpu: &Arc<Gpu>, name: &str, bindings: &[Binding]) -> Result<SetLayout> {
        let vk_bindings: Vec<_> = bindings
            .iter()
            .map(|&(b, ty, stages)| {
                vk::DescriptorSetLayoutBinding::default().binding(b).descriptor_type(ty).descriptor_count(1).stage_flags(stages)
            })
            .collect();
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&vk_bindings);
        let raw = unsafe { gpu.device.create_descriptor_set_layout(&info, None) }?;
        Ok(SetLayout { raw: Owned::new(gpu, raw, name, destroy_descriptor_set_layout), bindings: bindings.to_vec() })
    }
}

/// A pool holding exactly `count` sets of `layout`, and those sets.
pub struct DescriptorSets {
    _pool: Owned<vk::DescriptorPool>,
    pub sets: Vec<vk::DescriptorSet>,
}

impl DescriptorSets {
    pub fn new(gpu: &Arc<Gpu>, name: &str, layout: &SetLayout, count: u32) -> Result<DescriptorSets> {
        let mut sizes: Vec<vk::DescriptorPoolSize> = Vec::new();
        for &(_, ty, _) in &layout.bindings {
            match sizes.iter_mut().find(|s| s.ty == ty) {
                Some(s) => s.descriptor_count += count,
                // A pool size of zero is invalid: a pool for no sets still holds one.
                None => sizes.push(vk::DescriptorPoolSize { ty, descriptor_count: count.max(1) }),
            }
        }
        let info = vk::DescriptorPoolCreateInfo::default().max_sets(count.max(1)).pool_sizes(&sizes);
        let pool = Owned::new(
            gpu,
            unsafe { gpu.device.create_descriptor_pool(&info, None) }?,
            &format!("{name}.pool"),
            destroy_descriptor_pool,
        );
        let layouts = vec![layout.raw.raw; count as usize];
        let alloc = vk::DescriptorSetAllocateInfo::default().descriptor_pool(pool.raw).set_layouts(&layouts);
        let sets = if count == 0 { Vec::new() } else { unsafe { gpu.device.allocate_descriptor_sets(&alloc) }? };
        for (i, &s) in sets.iter().enumerate() {
            gpu.set_name(s, &if count == 1 { name.to_string() } else { format!("{name}[{i}]") });
        }
        Ok(DescriptorSets { _pool: pool, sets })
    }
}

/// What to bind at one binding of a set.
#[derive(Clone, Copy)]
pub enum Resource {
    Uniform(vk::Buffer),
    Storage(vk::Buffer),
    Sampled(vk::ImageView, vk::Sampler),
    StorageImage(vk::ImageView),
    /// A uniform texel buffer (`samplerBuffer`/`usamplerBuffer`): read-only
    /// data a shader fetches at addresses that differ per invocation.
    TexelBuffer(vk::BufferView),
}

impl Resource {
    pub fn descriptor_type(&self) -> vk::DescriptorType {
        match self {
            Resource::Uniform(_) => vk::DescriptorType::UNIFORM_BUFFER,
            Resource::Storage(_) => vk::DescriptorType::STORAGE_BUFFER,
            Resource::Sampled(..) => vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
            Resource::StorageImage(_) => vk::DescriptorType::STORAGE_IMAGE,
            Resource::TexelBuffer(_) => vk::DescriptorType::UNIFORM_TEXEL_BUFFER,
        }
    }
}

/// Writes `resources` (binding, resource) into `set`.
pub fn write_set(gpu: &Gpu, set: vk::DescriptorSet, resources: &[(u32, Resource)]) {
    let mut buffer_infos = Vec::with_capacity(resources.len());
    let mut image_infos = Vec::with_capacity(resources.len());
    let mut texel_views = Vec::with_capacity(resources.len());
    for (_, r) in resources {
        match *r {
            Resource::Uniform(b) | Resource::Storage(b) => {
                buffer_infos.push([vk::DescriptorBufferInfo { buffer: b, offset: 0, range: vk::WHOLE_SIZE }])
            }
            Resource::Sampled(view, sampler) => image_infos.push([vk::DescriptorImageInfo {
                sampler,
                image_view: view,
                image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            }]),
            Resource::StorageImage(view) => image_infos.push([vk::DescriptorImageInfo {
                sampler: vk::Sampler::null(),
                image_view: view,
                image_layout: vk::ImageLayout::GENERAL,
            }]),
            Resource::TexelBuffer(view) => texel_views.push([view]),
        }
    }
    let (mut bi, mut ii, mut ti) = (0, 0, 0);
    let writes: Vec<_> = resources
        .iter()
        .map(|(binding, r)| {
            let w = vk::WriteDescriptorSet::default().dst_set(set).dst_binding(*binding);
            let w = w.descriptor_type(r.descriptor_type());
            match r {
                Resource::Uniform(_) | Resource::Storage(_) => {
                    bi += 1;
                    w.buffer_info(&buffer_infos[bi - 1])
                }
                Resource::Sampled(..) | Resource::StorageImage(_) => {
                    ii += 1;
                    w.image_info(&image_infos[ii - 1])
                }
                Resource::TexelBuffer(_) => {
                    ti += 1;
                    w.texel_buffer_view(&texel_views[ti - 1])
                }
            }
        })
        .collect();
    unsafe { gpu.device.update_descriptor_sets(&writes, &[]) };
}

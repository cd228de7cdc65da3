//! The scene on the GPU: a position stream (read by every pass that draws the
//! scene), an attribute stream (normal + uv, read by the G-buffer and the
//! RSM), a colour stream (COLOR_0, or one white colour where a scene has
//! none), the index buffer, the base-colour textures, one sampler per
//! distinct glTF sampler and one descriptor set per material.
use crate::scene::{Mipmaps, Scene, Wrap};
use crate::vk::{
    self, one_shot, write_set, Access, Buffer, DescriptorSets, Gpu, Image, ImageDesc, Owned, Resource, SetLayout, VertexInput,
};
use crate::Result;
use ash::vk as avk;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

pub struct GpuScene {
    pub positions: Buffer,
    pub attributes: Buffer,
    /// RGBA16 unorm per vertex, or one white element (`per_vertex_colors`).
    pub colors: Buffer,
    pub per_vertex_colors: bool,
    pub indices: Buffer,
    pub textures: Vec<Image>,
    /// One per distinct `scene::Sampler` the materials use.
    pub samplers: Vec<Owned<avk::Sampler>>,
    pub material_layout: SetLayout,
    pub material_sets: DescriptorSets,
    /// What the upload changed (textures beyond the device's largest 2D
    /// image, downscaled), one sentence each; also printed as notes.
    pub notes: Vec<String>,
}

/// `rgba8` (width × height) scaled down so that neither side exceeds
/// `max` (aspect kept), or None where it fits. Filtered in its sRGB
/// encoding, as a mip chain's blits would.
pub fn fit_texture(width: u32, height: u32, rgba8: &[u8], max: u32) -> Option<(u32, u32, Vec<u8>)> {
    if width <= max && height <= max {
        return None;
    }
    let scale = max as f64 / width.max(height) as f64;
    let (w, h) = (((width as f64 * scale).round() as u32).clamp(1, max), ((height as f64 * scale).round() as u32).clamp(1, max));
    let image = image::RgbaImage::from_raw(width, height, rgba8.to_vec())?;
    Some((w, h, image::imageops::resize(&image, w, h, image::imageops::FilterType::Triangle).into_raw()))
}

/// Device-local buffer filled through a staging copy.
pub(crate) fn device_buffer<T: bytemuck::Pod>(
    gpu: &Arc<Gpu>,
    name: &str,
    usage: avk::BufferUsageFlags,
    data: &[T],
) -> Result<Buffer> {
    let staging = Buffer::with_data(gpu, &format!("{name}.staging"), avk::BufferUsageFlags::TRANSFER_SRC, data)?;
    let buffer = Buffer::new(gpu, name, staging.size, usage | avk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuOnly)?;
    one_shot(gpu, &format!("{name}.upload"), |cb| unsafe {
        gpu.device.cmd_copy_buffer(
            cb,
            staging.handle,
            buffer.handle,
            &[avk::BufferCopy { src_offset: 0, dst_offset: 0, size: staging.size }],
        );
    })?;
    staging.free_now();
    Ok(buffer)
}

/// The Vulkan sampler of a glTF one. glTF's minification without mipmaps
/// (minFilter NEAREST or LINEAR) is level 0 alone: nearest mipmaps with
/// maxLod 0.25, as the Vulkan specification advises, so that minification
/// still filters with `min_filter`.
fn material_sampler(gpu: &Arc<Gpu>, name: &str, s: &crate::scene::Sampler) -> Result<Owned<avk::Sampler>> {
    let address = |w: Wrap| match w {
        Wrap::Repeat => avk::SamplerAddressMode::REPEAT,
        Wrap::MirroredRepeat => avk::SamplerAddressMode::MIRRORED_REPEAT,
        Wrap::ClampToEdge => avk::SamplerAddressMode::CLAMP_TO_EDGE,
    };
    let filter = |nearest: bool| if nearest { avk::Filter::NEAREST } else { avk::Filter::LINEAR };
    let (mipmap, max_lod) = match s.mipmaps {
        Mipmaps::None => (avk::SamplerMipmapMode::NEAREST, 0.25),
        Mipmaps::Nearest => (avk::SamplerMipmapMode::NEAREST, avk::LOD_CLAMP_NONE),
        Mipmaps::Linear => (avk::SamplerMipmapMode::LINEAR, avk::LOD_CLAMP_NONE),
    };
    let info = avk::SamplerCreateInfo::default()
        .mag_filter(filter(s.mag_nearest))
        .min_filter(filter(s.min_nearest))
        .mipmap_mode(mipmap)
        .address_mode_u(address(s.wrap_s))
        .address_mode_v(address(s.wrap_t))
        .address_mode_w(avk::SamplerAddressMode::REPEAT)
        .max_lod(max_lod);
    vk::sampler_from(gpu, name, &info)
}

fn mip_count(w: u32, h: u32) -> u32 {
    32 - w.max(h).max(1).leading_zeros()
}

/// Uploads an RGBA8 sRGB texture and builds its mip chain with linear blits
/// (where the format allows; otherwise one level).
fn upload_texture(gpu: &Arc<Gpu>, name: &str, width: u32, height: u32, rgba8: &[u8]) -> Result<Image> {
    let format = avk::Format::R8G8B8A8_SRGB;
    let props = unsafe { gpu.instance.get_physical_device_format_properties(gpu.physical_device, format) };
    let blit = avk::FormatFeatureFlags::BLIT_SRC
        | avk::FormatFeatureFlags::BLIT_DST
        | avk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR;
    let levels = if props.optimal_tiling_features.contains(blit) { mip_count(width, height) } else { 1 };
    let mut desc = ImageDesc::new_2d(
        format,
        width,
        height,
        avk::ImageUsageFlags::SAMPLED | avk::ImageUsageFlags::TRANSFER_DST | avk::ImageUsageFlags::TRANSFER_SRC,
    );
    desc.mip_levels = levels;
    let image = Image::new(gpu, name, desc)?;
    let staging = Buffer::with_data(gpu, &format!("{name}.staging"), avk::BufferUsageFlags::TRANSFER_SRC, rgba8)?;
    one_shot(gpu, &format!("{name}.upload"), |cb| unsafe {
        let d = &gpu.device;
        let level_barrier = |level: u32, old, new, src_access, dst_access, src_stage, dst_stage| {
            let b = avk::ImageMemoryBarrier::default()
                .image(image.handle)
                .old_layout(old)
                .new_layout(new)
                .src_access_mask(src_access)
                .dst_access_mask(dst_access)
                .src_queue_family_index(avk::QUEUE_FAMILY_IGNORED)
                .dst_queue_family_index(avk::QUEUE_FAMILY_IGNORED)
                .subresource_range(avk::ImageSubresourceRange {
                    aspect_mask: avk::ImageAspectFlags::COLOR,
                    base_mip_level: level,
                    level_count: 1,
                    base_array_layer: 0,
                    layer_count: 1,
                });
            d.cmd_pipeline_barrier(cb, src_stage, dst_stage, avk::DependencyFlags::empty(), &[], &[], &[b]);
        };
        use avk::{AccessFlags as A, ImageLayout as L, PipelineStageFlags as S};
        image.transition(cb, Access::TransferDst);
        let layer = avk::ImageSubresourceLayers {
            aspect_mask: avk::ImageAspectFlags::COLOR,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 1,
        };
        let copy =
            avk::BufferImageCopy::default().image_subresource(layer).image_extent(avk::Extent3D { width, height, depth: 1 });
        d.cmd_copy_buffer_to_image(cb, staging.handle, image.handle, L::TRANSFER_DST_OPTIMAL, &[copy]);
        let (mut w, mut h) = (width as i32, height as i32);
        for level in 1..levels {
            level_barrier(
                level - 1,
                L::TRANSFER_DST_OPTIMAL,
                L::TRANSFER_SRC_OPTIMAL,
                A::TRANSFER_WRITE,
                A::TRANSFER_READ,
                S::TRANSFER,
                S::TRANSFER,
            );
            let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
            let blit = avk::ImageBlit {
                src_subresource: avk::ImageSubresourceLayers { mip_level: level - 1, ..layer },
                src_offsets: [avk::Offset3D::default(), avk::Offset3D { x: w, y: h, z: 1 }],
                dst_subresource: avk::ImageSubresourceLayers { mip_level: level, ..layer },
                dst_offsets: [avk::Offset3D::default(), avk::Offset3D { x: nw, y: nh, z: 1 }],
            };
            d.cmd_blit_image(
                cb,
                image.handle,
                L::TRANSFER_SRC_OPTIMAL,
                image.handle,
                L::TRANSFER_DST_OPTIMAL,
                &[blit],
                avk::Filter::LINEAR,
            );
            level_barrier(
                level - 1,
                L::TRANSFER_SRC_OPTIMAL,
                L::SHADER_READ_ONLY_OPTIMAL,
                A::TRANSFER_READ,
                A::SHADER_READ,
                S::TRANSFER,
                S::FRAGMENT_SHADER,
            );
            (w, h) = (nw, nh);
        }
        level_barrier(
            levels - 1,
            L::TRANSFER_DST_OPTIMAL,
            L::SHADER_READ_ONLY_OPTIMAL,
            A::TRANSFER_WRITE,
            A::SHADER_READ,
            S::TRANSFER,
            S::FRAGMENT_SHADER,
        );
    })?;
    staging.free_now();
    image.assume_state(Access::SampledFragment);
    Ok(image)
}

impl GpuScene {
    /// The vertex input of the pipelines that read the attribute streams.
    pub fn attribute_input(&self) -> VertexInput {
        VertexInput::PositionsAttributes { per_vertex_colors: self.per_vertex_colors }
    }

    /// Binds the vertex streams and the indices, then records every draw of
    /// `scene` with its material's set at set 1 of `pipeline`, after
    /// `push(material)` has set the push constants it needs.
    pub fn draw_by_material(
        &self,
        gpu: &Gpu,
        cb: avk::CommandBuffer,
        scene: &Scene,
        pipeline: &vk::Pipeline,
        push: impl FnMut(&crate::scene::Material),
    ) {
        self.draw_materials(gpu, cb, scene, pipeline, |_| true, push)
    }

    /// `draw_by_material`, for the draws whose material `keep` accepts.
    pub fn draw_materials(
        &self,
        gpu: &Gpu,
        cb: avk::CommandBuffer,
        scene: &Scene,
        pipeline: &vk::Pipeline,
        keep: impl Fn(&crate::scene::Material) -> bool,
        mut push: impl FnMut(&crate::scene::Material),
    ) {
        unsafe {
            gpu.device.cmd_bind_vertex_buffers(
                cb,
                0,
                &[self.positions.handle, self.attributes.handle, self.colors.handle],
                &[0, 0, 0],
            );
            gpu.device.cmd_bind_index_buffer(cb, self.indices.handle, 0, avk::IndexType::UINT32);
        }
        for draw in scene.draws.iter().filter(|d| keep(&scene.materials[d.material as usize])) {
            push(&scene.materials[draw.material as usize]);
            unsafe {
                gpu.device.cmd_bind_descriptor_sets(
                    cb,
                    avk::PipelineBindPoint::GRAPHICS,
                    pipeline.layout.raw,
                    1,
                    &[self.material_sets.sets[draw.material as usize]],
                    &[],
                );
                gpu.device.cmd_draw_indexed(cb, draw.index_count, 1, draw.first_index, 0, 0);
            }
        }
    }

    pub fn new(gpu: &Arc<Gpu>, scene: &Scene) -> Result<GpuScene> {
        let usage_v = avk::BufferUsageFlags::VERTEX_BUFFER;
        let positions = device_buffer(gpu, "scene.positions", usage_v, &scene.positions)?;
        // Interleaved on the host, and freed before the next upload (the
        // loader's memory estimate counts it once, with its staging).
        let attributes = {
            let interleaved = scene.normals.iter().zip(&scene.uvs).map(|(n, uv)| [n[0], n[1], n[2], uv[0], uv[1]]);
            let attributes: Vec<[f32; 5]> =
                crate::memory::try_collect(scene.normals.len(), interleaved, "the scene's vertex attributes")?;
            device_buffer(gpu, "scene.attributes", usage_v, &attributes)?
        };
        let per_vertex_colors = !scene.colors.is_empty();
        let colors: &[[u16; 4]] = if per_vertex_colors { &scene.colors } else { &[[u16::MAX; 4]] };
        let colors = device_buffer(gpu, "scene.colors", usage_v, colors)?;
        let indices = device_buffer(gpu, "scene.indices", avk::BufferUsageFlags::INDEX_BUFFER, &scene.indices)?;
        let mut textures = Vec::new();
        let mut notes = Vec::new();
        let max = gpu.limits.max_image_dimension2_d;
        for (i, t) in scene.textures.iter().enumerate() {
            let name = if t.name.is_empty() { format!("texture[{i}]") } else { format!("texture[{i}] {}", t.name) };
            // An image beyond the limit is invalid Vulkan (a validation
            // error, undefined without the layer).
            let image = match fit_texture(t.width, t.height, &t.rgba8, max) {
                Some((w, h, rgba8)) => {
                    notes.push(format!(
                        "{name} is {}x{}, larger than the device's largest 2D image ({max}); downscaled to {w}x{h}",
                        t.width, t.height
                    ));
                    upload_texture(gpu, &name, w, h, &rgba8)?
                }
                None => upload_texture(gpu, &name, t.width, t.height, &t.rgba8)?,
            };
            textures.push(image);
        }
        for note in &notes {
            eprintln!("note: scene {}: {note}", scene.name);
        }
        // Materials without a texture sample a 1x1 white one.
        let white_index = textures.len();
        textures.push(upload_texture(gpu, "texture.white", 1, 1, &[255, 255, 255, 255])?);
        let mut kinds: Vec<crate::scene::Sampler> = Vec::new();
        for m in &scene.materials {
            if !kinds.contains(&m.sampler) {
                kinds.push(m.sampler);
            }
        }
        let samplers = kinds
            .iter()
            .enumerate()
            .map(|(i, s)| material_sampler(gpu, &format!("sampler.material[{i}]"), s))
            .collect::<Result<Vec<_>>>()?;
        let material_layout = SetLayout::new(
            gpu,
            "material.set_layout",
            &[
                (0, avk::DescriptorType::COMBINED_IMAGE_SAMPLER, avk::ShaderStageFlags::FRAGMENT),
                (1, avk::DescriptorType::COMBINED_IMAGE_SAMPLER, avk::ShaderStageFlags::FRAGMENT),
            ],
        )?;
        let material_sets = DescriptorSets::new(gpu, "material.sets", &material_layout, scene.materials.len() as u32)?;
        for (m, &set) in scene.materials.iter().zip(&material_sets.sets) {
            let t = m.base_color_texture.map(|t| t as usize).unwrap_or(white_index);
            let sampler = &samplers[kinds.iter().position(|k| *k == m.sampler).expect("every material's sampler was made")];
            // Binding 1: the emissive texture (the G-buffer's emission).
            let e = m.emissive_texture.map(|t| t as usize).unwrap_or(white_index);
            write_set(
                gpu,
                set,
                &[(0, Resource::Sampled(textures[t].view, sampler.raw)), (1, Resource::Sampled(textures[e].view, sampler.raw))],
            );
        }
        Ok(GpuScene {
            positions,
            attributes,
            colors,
            per_vertex_colors,
            indices,
            textures,
            samplers,
            material_layout,
            material_sets,
            notes,
        })
    }
}

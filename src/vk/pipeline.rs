//! Shader modules (from the SPIR-V build.rs compiled), pipeline layouts and
//! graphics/compute pipelines.
use super::owned::{destroy_pipeline, destroy_pipeline_layout, destroy_sampler, destroy_shader_module, Owned};
use super::{Gpu, RenderTarget, SetLayout};
use crate::{Error, Result};
use ash::vk;
use std::sync::Arc;

include!(concat!(env!("OUT_DIR"), "/shaders.rs"));

/// The SPIR-V words of `shaders/NAME` (e.g. "gbuffer.frag").
pub fn spirv(name: &str) -> Result<Vec<u32>> {
    let bytes = SHADERS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, b)| *b)
        .ok_or_else(|| Error::Unsupported(format!("no shader named {name} was compiled")))?;
    ash::util::read_spv(&mut std::io::Cursor::new(bytes)).map_err(|e| Error::Device(format!("{name}: bad SPIR-V: {e}")))
}

fn shader_module(gpu: &Arc<Gpu>, name: &str) -> Result<Owned<vk::ShaderModule>> {
    let code = spirv(name)?;
    let info = vk::ShaderModuleCreateInfo::default().code(&code);
    Ok(Owned::new(gpu, unsafe { gpu.device.create_shader_module(&info, None) }?, name, destroy_shader_module))
}

pub struct Pipeline {
    pub raw: Owned<vk::Pipeline>,
    pub layout: Owned<vk::PipelineLayout>,
    pub bind_point: vk::PipelineBindPoint,
}

/// Stages that see push constants. Not `ALL`: lavapipe 22.3 crashes on
/// the ray-tracing and mesh bits that `ALL` includes.
const PUSH_STAGES: vk::ShaderStageFlags =
    vk::ShaderStageFlags::from_raw(vk::ShaderStageFlags::ALL_GRAPHICS.as_raw() | vk::ShaderStageFlags::COMPUTE.as_raw());

fn pipeline_layout(gpu: &Arc<Gpu>, name: &str, sets: &[&SetLayout], push_bytes: u32) -> Result<Owned<vk::PipelineLayout>> {
    let set_layouts: Vec<_> = sets.iter().map(|s| s.raw.raw).collect();
    let ranges = [vk::PushConstantRange { stage_flags: PUSH_STAGES, offset: 0, size: push_bytes }];
    let mut info = vk::PipelineLayoutCreateInfo::default().set_layouts(&set_layouts);
    if push_bytes > 0 {
        info = info.push_constant_ranges(&ranges);
    }
    Ok(Owned::new(
        gpu,
        unsafe { gpu.device.create_pipeline_layout(&info, None) }?,
        &format!("{name}.layout"),
        destroy_pipeline_layout,
    ))
}

/// Vertex streams a graphics pipeline reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VertexInput {
    /// No vertex buffers (full-screen triangle from gl_VertexIndex).
    None,
    /// Binding 0: position (vec3).
    Positions,
    /// Binding 0: position (vec3); binding 1: normal (vec3) + uv (vec2);
    /// binding 2: colour (RGBA16 unorm), per vertex, or where the scene has
    /// no colours one element read by every vertex (an instance-rate
    /// binding: draws are of instance 0 only).
    PositionsAttributes { per_vertex_colors: bool },
}

/// How a graphics pipeline tests and writes depth.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DepthTest {
    pub compare: vk::CompareOp,
    pub write: bool,
}

impl DepthTest {
    /// Nearest surface wins, and is written (scene geometry).
    pub const NEAREST: Option<DepthTest> = Some(DepthTest { compare: vk::CompareOp::LESS_OR_EQUAL, write: true });
}

/// What a graphics pipeline does with its colour outputs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Blend {
    /// Outputs replace the attachments' contents.
    Replace,
    /// Outputs are added to them (ONE, ONE, ADD).
    Additive,
    /// Colour attachments are left untouched (a depth-only draw).
    NoColor,
}

pub struct GraphicsDesc<'a> {
    pub name: &'a str,
    pub vertex: &'a str,
    pub fragment: Option<&'a str>,
    pub input: VertexInput,
    pub sets: &'a [&'a SetLayout],
    pub push_bytes: u32,
    /// The depth test, where the target has depth (None: off).
    pub depth: Option<DepthTest>,
    pub blend: Blend,
    /// Constant and slope depth bias (shadow maps), or none.
    pub depth_bias: Option<(f32, f32)>,
    /// The fragment shader's specialization constants (constant_id i =
    /// `fragment_constants[i]`, as `Pipeline::compute_specialized`).
    pub fragment_constants: &'a [u32],
}

impl Pipeline {
    /// A graphics pipeline drawing triangle lists.
    pub fn graphics(gpu: &Arc<Gpu>, target: &RenderTarget, desc: &GraphicsDesc) -> Result<Pipeline> {
        Self::graphics_with_topology(gpu, target, desc, vk::PrimitiveTopology::TRIANGLE_LIST)
    }

    /// A graphics pipeline drawing `topology` (SII's splats: 4-vertex strips).
    pub fn graphics_with_topology(
        gpu: &Arc<Gpu>,
        target: &RenderTarget,
        desc: &GraphicsDesc,
        topology: vk::PrimitiveTopology,
    ) -> Result<Pipeline> {
        let layout = pipeline_layout(gpu, desc.name, desc.sets, desc.push_bytes)?;
        let vs = shader_module(gpu, desc.vertex)?;
        let fs = desc.fragment.map(|f| shader_module(gpu, f)).transpose()?;
        let mut stages =
            vec![vk::PipelineShaderStageCreateInfo::default().stage(vk::ShaderStageFlags::VERTEX).module(vs.raw).name(c"main")];
        let entries = specialization_entries(desc.fragment_constants);
        let specialization =
            vk::SpecializationInfo::default().map_entries(&entries).data(bytemuck::cast_slice(desc.fragment_constants));
        if let Some(fs) = &fs {
            let mut stage =
                vk::PipelineShaderStageCreateInfo::default().stage(vk::ShaderStageFlags::FRAGMENT).module(fs.raw).name(c"main");
            if !desc.fragment_constants.is_empty() {
                stage = stage.specialization_info(&specialization);
            }
            stages.push(stage);
        }
        let vec3 = vk::Format::R32G32B32_SFLOAT;
        let (bindings, attributes): (Vec<_>, Vec<_>) = match desc.input {
            VertexInput::None => (vec![], vec![]),
            VertexInput::Positions => (
                vec![vk::VertexInputBindingDescription { binding: 0, stride: 12, input_rate: vk::VertexInputRate::VERTEX }],
                vec![vk::VertexInputAttributeDescription { location: 0, binding: 0, format: vec3, offset: 0 }],
            ),
            VertexInput::PositionsAttributes { per_vertex_colors } => (
                vec![
                    vk::VertexInputBindingDescription { binding: 0, stride: 12, input_rate: vk::VertexInputRate::VERTEX },
                    vk::VertexInputBindingDescription { binding: 1, stride: 20, input_rate: vk::VertexInputRate::VERTEX },
                    vk::VertexInputBindingDescription {
                        binding: 2,
                        stride: 8,
                        input_rate: if per_vertex_colors { vk::VertexInputRate::VERTEX } else { vk::VertexInputRate::INSTANCE },
                    },
                ],
                vec![
                    vk::VertexInputAttributeDescription { location: 0, binding: 0, format: vec3, offset: 0 },
                    vk::VertexInputAttributeDescription { location: 1, binding: 1, format: vec3, offset: 0 },
                    vk::VertexInputAttributeDescription {
                        location: 2,
                        binding: 1,
                        format: vk::Format::R32G32_SFLOAT,
                        offset: 12,
                    },
                    vk::VertexInputAttributeDescription {
                        location: 3,
                        binding: 2,
                        format: vk::Format::R16G16B16A16_UNORM,
                        offset: 0,
                    },
                ],
            ),
        };
        let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
            .vertex_binding_descriptions(&bindings)
            .vertex_attribute_descriptions(&attributes);
        let assembly = vk::PipelineInputAssemblyStateCreateInfo::default().topology(topology);
        let viewport = vk::PipelineViewportStateCreateInfo::default().viewport_count(1).scissor_count(1);
        let mut raster = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(vk::PolygonMode::FILL)
            // Scenes are treated as double-sided: shaders orient normals.
            .cull_mode(vk::CullModeFlags::NONE)
            .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
            .line_width(1.0);
        if let Some((constant, slope)) = desc.depth_bias {
            raster = raster.depth_bias_enable(true).depth_bias_constant_factor(constant).depth_bias_slope_factor(slope);
        }
        let multisample = vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(vk::SampleCountFlags::TYPE_1);
        let depth = vk::PipelineDepthStencilStateCreateInfo::default()
            .depth_test_enable(desc.depth.is_some())
            .depth_write_enable(desc.depth.is_some_and(|d| d.write))
            .depth_compare_op(desc.depth.map_or(vk::CompareOp::ALWAYS, |d| d.compare));
        let one = vk::BlendFactor::ONE;
        let attachment = match desc.blend {
            Blend::Replace => vk::PipelineColorBlendAttachmentState::default().color_write_mask(vk::ColorComponentFlags::RGBA),
            Blend::Additive => vk::PipelineColorBlendAttachmentState::default()
                .color_write_mask(vk::ColorComponentFlags::RGBA)
                .blend_enable(true)
                .src_color_blend_factor(one)
                .dst_color_blend_factor(one)
                .color_blend_op(vk::BlendOp::ADD)
                .src_alpha_blend_factor(one)
                .dst_alpha_blend_factor(one)
                .alpha_blend_op(vk::BlendOp::ADD),
            Blend::NoColor => vk::PipelineColorBlendAttachmentState::default(),
        };
        let blend_attachments = vec![attachment; target.color_count as usize];
        let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachments);
        let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
        let mut info = vk::GraphicsPipelineCreateInfo::default()
            .stages(&stages)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&assembly)
            .viewport_state(&viewport)
            .rasterization_state(&raster)
            .multisample_state(&multisample)
            .color_blend_state(&blend)
            .dynamic_state(&dynamic)
            .layout(layout.raw)
            .render_pass(target.render_pass.raw)
            .subpass(0);
        if target.has_depth {
            info = info.depth_stencil_state(&depth);
        }
        compile_headroom(gpu, desc.name)?;
        let raw =
            unsafe { gpu.device.create_graphics_pipelines(vk::PipelineCache::null(), &[info], None) }.map_err(|(_, e)| e)?[0];
        Ok(Pipeline {
            raw: Owned::new(gpu, raw, desc.name, destroy_pipeline),
            layout,
            bind_point: vk::PipelineBindPoint::GRAPHICS,
        })
    }

    pub fn compute(gpu: &Arc<Gpu>, name: &str, shader: &str, sets: &[&SetLayout], push_bytes: u32) -> Result<Pipeline> {
        Self::compute_specialized(gpu, name, shader, sets, push_bytes, &[])
    }

    /// `compute`, with specialization constant i (a 32-bit scalar: uint,
    /// int, float bits or a bool as 0/1) set to `constants[i]`; the driver
    /// folds them, so code behind a false one costs nothing.
    pub fn compute_specialized(
        gpu: &Arc<Gpu>,
        name: &str,
        shader: &str,
        sets: &[&SetLayout],
        push_bytes: u32,
        constants: &[u32],
    ) -> Result<Pipeline> {
        let layout = pipeline_layout(gpu, name, sets, push_bytes)?;
        let cs = shader_module(gpu, shader)?;
        let entries = specialization_entries(constants);
        let data: &[u8] = bytemuck::cast_slice(constants);
        let specialization = vk::SpecializationInfo::default().map_entries(&entries).data(data);
        let mut stage =
            vk::PipelineShaderStageCreateInfo::default().stage(vk::ShaderStageFlags::COMPUTE).module(cs.raw).name(c"main");
        if !constants.is_empty() {
            stage = stage.specialization_info(&specialization);
        }
        let info = vk::ComputePipelineCreateInfo::default().stage(stage).layout(layout.raw);
        compile_headroom(gpu, name)?;
        let raw =
            unsafe { gpu.device.create_compute_pipelines(vk::PipelineCache::null(), &[info], None) }.map_err(|(_, e)| e)?[0];
        Ok(Pipeline { raw: Owned::new(gpu, raw, name, destroy_pipeline), layout, bind_point: vk::PipelineBindPoint::COMPUTE })
    }

    pub fn bind(&self, gpu: &Gpu, cb: vk::CommandBuffer, sets: &[vk::DescriptorSet]) {
        unsafe {
            gpu.device.cmd_bind_pipeline(cb, self.bind_point, self.raw.raw);
            if !sets.is_empty() {
                gpu.device.cmd_bind_descriptor_sets(cb, self.bind_point, self.layout.raw, 0, sets, &[]);
            }
        }
    }

    pub fn push<T: bytemuck::Pod>(&self, gpu: &Gpu, cb: vk::CommandBuffer, data: &T) {
        unsafe { gpu.device.cmd_push_constants(cb, self.layout.raw, PUSH_STAGES, 0, bytemuck::bytes_of(data)) };
    }
}

/// Specialization constant i at bytes 4i..4i+4 of the constants' data.
fn specialization_entries(constants: &[u32]) -> Vec<vk::SpecializationMapEntry> {
    (0..constants.len() as u32).map(|i| vk::SpecializationMapEntry { constant_id: i, offset: 4 * i, size: 4 }).collect()
}

/// A sampler. `compare` makes a depth-comparison sampler (shadow maps).
/// Memory a CPU device's shader compiler (lavapipe's LLVM) is given room
/// for before each pipeline: out of memory inside it, lavapipe (Mesa 22.3)
/// crashes with SIGSEGV instead of returning an error (seen under
/// `ulimit -v 400000` in vkCreateComputePipelines, with 10 MB left).
const CPU_COMPILE_BYTES: u64 = 64_000_000;

/// On a CPU device, refuses a pipeline when this process has less than
/// CPU_COMPILE_BYTES left, so that the driver's crash is a sentence.
fn compile_headroom(gpu: &Gpu, name: &str) -> Result<()> {
    if !gpu.info.is_cpu() {
        return Ok(());
    }
    let what = format!("compiling the pipeline {name} on this CPU device (its shader compiler crashes when it runs out)");
    Ok(crate::memory::check(&what, CPU_COMPILE_BYTES)?)
}

pub fn sampler(
    gpu: &Arc<Gpu>,
    name: &str,
    filter: vk::Filter,
    address: vk::SamplerAddressMode,
    compare: bool,
) -> Result<Owned<vk::Sampler>> {
    let mipmap = if filter == vk::Filter::LINEAR { vk::SamplerMipmapMode::LINEAR } else { vk::SamplerMipmapMode::NEAREST };
    let info = vk::SamplerCreateInfo::default()
        .mag_filter(filter)
        .min_filter(filter)
        .mipmap_mode(mipmap)
        .address_mode_u(address)
        .address_mode_v(address)
        .address_mode_w(address)
        .border_color(vk::BorderColor::FLOAT_OPAQUE_WHITE)
        .compare_enable(compare)
        .compare_op(vk::CompareOp::LESS_OR_EQUAL)
        .max_lod(if compare { 0.0 } else { vk::LOD_CLAMP_NONE });
    sampler_from(gpu, name, &info)
}

/// A sampler made from `info`, named `name`.
pub fn sampler_from(gpu: &Arc<Gpu>, name: &str, info: &vk::SamplerCreateInfo) -> Result<Owned<vk::Sampler>> {
    Ok(Owned::new(gpu, unsafe { gpu.device.create_sampler(info, None) }?, name, destroy_sampler))
}

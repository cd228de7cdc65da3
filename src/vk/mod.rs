//! Thin wrappers over ash: device, memory, images and barriers, descriptors,
//! pipelines, render passes, queries and command submission. Each owns its
//! Vulkan objects; every object gets a debug-utils name.
pub mod commands;
pub mod descriptor;
pub mod device;
pub mod memory;
pub mod owned;
pub mod pipeline;
pub mod query;
pub mod reflect;
pub mod render_pass;
pub mod swapchain;
pub mod sync;

pub use commands::{one_shot, FrameRing};
pub use descriptor::{write_set, DescriptorSets, Resource, SetLayout};
pub use device::{DeviceInfo, Gpu, GpuOptions, Validation};
pub use memory::{Buffer, Image, ImageDesc};
pub use owned::Owned;
pub use pipeline::{sampler, sampler_from, Blend, DepthTest, GraphicsDesc, Pipeline, VertexInput};
pub use query::{PipelineStats, Profiler, StageKind, StageSample};
pub use render_pass::RenderTarget;
pub use swapchain::{semaphore, Surface, SwapStatus, Swapchain};
pub use sync::{memory_barrier, Access};

//! vplab: a low-level Vulkan research renderer for one-bounce indirect
//! illumination from virtual point lights. See ARCHITECTURE.md.
pub mod bench;
pub mod cli;
pub mod domain;
pub mod error;
pub mod formats;
pub mod frame;
pub mod gpu_scene;
pub mod gpu_types;
pub mod input;
pub mod interleave;
pub mod lights;
pub mod memory;
pub mod metrics;
pub mod output;
pub mod passes;
pub mod render;
pub mod renderdoc;
pub mod renderer;
pub mod sampling;
pub mod scene;
pub mod timings;
pub mod trace;
pub mod view;
pub mod viewer;
pub mod vk;

pub use error::{Error, Result};

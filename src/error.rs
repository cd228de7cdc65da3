//! The one error type. Every variant displays as one sentence that names the
//! file or object concerned; the binary prints it and exits non-zero.
use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("Vulkan call failed: {0}")]
    Vk(#[from] ash::vk::Result),
    #[error("no Vulkan driver could be loaded ({0}); install mesa-vulkan-drivers and libvulkan1 (tools/setup.sh does)")]
    NoVulkan(String),
    #[error("{0}")]
    Device(String),
    #[error("GPU memory allocation failed: {0}")]
    Alloc(#[from] gpu_allocator::AllocationError),
    #[error("scene file {}: {msg}", path.display())]
    Scene { path: PathBuf, msg: String },
    #[error("invalid argument {arg}: {msg}")]
    Arg { arg: String, msg: String },
    #[error("cannot write {}: {source}", path.display())]
    Write { path: PathBuf, source: std::io::Error },
    #[error("cannot read {}: {msg}", path.display())]
    Read { path: PathBuf, msg: String },
    #[error("{0}")]
    Unsupported(String),
    /// Memory refused or exhausted (memory.rs): the sentence says how much
    /// was needed and how much this process may use.
    #[error("{0}")]
    Memory(String),
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    pub fn scene(path: impl Into<PathBuf>, msg: impl Into<String>) -> Self {
        Error::Scene { path: path.into(), msg: msg.into() }
    }
    pub fn arg(arg: impl Into<String>, msg: impl Into<String>) -> Self {
        Error::Arg { arg: arg.into(), msg: msg.into() }
    }
}

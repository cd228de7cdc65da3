//! One file per pass. Each pass owns its pipeline, render target and
//! descriptor sets, and records itself through `frame::Recorder::pass`.
pub mod composite;
pub mod direct;
pub mod fullscreen;
pub mod gbuffer;
pub mod shadow;

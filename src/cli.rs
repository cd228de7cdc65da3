//! The command line (SPEC §1). Every flag lists its default in --help.
use crate::{Error, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

#[derive(Parser, Debug)]
#[command(name = "vplab", version, about = "Vulkan research renderer: RSM, SII and interleaved sampling, timed per stage")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Render a scene, write final.png, the irradiance and G-buffer EXRs and timings.json.
    Render(RenderArgs),
    /// Sweep techniques × VPL counts × patterns and report speed against error.
    Bench(BenchArgs),
    /// Print the metrics of SPEC §6 between two EXR images.
    Compare(CompareArgs),
    /// Interactive viewer.
    View(ViewArgs),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Technique {
    Direct,
    Rsm,
    Sii,
    Exhaustive,
}

impl Technique {
    pub fn name(self) -> &'static str {
        match self {
            Technique::Direct => "direct",
            Technique::Rsm => "rsm",
            Technique::Sii => "sii",
            Technique::Exhaustive => "exhaustive",
        }
    }
}

/// `AxB` with both numbers in 1..=max; `form` names the two for messages.
fn parse_pair(s: &str, form: &str, max: u32) -> std::result::Result<(u32, u32), String> {
    let parse = |v: &str| v.trim().parse::<u32>().ok().filter(|&n| (1..=max).contains(&n));
    match s.split_once(['x', 'X']).map(|(a, b)| (parse(a), parse(b))) {
        Some((Some(a), Some(b))) => Ok((a, b)),
        _ => Err(format!("expected {form} with both numbers in 1..={max}, got '{s}'")),
    }
}

/// `WxH`, both in 1..=16384.
pub fn parse_size(s: &str) -> std::result::Result<(u32, u32), String> {
    parse_pair(s, "WxH", 16384)
}

/// `NxM` interleaving pattern: N columns by M rows, both in 1..=64.
pub fn parse_pattern(s: &str) -> std::result::Result<(u32, u32), String> {
    parse_pair(s, "NxM", 64)
}

fn parse_positive_f32(s: &str) -> std::result::Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("expected a positive finite number, got '{s}'")),
    }
}

/// How final.png is exposed (EXR outputs are never affected).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Exposure {
    Auto,
    Fixed(f32),
}

fn parse_exposure(s: &str) -> std::result::Result<Exposure, String> {
    if s == "auto" {
        Ok(Exposure::Auto)
    } else {
        parse_positive_f32(s).map(Exposure::Fixed).map_err(|e| format!("{e} or 'auto'"))
    }
}

fn parse_nonneg_f32(s: &str) -> std::result::Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("expected a finite number ≥ 0, got '{s}'")),
    }
}

/// Device and validation options shared by every GPU command.
#[derive(Args, Debug, Clone)]
pub struct GpuArgs {
    /// Vulkan device: a substring of its name or its index (default: discrete, else integrated, else CPU).
    #[arg(long)]
    pub device: Option<String>,
    /// Load VK_LAYER_KHRONOS_validation (an error if it is not installed); off by default.
    #[arg(long)]
    pub validation: bool,
}

#[derive(Args, Debug, Clone)]
pub struct RenderArgs {
    /// cornell, corner, or a .gltf/.glb path.
    #[arg(long, default_value = "cornell")]
    pub scene: String,
    #[arg(long, value_enum, default_value = "direct")]
    pub technique: Technique,
    /// Number of VPLs (rsm, sii).
    #[arg(long, default_value_t = 256)]
    pub vpls: u32,
    /// Interleaving pattern NxM (N columns by M rows); 1x1 is not interleaved.
    #[arg(long, default_value = "1x1", value_parser = parse_pattern)]
    pub pattern: (u32, u32),
    /// Output resolution.
    #[arg(long, default_value = "1280x768", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Indirect buffer resolution (rsm, sii).
    #[arg(long, default_value = "512x512", value_parser = parse_size)]
    pub indirect_size: (u32, u32),
    /// Reflective shadow map resolution (rsm, sii, exhaustive).
    #[arg(long, default_value = "1280x768", value_parser = parse_size)]
    pub rsm_size: (u32, u32),
    /// Shadow map resolution (square).
    #[arg(long, default_value_t = 2048, value_parser = clap::value_parser!(u32).range(16..=16384))]
    pub shadow_size: u32,
    /// Measured frames K.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..=100000))]
    pub frames: u32,
    /// Warm-up frames W, rendered but not measured.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(0..=100000))]
    pub warmup: u32,
    /// Output folder.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Random seed (sampling patterns).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Directional light DIR[:E] replacing the scene's: x,y,z is the direction the light travels, E the irradiance (scalar or r,g,b; default 3).
    #[arg(long, conflicts_with = "spot")]
    pub sun: Option<String>,
    /// Spot light POS:DIR:ANGLE[:I] replacing the scene's: outer half-angle in degrees, I the intensity (scalar or r,g,b; default 1).
    #[arg(long)]
    pub spot: Option<String>,
    /// Point light POS[:I] replacing the scene's: I the radiant intensity (scalar or r,g,b; default 1).
    #[arg(long, conflicts_with_all = ["sun", "spot"])]
    pub point: Option<String>,
    /// Camera EYE:TARGET[:FOV] replacing the scene's: vertical field of view in degrees (default 45).
    #[arg(long)]
    pub camera: Option<String>,
    /// Multiplier on radiance before the tone map, or auto: the 95th percentile of directly lit radiance maps to 0.8.
    #[arg(long, default_value = "auto", value_parser = parse_exposure)]
    pub exposure: Exposure,
    /// Shadow lookup offset along the surface normal, in shadow-map texels.
    #[arg(long, default_value_t = 1.5, value_parser = parse_nonneg_f32)]
    pub shadow_normal_offset: f32,
    #[command(flatten)]
    pub gpu: GpuArgs,
}

impl RenderArgs {
    /// Parses `vplab render ARGS…` (for the default job and tests).
    pub fn parse_args(args: &[&str]) -> std::result::Result<RenderArgs, clap::Error> {
        let argv = ["vplab", "render"].iter().chain(args.iter());
        match Cli::try_parse_from(argv)?.command {
            Some(Command::Render(r)) => Ok(r),
            _ => unreachable!("the render subcommand was given"),
        }
    }

    /// Checks what clap cannot: the technique is one that exists.
    pub fn check(&self) -> Result<()> {
        if self.technique != Technique::Direct {
            return Err(Error::Unsupported(format!(
                "--technique {} is not implemented yet (only direct is); see the open issues",
                self.technique.name()
            )));
        }
        Ok(())
    }
}

#[derive(Args, Debug, Clone)]
pub struct BenchArgs {
    #[arg(long, default_value = "quick")]
    pub preset: String,
    #[arg(long, default_value = "cornell")]
    pub scene: String,
    #[arg(long, default_value = "vplab-report")]
    pub out: PathBuf,
}

#[derive(Args, Debug, Clone)]
pub struct CompareArgs {
    pub a: PathBuf,
    pub b: PathBuf,
}

#[derive(Args, Debug, Clone)]
pub struct ViewArgs {
    #[arg(long, default_value = "cornell")]
    pub scene: String,
    #[arg(long, value_enum, default_value = "direct")]
    pub technique: Technique,
    #[arg(long)]
    pub frames: Option<u32>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_and_patterns() {
        assert_eq!(parse_size("1280x768"), Ok((1280, 768)));
        assert!(parse_size("0x5").is_err() && parse_size("12").is_err() && parse_size("20000x1").is_err());
        assert_eq!(parse_pattern("3x5"), Ok((3, 5)));
        assert!(parse_pattern("0x1").is_err());
    }

    #[test]
    fn cli_definition_is_consistent() {
        use clap::CommandFactory;
        Cli::command().debug_assert();
    }
}

//! What a bench measures: the preset's sizes, frame counts and grid of
//! configurations (SPEC §7), as overridden on the command line.
use crate::domain::{BenchJob, Preset, RenderJob, RenderParser, Technique};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// One configuration of the grid: a technique at a VPL count and pattern.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Config {
    pub technique: Technique,
    pub vpls: u32,
    pub pattern: (u32, u32),
}

impl Config {
    /// The file-name-safe identifier: `rsm-1024-8x8`.
    pub fn id(&self) -> String {
        format!("{}-{}-{}", self.technique.name(), self.vpls, self.pattern_name())
    }

    pub fn pattern_name(&self) -> String {
        format!("{}x{}", self.pattern.0, self.pattern.1)
    }

    pub fn interleaved(&self) -> bool {
        self.pattern != (1, 1)
    }

    /// The same technique and VPL count not interleaved: what the thesis'
    /// SSD compares against.
    pub fn baseline(&self) -> Config {
        Config { pattern: (1, 1), ..*self }
    }

    /// How long it takes relative to others, for the progress bar's ETA: a
    /// fixed part plus the lighting, which interleaving divides by N·M (fit
    /// to the thesis-size run of issue 5: 1x1 ≈ 1.6 s, 8x8 ≈ 0.15 s at 1024
    /// VPLs, in milliseconds).
    pub fn cost(&self) -> u64 {
        let sub_buffers = (self.pattern.0 * self.pattern.1) as u64;
        100 + self.vpls as u64 * 3 / 2 / sub_buffers
    }
}

/// Everything that decides a bench's numbers; a folder holds one plan, and
/// resuming requires the same.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    pub preset: Preset,
    pub scene: String,
    /// FNV-1a of the scene file ("builtin" for cornell and corner): an
    /// edited file, or a relative path resumed from elsewhere, is another scene.
    #[serde(default)]
    pub scene_hash: String,
    /// Whether the validation layer runs (it slows every stage).
    #[serde(default)]
    pub validation: bool,
    /// Whether RenderDoc is loaded (`--renderdoc-capture`: its hooks slow
    /// every call, so its rows are not comparable with others).
    #[serde(default)]
    pub renderdoc: bool,
    /// Whether every render serialises its stages (`--serialize-stages`: a
    /// full barrier before each; spans are then each stage's own cost).
    #[serde(default)]
    pub serialize_stages: bool,
    pub size: (u32, u32),
    pub indirect_size: (u32, u32),
    pub rsm_size: (u32, u32),
    pub frames: u32,
    pub warmup: u32,
    pub seed: u64,
    pub techniques: Vec<Technique>,
    pub vpls: Vec<u32>,
    pub patterns: Vec<(u32, u32)>,
    /// `vplab render` options given after `--`, added to every configuration.
    #[serde(default)]
    pub render_options: Vec<String>,
    /// Whether every row is also measured against the ground truth.
    #[serde(default = "yes")]
    pub groundtruth: bool,
}

fn yes() -> bool {
    true
}

pub const THESIS_VPLS: [u32; 6] = [64, 128, 256, 512, 768, 1024];
pub const THESIS_PATTERNS: [(u32, u32); 5] = [(1, 1), (2, 2), (2, 4), (4, 4), (8, 8)];

impl Plan {
    pub fn new(args: &BenchJob) -> Result<Plan> {
        let (size, indirect_size, rsm_size, frames, warmup) = match args.preset {
            Preset::Thesis => ((1280, 768), (512, 512), (1280, 768), 10, 3),
            Preset::Quick => ((480, 288), (192, 192), (480, 288), 5, 2),
        };
        let techniques = args.techniques.clone().unwrap_or(vec![Technique::Rsm, Technique::Sii]);
        if let Some(t) = techniques.iter().find(|t| !matches!(t, Technique::Rsm | Technique::Sii)) {
            return Err(Error::arg(
                "--techniques",
                format!("the bench compares rsm and sii (exhaustive is its reference), not {}", t.name()),
            ));
        }
        let plan = Plan {
            preset: args.preset,
            scene: args.scene.clone(),
            scene_hash: scene_hash(&args.scene)?,
            validation: args.gpu.validation,
            renderdoc: args.gpu.renderdoc_capture.is_some(),
            serialize_stages: args.gpu.serialize_stages,
            size: args.size.unwrap_or(size),
            indirect_size: args.indirect_size.unwrap_or(indirect_size),
            rsm_size: args.rsm_size.unwrap_or(rsm_size),
            frames: args.frames.unwrap_or(frames),
            warmup: args.warmup.unwrap_or(warmup),
            seed: args.seed,
            techniques: dedup(techniques),
            vpls: dedup(args.vpls.clone().unwrap_or(THESIS_VPLS.to_vec())),
            patterns: dedup(args.patterns.clone().unwrap_or(THESIS_PATTERNS.to_vec())),
            render_options: args.render_options.clone(),
            groundtruth: args.groundtruth,
        };
        if let Some(o) = plan.render_options.iter().find(|o| {
            ["--renderdoc-capture", "--renderdoc-out", "--device", "--validation", "--serialize-stages"]
                .contains(&o.split('=').next().unwrap_or(""))
        }) {
            return Err(Error::arg(
                "-- (render options)",
                format!("{o} is a bench option: give it before --, and it applies to every configuration"),
            ));
        }
        let (frames, warmup) = (plan.frames, plan.warmup);
        let said = |n| format!("each configuration renders {n} ({warmup} warm-up + {frames})");
        args.gpu.check_capture(Some(frames + warmup), said, false)?;
        plan.reference_job(args.parse)?.check()?;
        if plan.groundtruth {
            plan.groundtruth_job(args.parse)?.check()?;
        }
        for c in plan.configs() {
            // Every configuration must be one `render` accepts (e.g. enough
            // VPLs for the pattern's sub-buffers): say so before any work.
            plan.render_job(&c, plan.frames, plan.warmup, args.parse)?.check()?;
        }
        Ok(plan)
    }

    /// The patterns in run and report order: 1x1 first, then by sub-buffer
    /// count (N·M), as given among equals.
    pub fn patterns(&self) -> Vec<(u32, u32)> {
        let mut patterns = self.patterns.clone();
        patterns.sort_by_key(|&(n, m)| if (n, m) == (1, 1) { 0 } else { n * m });
        patterns
    }

    /// The grid in run order: technique, then VPL count, then pattern.
    pub fn configs(&self) -> Vec<Config> {
        let mut out = Vec::new();
        for &technique in &self.techniques {
            for &vpls in &self.vpls {
                for pattern in self.patterns() {
                    out.push(Config { technique, vpls, pattern });
                }
            }
        }
        out
    }

    /// The `vplab render` arguments that measure `c`: a row of the bench
    /// can be reproduced on its own with them.
    pub fn render_argv(&self, c: &Config, frames: u32, warmup: u32) -> Vec<String> {
        let size = |s: (u32, u32)| format!("{}x{}", s.0, s.1);
        [
            "--scene",
            &self.scene,
            "--technique",
            c.technique.name(),
            "--vpls",
            &c.vpls.to_string(),
            "--pattern",
            &c.pattern_name(),
            "--size",
            &size(self.size),
            "--indirect-size",
            &size(self.indirect_size),
            "--rsm-size",
            &size(self.rsm_size),
            "--frames",
            &frames.to_string(),
            "--warmup",
            &warmup.to_string(),
            "--seed",
            &self.seed.to_string(),
            // Tone mapping does not touch the indirect image; a fixed
            // exposure skips the auto-exposure read-back.
            "--exposure",
            "1",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain(self.serialize_stages.then(|| "--serialize-stages".to_string()))
        .chain(self.render_options.iter().cloned())
        .collect()
    }

    /// The job that measures `c`: its command line, parsed by `parse`.
    pub fn render_job(&self, c: &Config, frames: u32, warmup: u32, parse: RenderParser) -> Result<RenderJob> {
        parse(&self.render_argv(c, frames, warmup))
    }

    /// The exhaustive reference's arguments: every RSM texel a VPL, one frame.
    pub fn reference_argv(&self) -> Vec<String> {
        let mut argv = self.render_argv(&Self::REFERENCE, 1, 0);
        // `--vpls` means nothing to exhaustive: leave it out of the record.
        let i = argv.iter().position(|a| a == "--vpls").expect("render_argv names --vpls");
        argv.drain(i..i + 2);
        argv
    }

    /// The reference as a configuration (for messages and argument parsing).
    pub const REFERENCE: Config = Config { technique: Technique::Exhaustive, vpls: 1, pattern: (1, 1) };
    /// The ground truth as a configuration (for messages).
    pub const GROUNDTRUTH: Config = Config { technique: Technique::Groundtruth, vpls: 1, pattern: (1, 1) };

    pub fn reference_job(&self, parse: RenderParser) -> Result<RenderJob> {
        parse(&self.reference_argv())
    }

    /// The ground truth's arguments: one bounce with visibility at the
    /// output's pixels (its own frames: --spp and --target-error, from the
    /// render options or `render`'s defaults).
    pub fn groundtruth_argv(&self) -> Vec<String> {
        let mut argv = self.render_argv(&Self::GROUNDTRUTH, 1, 0);
        for flag in ["--vpls", "--pattern", "--frames", "--warmup", "--indirect-size", "--rsm-size"] {
            let i = argv.iter().position(|a| a == flag).expect("render_argv names it");
            argv.drain(i..i + 2);
        }
        argv
    }

    pub fn groundtruth_job(&self, parse: RenderParser) -> Result<RenderJob> {
        parse(&self.groundtruth_argv())
    }
}

/// FNV-1a of a scene file's bytes, "builtin" for the built-in scenes.
fn scene_hash(scene: &str) -> Result<String> {
    if crate::scene::Scene::BUILTIN.contains(&scene) {
        return Ok("builtin".into());
    }
    let bytes = crate::input::read_regular(std::path::Path::new(scene), crate::input::MAX_FILE_BYTES)
        .map_err(|e| Error::scene(scene, e.to_string()))?;
    Ok(super::row::hash_bytes(&bytes))
}

/// `v` without repeats, in first-seen order.
pub fn dedup<T: PartialEq + Clone>(v: Vec<T>) -> Vec<T> {
    let mut out: Vec<T> = Vec::new();
    for x in v {
        if !out.contains(&x) {
            out.push(x);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn costs_follow_the_lighting() {
        let c = |vpls, pattern| Config { technique: Technique::Rsm, vpls, pattern }.cost();
        assert!(c(1024, (1, 1)) > 8 * c(1024, (8, 8)));
        assert!(c(64, (1, 1)) < c(1024, (1, 1)));
    }
}

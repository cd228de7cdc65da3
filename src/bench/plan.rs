//! What a bench measures: the preset's sizes, frame counts and grid of
//! configurations (SPEC §7), as overridden on the command line.
use crate::domain::{BenchJob, Choice, Preset, RenderJob, RenderParser, Technique, VplVisibility};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// One configuration of the grid: a technique at a VPL count, pattern and
/// VPL visibility.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Config {
    pub technique: Technique,
    pub vpls: u32,
    pub pattern: (u32, u32),
    /// VPL-to-receiver visibility (`--vpl-visibility`); none in the rows
    /// and plans of benches from before it existed.
    #[serde(default = "no_visibility")]
    pub visibility: VplVisibility,
}

fn no_visibility() -> VplVisibility {
    VplVisibility::None
}

/// A configuration, for constants.
pub const fn config(technique: Technique, vpls: u32, pattern: (u32, u32), visibility: VplVisibility) -> Config {
    Config { technique, vpls, pattern, visibility }
}

impl Config {
    /// The file-name-safe identifier: `rsm-1024-8x8`, and the visibility
    /// when there is one: `sii-1024-8x8-rays`.
    pub fn id(&self) -> String {
        let id = format!("{}-{}-{}", self.technique.name(), self.vpls, self.pattern_name());
        match self.visibility {
            VplVisibility::None => id,
            v => format!("{id}-{}", v.name()),
        }
    }

    /// Whether VPLs are occluded (`rays` or `ism`): a row of the report's
    /// visibility section rather than of the thesis' grid.
    pub fn has_visibility(&self) -> bool {
        self.visibility != VplVisibility::None
    }

    /// The same configuration without visibility: what a visibility row's
    /// cost and error are measured against.
    pub fn without_visibility(&self) -> Config {
        Config { visibility: VplVisibility::None, ..*self }
    }

    pub fn pattern_name(&self) -> String {
        format!("{}x{}", self.pattern.0, self.pattern.1)
    }

    pub fn interleaved(&self) -> bool {
        self.pattern != (1, 1)
    }

    /// The same technique, VPL count and visibility not interleaved: what
    /// the thesis' SSD compares against.
    pub fn baseline(&self) -> Config {
        Config { pattern: (1, 1), ..*self }
    }

    /// How long it takes relative to others, for the progress bar's ETA: a
    /// fixed part plus the lighting, which interleaving divides by N·M (fit
    /// to the thesis-size run of issue 5: 1x1 ≈ 1.6 s, 8x8 ≈ 0.15 s at 1024
    /// VPLs, in milliseconds); shadow rays make the lighting about twice
    /// as dear (at 1024 VPLs 1x1 on lavapipe since issue 39: 1.8× RSM's,
    /// 2.1× SII's), imperfect shadow maps add a stage of VPLs × points.
    pub fn cost(&self) -> u64 {
        let sub_buffers = (self.pattern.0 * self.pattern.1) as u64;
        let lighting = self.vpls as u64 * 3 / 2 / sub_buffers;
        match self.visibility {
            VplVisibility::None => 100 + lighting,
            VplVisibility::Rays => 100 + 2 * lighting,
            VplVisibility::Ism => 100 + lighting + self.vpls as u64 / 2,
        }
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
    /// The visibility axis (`--visibilities`): the grid at each; ism only
    /// for sii (rsm has no imperfect shadow maps).
    #[serde(default = "only_none")]
    pub visibilities: Vec<VplVisibility>,
    /// Configurations besides the grid: the preset's visibility rows
    /// (`PRESET_VISIBILITY_ROWS`) and coherent twin (`PRESET_COHERENT_ROWS`),
    /// when the grid is the preset's and no `--visibilities` was given.
    #[serde(default)]
    pub extra: Vec<Config>,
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

fn only_none() -> Vec<VplVisibility> {
    vec![VplVisibility::None]
}

pub const THESIS_VPLS: [u32; 6] = [64, 128, 256, 512, 768, 1024];
pub const THESIS_PATTERNS: [(u32, u32); 5] = [(1, 1), (2, 2), (2, 4), (4, 4), (8, 8)];

/// The presets' visibility rows: measured besides the grid (which has no
/// visibility) when neither `--visibilities`, `--vpls` nor `--patterns` is
/// given, so that the report shows the bias visibility removes and what it
/// costs. Each is compared with the same configuration without visibility
/// (in the grid) and with its own 1x1 where that is listed here too (a 1x1
/// with shadow rays at 1024 VPLs takes 2.3 s a frame (SII) and 1.2 s (RSM)
/// on lavapipe at the quick preset's sizes since issue 39, 24 s before).
/// Rows of a technique the plan leaves out (`--techniques`) are left out.
pub const PRESET_VISIBILITY_ROWS: &[Config] = {
    use Technique::{Rsm, Sii};
    use VplVisibility::{Ism, Rays};
    &[
        config(Rsm, 1024, (8, 8), Rays),
        config(Sii, 1024, (8, 8), Rays),
        config(Sii, 1024, (8, 8), Ism),
        config(Sii, 1024, (1, 1), Ism),
        config(Sii, 256, (1, 1), Rays),
        config(Rsm, 256, (8, 8), Rays),
        config(Sii, 1024, (1, 1), Rays),
        config(Rsm, 1024, (1, 1), Rays),
    ]
};

/// The presets' coherent twin of the interleaved gather: RSM at 1x1 with
/// the samples per pixel of 1024 VPLs at 8x8 (1024 / 64), measured besides
/// the grid under the same conditions as `PRESET_VISIBILITY_ROWS`, for the
/// Goals' "interleaved gather ≤ 1.1× the same samples coherently".
pub const PRESET_COHERENT_ROWS: &[Config] = &[config(Technique::Rsm, 16, (1, 1), VplVisibility::None)];

/// Whether `v` applies to `t`: imperfect shadow maps are SII's only.
pub fn visibility_applies(t: Technique, v: VplVisibility) -> bool {
    v != VplVisibility::Ism || t == Technique::Sii
}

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
        let asked_visibilities = asked_visibilities(args);
        let visibilities = dedup(asked_visibilities.clone().unwrap_or(only_none()));
        let techniques = dedup(techniques);
        if let Some(&t) = techniques.iter().find(|&&t| !visibilities.iter().any(|&v| visibility_applies(t, v))) {
            return Err(Error::arg(
                "--visibilities",
                format!(
                    "{} has none of them: ism (imperfect shadow maps) is sii's only; add none or rays, or give --techniques sii",
                    t.name()
                ),
            ));
        }
        let preset_grid = asked_visibilities.is_none() && args.vpls.is_none() && args.patterns.is_none();
        let extra = if preset_grid {
            PRESET_VISIBILITY_ROWS
                .iter()
                .chain(PRESET_COHERENT_ROWS)
                .copied()
                .filter(|c| techniques.contains(&c.technique))
                .collect()
        } else {
            Vec::new()
        };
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
            techniques,
            vpls: dedup(args.vpls.clone().unwrap_or(THESIS_VPLS.to_vec())),
            patterns: dedup(args.patterns.clone().unwrap_or(THESIS_PATTERNS.to_vec())),
            visibilities,
            extra,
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
        if plan.render_options.iter().any(|o| o.split('=').next() == Some("--vpl-visibility")) {
            return Err(Error::arg(
                "-- (render options)",
                "--vpl-visibility is the bench's --visibilities (a list, like --vpls): the reference and the ground truth keep theirs",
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

    /// Every configuration in run order: the grid by technique, VPL count,
    /// visibility (those that apply to the technique), then pattern (so
    /// that each group's 1x1 comes before the patterns compared with it);
    /// then the extra rows not in the grid, each 1x1 before its patterns.
    pub fn configs(&self) -> Vec<Config> {
        let mut out = Vec::new();
        for &technique in &self.techniques {
            for &vpls in &self.vpls {
                for &visibility in self.visibilities.iter().filter(|&&v| visibility_applies(technique, v)) {
                    for pattern in self.patterns() {
                        out.push(Config { technique, vpls, pattern, visibility });
                    }
                }
            }
        }
        let mut extra: Vec<Config> = self.extra.iter().copied().filter(|c| !out.contains(c)).collect();
        let rank = |c: &Config| {
            let t = self.techniques.iter().position(|&t| t == c.technique).unwrap_or(usize::MAX);
            let v = VplVisibility::ALL.iter().position(|&v| v == c.visibility).unwrap_or(usize::MAX);
            let p = if c.interleaved() { c.pattern.0 * c.pattern.1 } else { 0 };
            (t, c.vpls, v, p)
        };
        extra.sort_by_key(rank);
        out.extend(dedup(extra));
        out
    }

    /// The `vplab render` arguments that measure `c`: a row of the bench
    /// can be reproduced on its own with them.
    pub fn render_argv(&self, c: &Config, frames: u32, warmup: u32) -> Vec<String> {
        let size = |s: (u32, u32)| format!("{}x{}", s.0, s.1);
        ["--scene", &self.scene, "--technique", c.technique.name(), "--vpls", &c.vpls.to_string(), "--pattern", &c.pattern_name()]
            .into_iter()
            .chain(c.has_visibility().then_some(["--vpl-visibility", c.visibility.name()]).into_iter().flatten())
            .chain([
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
            ])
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
    pub const REFERENCE: Config = config(Technique::Exhaustive, 1, (1, 1), VplVisibility::None);
    /// The ground truth as a configuration (for messages).
    pub const GROUNDTRUTH: Config = config(Technique::Groundtruth, 1, (1, 1), VplVisibility::None);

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

/// The visibilities `--visibilities` asks for (None: the preset's, none
/// alone, with `PRESET_VISIBILITY_ROWS` besides).
fn asked_visibilities(args: &BenchJob) -> Option<Vec<VplVisibility>> {
    args.visibilities.clone()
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

    use VplVisibility::{Ism, Rays};

    #[test]
    fn costs_follow_the_lighting() {
        let c = |vpls, pattern| config(Technique::Rsm, vpls, pattern, VplVisibility::None).cost();
        assert!(c(1024, (1, 1)) > 8 * c(1024, (8, 8)));
        assert!(c(64, (1, 1)) < c(1024, (1, 1)));
        // Shadow rays make the lighting dearer.
        assert!(config(Technique::Rsm, 1024, (1, 1), Rays).cost() > 3 * c(1024, (1, 1)) / 2);
    }

    fn plan_of(args: &[&str]) -> Result<Plan> {
        Plan::new(&crate::cli::BenchArgs::parse_args(args).unwrap().job())
    }

    fn ids(plan: &Plan) -> Vec<String> {
        plan.configs().iter().map(Config::id).collect()
    }

    #[test]
    fn visibility_ids_baselines_and_argv() {
        let none = config(Technique::Sii, 1024, (8, 8), VplVisibility::None);
        let rays = Config { visibility: Rays, ..none };
        // Rows without visibility keep the ids of benches before the axis.
        assert_eq!((none.id(), rays.id()), ("sii-1024-8x8".to_string(), "sii-1024-8x8-rays".to_string()));
        assert_eq!(Config { visibility: Ism, ..none }.id(), "sii-1024-8x8-ism");
        assert_eq!(rays.baseline(), config(Technique::Sii, 1024, (1, 1), Rays));
        assert_eq!(rays.without_visibility(), none);
        // A row and plan of a bench before the axis read back without visibility.
        let old: Config = serde_json::from_str(r#"{"technique":"rsm","vpls":64,"pattern":[2,2]}"#).unwrap();
        assert_eq!(old, config(Technique::Rsm, 64, (2, 2), VplVisibility::None));
        let plan = plan_of(&["--vpls", "64", "--patterns", "1x1"]).unwrap();
        let mut v = serde_json::to_value(&plan).unwrap();
        let o = v.as_object_mut().unwrap();
        assert!(o.remove("visibilities").is_some() && o.remove("extra").is_some());
        assert_eq!(serde_json::from_value::<Plan>(v).unwrap(), plan);

        let plan = plan_of(&["--visibilities", "none,rays", "--vpls", "64", "--patterns", "1x1,8x8"]).unwrap();
        assert_eq!(
            ids(&plan),
            [
                "rsm-64-1x1",
                "rsm-64-8x8",
                "rsm-64-1x1-rays",
                "rsm-64-8x8-rays",
                "sii-64-1x1",
                "sii-64-8x8",
                "sii-64-1x1-rays",
                "sii-64-8x8-rays"
            ]
        );
        let parse = crate::cli::render_job_for_bench;
        for c in plan.configs() {
            let argv = plan.render_argv(&c, 5, 2);
            let at = argv.iter().position(|a| a == "--vpl-visibility");
            assert_eq!(at.map(|i| argv[i + 1].as_str()), c.has_visibility().then_some("rays"), "{}: {argv:?}", c.id());
            assert_eq!(plan.render_job(&c, 5, 2, parse).unwrap().settings.vpl_visibility, c.visibility, "{}", c.id());
        }
        // The reference and the ground truth keep no visibility of VPLs.
        assert!(!plan.reference_argv().iter().chain(&plan.groundtruth_argv()).any(|a| a == "--vpl-visibility"));
    }

    #[test]
    fn ism_is_sii_only_and_preset_rows_come_with_the_preset_grid() {
        let plan = plan_of(&["--visibilities", "ism,none", "--vpls", "64", "--patterns", "1x1"]).unwrap();
        assert_eq!(ids(&plan), ["rsm-64-1x1", "sii-64-1x1-ism", "sii-64-1x1"]);
        let e = plan_of(&["--techniques", "rsm", "--visibilities", "ism"]).unwrap_err().to_string();
        assert!(e.contains("--visibilities") && e.contains("rsm"), "{e}");
        let e = plan_of(&["--vpls", "64", "--", "--vpl-visibility", "rays"]).unwrap_err().to_string();
        assert!(e.contains("--visibilities"), "{e}");

        // The preset's grid: every configuration without visibility, then
        // its visibility rows and the coherent twin, each group's 1x1 first.
        let quick = plan_of(&[]).unwrap();
        let configs = quick.configs();
        assert_eq!(configs.len(), 2 * 6 * 5 + PRESET_VISIBILITY_ROWS.len() + PRESET_COHERENT_ROWS.len());
        assert!(configs[..60].iter().all(|c| !c.has_visibility()));
        assert_eq!(
            ids(&quick)[60..],
            [
                "rsm-16-1x1",
                "rsm-256-8x8-rays",
                "rsm-1024-1x1-rays",
                "rsm-1024-8x8-rays",
                "sii-256-1x1-rays",
                "sii-1024-1x1-rays",
                "sii-1024-8x8-rays",
                "sii-1024-1x1-ism",
                "sii-1024-8x8-ism"
            ]
        );
        assert_eq!(plan_of(&["--preset", "thesis"]).unwrap().configs().len(), configs.len());
        // A grid of one's own, or --visibilities, has no preset rows.
        assert!(plan_of(&["--vpls", "1024"]).unwrap().configs().iter().all(|c| !c.has_visibility()));
        assert_eq!(plan_of(&["--visibilities", "none"]).unwrap().configs().len(), 60);
        let sii = plan_of(&["--techniques", "sii"]).unwrap();
        assert_eq!(sii.configs().iter().filter(|c| c.has_visibility()).count(), 5);
        // The coherent twin is RSM's.
        assert_eq!(sii.configs().len(), 6 * 5 + 5);
    }
}

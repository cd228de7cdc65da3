//! One finished configuration: what results.csv and results.json hold per
//! row, and what `DIR/configs/ID.json` keeps so that a resumed bench never
//! measures it again.
use super::plan::Config;
use crate::metrics::{Metrics, NoisyReferenceMetrics};
use crate::timings::Summary;
use crate::vk::PipelineStats;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct StageRow {
    pub name: String,
    pub ms: Summary,
    /// Pipeline statistics of the stage's last measured frame; none for
    /// compute stages where the device does not count them.
    pub statistics: Option<PipelineStats>,
}

/// One slice of the trace: a stage of the configuration's median frame.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Slice {
    pub name: String,
    /// From the frame's first timestamp.
    pub begin_ms: f64,
    pub dur_ms: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Row {
    pub id: String,
    #[serde(flatten)]
    pub config: Config,
    /// The `vplab render` command that measures this row on its own.
    pub command: String,
    pub device: String,
    pub driver: String,
    pub frames: usize,
    pub warmup: u32,
    /// The whole indirect cost: after `rsm` to the end of `upsample` (SPEC §5).
    pub indirect_ms: Summary,
    /// The thesis' span: after `rsm` to the end of `blur` (or of the
    /// lighting stage, not interleaved), without `upsample` (SPEC §5). Every
    /// comparison with the thesis uses it.
    pub thesis_ms: Summary,
    pub frame_ms: Summary,
    pub stages: Vec<StageRow>,
    /// Against the same technique, VPL count and visibility not
    /// interleaved (the thesis' SSD); all zero for the non-interleaved row
    /// itself; None for a visibility row whose 1x1 the plan does not
    /// measure (`plan::PRESET_VISIBILITY_ROWS`).
    #[serde(default)]
    pub vs_not_interleaved: Option<Metrics>,
    /// Against the exhaustive reference.
    pub vs_exhaustive: Metrics,
    /// Against the ground truth (one bounce with visibility), when the
    /// bench rendered it.
    #[serde(default)]
    pub vs_groundtruth: Option<NoisyReferenceMetrics>,
    pub upsample_recomputed_pixels: Option<f64>,
    /// VPL kernel evaluations per indirect-buffer pixel (the work "N VPLs"
    /// buys): the gather's N, every sample landing on a texel; SII's splat
    /// fragments over the buffer's pixels (one VPL each: below N where
    /// bounded splats skip pixels a VPL barely lights, and counting the
    /// fragments a rasteriser shades at rectangle edges); None where the
    /// device counts no fragments.
    #[serde(default)]
    pub evaluations_per_pixel: Option<f64>,
    /// The shadow rays of `--vpl-visibility rays` (timings.json's
    /// `parameters.visibility.rays`); None for other visibilities.
    #[serde(default)]
    pub visibility_rays: Option<VisibilityRays>,
    /// FNV-1a of the indirect image's float bits: equal images, equal hashes.
    pub indirect_hash: String,
    pub validation_errors: u32,
    pub validation_warnings: u32,
    /// Wall-clock seconds the configuration's render took (all its frames).
    pub render_s: f64,
    pub trace: Vec<Slice>,
}

/// Shadow rays cast in a configuration's last measured frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct VisibilityRays {
    /// By the lighting stage (gather or splat).
    pub lighting: u64,
    /// By the upsample's recomputation.
    pub upsample: u64,
    /// The lighting's rays over the lighting stage's median time.
    pub lighting_rays_per_second: f64,
}

impl VisibilityRays {
    /// From timings.json's `parameters.visibility.rays` (None where absent).
    pub fn from_parameters(parameters: &serde_json::Value) -> Option<VisibilityRays> {
        let rays = &parameters["visibility"]["rays"];
        Some(VisibilityRays {
            lighting: rays["lighting"].as_u64()?,
            upsample: rays["upsample"].as_u64()?,
            lighting_rays_per_second: rays["lighting_rays_per_second"].as_f64()?,
        })
    }

    pub fn total(&self) -> u64 {
        self.lighting + self.upsample
    }
}

impl Row {
    /// "rsm 1024 VPLs 8x8" (and "… rays" with a visibility), for reports and traces.
    pub fn label(&self) -> String {
        let c = &self.config;
        let label = format!("{} {} VPLs {}", c.technique.name(), c.vpls, c.pattern_name());
        if c.has_visibility() {
            format!("{label} {}", c.visibility.name())
        } else {
            label
        }
    }

    pub fn stage(&self, name: &str) -> Option<&StageRow> {
        self.stages.iter().find(|s| s.name == name)
    }

    /// The time of the stage that lights the receivers: the gather, or
    /// SII's splats with their depth pass.
    pub fn lighting_ms(&self) -> f64 {
        ["gather", "splat_depth", "splat"].iter().filter_map(|n| self.stage(n)).map(|s| s.ms.median).sum()
    }
}

/// FNV-1a (64 bits) of the values' bit patterns.
pub fn hash_f32(values: &[f32]) -> String {
    hash_bytes(bytemuck::cast_slice(values))
}

/// FNV-1a (64 bits), as 16 hex digits.
pub fn hash_bytes(bytes: &[u8]) -> String {
    let h = bytes.iter().fold(0xcbf29ce484222325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x100000001b3));
    format!("{h:016x}")
}

/// Stage names in frame order over all rows: each stage a row adds goes
/// after the stage before it in that row.
pub fn stage_order(rows: &[Row]) -> Vec<String> {
    let mut order: Vec<String> = Vec::new();
    for r in rows {
        for (i, s) in r.stages.iter().enumerate() {
            if order.contains(&s.name) {
                continue;
            }
            let at =
                if i == 0 { 0 } else { order.iter().position(|n| *n == r.stages[i - 1].name).map_or(order.len(), |p| p + 1) };
            order.insert(at, s.name.clone());
        }
    }
    order
}

/// A CSV field: numbers as they are, text quoted where it must be.
fn field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn num(v: f64) -> String {
    // Rust prints f64 shortest-exactly; infinite PSNR (identical images) is
    // "inf"; anything else not finite (a ratio over a zero time) is no value.
    if v == f64::INFINITY {
        "inf".into()
    } else if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

/// results.csv: one row per configuration, one column per parameter,
/// metric, span, and stage time and statistic (empty where a row has no
/// such stage). `speedup` is the non-interleaved row's indirect_ms over this
/// one's, `thesis_speedup` the same of thesis_ms.
pub fn to_csv(rows: &[Row]) -> String {
    let stages = stage_order(rows);
    let metric_names = ["ssd", "rmse", "rel_mse", "psnr_db", "flip_mean"];
    let mut header: Vec<String> = [
        "id",
        "technique",
        "vpls",
        "pattern",
        "visibility",
        "device",
        "driver",
        "frames",
        "warmup",
        "indirect_ms_median",
        "indirect_ms_min",
        "indirect_ms_max",
        "thesis_ms_median",
        "thesis_ms_min",
        "thesis_ms_max",
        "frame_ms_median",
        "frame_ms_min",
        "frame_ms_max",
        "speedup",
        "thesis_speedup",
        "lighting_ms",
        "lighting_speedup",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    header.extend(metric_names.iter().map(|m| format!("{m}_vs_1x1")));
    header.extend(metric_names.iter().map(|m| format!("{m}_vs_exhaustive")));
    header.extend(metric_names.iter().map(|m| format!("{m}_vs_groundtruth")));
    header.extend(
        ["mse_vs_groundtruth", "groundtruth_noise_mse", "groundtruth_noise_bar", "rmse_vs_groundtruth_corrected"]
            .map(String::from),
    );
    for s in &stages {
        for col in [
            "ms_median",
            "ms_min",
            "ms_max",
            "vertex_invocations",
            "clipping_primitives",
            "fragment_invocations",
            "compute_invocations",
        ] {
            header.push(format!("{s}_{col}"));
        }
    }
    header.extend(
        [
            "upsample_recomputed_pixels",
            "evaluations_per_pixel",
            "visibility_lighting_rays",
            "visibility_upsample_rays",
            "visibility_lighting_rays_per_second",
            "indirect_hash",
            "validation_errors",
            "render_s",
            "command",
        ]
        .map(String::from),
    );
    let mut out = header.join(",") + "\n";
    for r in rows {
        let base = rows.iter().find(|b| b.config == r.config.baseline());
        let ratio = |f: &dyn Fn(&Row) -> f64| base.map(|b| num(f(b) / f(r))).unwrap_or_default();
        let m = |x: &Metrics| [x.ssd, x.rmse, x.rel_mse, x.psnr_db, x.flip_mean].map(num);
        let mut cells: Vec<String> = vec![
            r.id.clone(),
            r.config.technique.name().into(),
            r.config.vpls.to_string(),
            r.config.pattern_name(),
            r.config.visibility.name().into(),
            field(&r.device),
            field(&r.driver),
            r.frames.to_string(),
            r.warmup.to_string(),
            num(r.indirect_ms.median),
            num(r.indirect_ms.min),
            num(r.indirect_ms.max),
            num(r.thesis_ms.median),
            num(r.thesis_ms.min),
            num(r.thesis_ms.max),
            num(r.frame_ms.median),
            num(r.frame_ms.min),
            num(r.frame_ms.max),
            ratio(&|x| x.indirect_ms.median),
            ratio(&|x| x.thesis_ms.median),
            num(r.lighting_ms()),
            ratio(&|x| x.lighting_ms()),
        ];
        match &r.vs_not_interleaved {
            Some(x) => cells.extend(m(x)),
            None => cells.extend(std::iter::repeat_n(String::new(), metric_names.len())),
        }
        cells.extend(m(&r.vs_exhaustive));
        match &r.vs_groundtruth {
            Some(g) => {
                cells.extend(m(&g.metrics));
                cells.extend([g.mse, g.noise_mse, g.noise_bar, g.rmse_corrected].map(num));
            }
            None => cells.extend(std::iter::repeat_n(String::new(), metric_names.len() + 4)),
        }
        for s in &stages {
            match r.stage(s) {
                Some(st) => {
                    cells.extend([num(st.ms.median), num(st.ms.min), num(st.ms.max)]);
                    let stat = |f: &dyn Fn(&PipelineStats) -> u64| st.statistics.map(|p| f(&p).to_string()).unwrap_or_default();
                    cells.push(stat(&|p| p.vertex_shader_invocations));
                    cells.push(stat(&|p| p.clipping_primitives));
                    cells.push(stat(&|p| p.fragment_shader_invocations));
                    cells.push(stat(&|p| p.compute_shader_invocations));
                }
                None => cells.extend(std::iter::repeat_n(String::new(), 7)),
            }
        }
        cells.push(r.upsample_recomputed_pixels.map(num).unwrap_or_default());
        cells.push(r.evaluations_per_pixel.map(num).unwrap_or_default());
        let rays = r.visibility_rays;
        cells.push(rays.map(|v| v.lighting.to_string()).unwrap_or_default());
        cells.push(rays.map(|v| v.upsample.to_string()).unwrap_or_default());
        cells.push(rays.map(|v| num(v.lighting_rays_per_second)).unwrap_or_default());
        cells.push(r.indirect_hash.clone());
        cells.push(r.validation_errors.to_string());
        cells.push(format!("{:.3}", r.render_s));
        cells.push(field(&r.command));
        out += &(cells.join(",") + "\n");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_fields_and_hashes() {
        assert_eq!(field("a,b"), "\"a,b\"");
        assert_eq!(field("say \"x\""), "\"say \"\"x\"\"\"");
        assert_eq!(num(f64::INFINITY), "inf");
        assert_eq!(num(0.25), "0.25");
        assert_eq!(num(f64::NAN), "");
        assert_eq!(num(f64::NEG_INFINITY), "");
        assert_eq!(hash_f32(&[]), "cbf29ce484222325");
        assert_ne!(hash_f32(&[0.0]), hash_f32(&[-0.0]));
    }
}

//! report.md: the bench's answer in prose and tables, next to the thesis'
//! figures (SPEC §8): speed-up ratios and error trends, where they agree and
//! where they differ, the fastest configuration under a few error budgets,
//! and the Pareto front of speed against error.
use super::charts::Chart;
use super::plan::Plan;
use super::row::{stage_order, Row};
use super::Reference;
use crate::domain::Technique;
use crate::vk::DeviceInfo;
use std::fmt::Write as _;

mod answer;
pub mod goals;
mod groundtruth;
pub mod thesis;
mod visibility;

use groundtruth::groundtruth_section;
pub use groundtruth::pareto_front_groundtruth;
use thesis::comparisons;

pub struct BenchInfo<'a> {
    pub plan: &'a Plan,
    pub device: &'a DeviceInfo,
    pub reference: &'a Reference,
    /// The ground truth, when the bench renders it.
    pub groundtruth: Option<&'a super::GroundTruth>,
    pub complete: bool,
    /// Runs of this bench that measured something (resumes count), and the wall time of all.
    pub runs: usize,
    pub total_wall_s: f64,
}

/// Indices of the rows on the Pareto front of (indirect time, mean FLIP),
/// by increasing time.
pub fn pareto_front(rows: &[Row]) -> Vec<usize> {
    pareto(&rows.iter().map(|r| (r.indirect_ms.median, r.vs_exhaustive.flip_mean)).collect::<Vec<_>>())
}

/// Four significant digits in scientific notation.
pub(super) fn sci(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3e}")
    } else {
        "–".into()
    }
}

/// The points (cost, error) that no other point beats in one and matches
/// or beats in the other, by increasing cost (ties: the first of equal points).
pub fn pareto(points: &[(f64, f64)]) -> Vec<usize> {
    let dominated = |i: usize| {
        let (t, e) = points[i];
        points.iter().enumerate().any(|(j, &(to, eo))| to <= t && eo <= e && (to < t || eo < e || j < i))
    };
    let mut front: Vec<usize> = (0..points.len()).filter(|&i| !dominated(i)).collect();
    front.sort_by(|&a, &b| points[a].0.total_cmp(&points[b].0));
    front
}

/// The row of technique `t` at `vpls` VPLs and `pattern`, without visibility.
pub(super) fn find<'a>(rows: &'a [Row], t: Technique, vpls: u32, pattern: &str) -> Option<&'a Row> {
    rows.iter().find(|r| {
        r.config.technique == t && r.config.vpls == vpls && r.config.pattern_name() == pattern && !r.config.has_visibility()
    })
}

pub(super) fn opt(v: Option<f64>, digits: usize) -> String {
    v.filter(|x| x.is_finite()).map(|x| format!("{x:.digits$}")).unwrap_or_else(|| "–".into())
}

/// A large number with thousands separators, as the thesis prints its SSDs.
pub(super) fn big(v: Option<f64>) -> String {
    let Some(v) = v.filter(|x| x.is_finite()) else { return "–".into() };
    if v < 100.0 {
        return format!("{v:.1}");
    }
    let s = format!("{:.0}", v);
    let mut out = String::new();
    for (i, ch) in s.chars().enumerate() {
        if i > 0 && (s.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(ch);
    }
    out
}

pub fn markdown(info: &BenchInfo, all: &[Row], charts: &[Chart], montage: Option<&str>) -> String {
    let plan = info.plan;
    let d = info.device;
    let mut s = String::new();
    // The thesis' grid: every section but the visibility one (and the
    // stage table) is about the rows without visibility, which the thesis
    // measured; a visibility row against exhaustive (which has none) would
    // count the bias it removes as error.
    let plain: Vec<Row> = all.iter().filter(|r| !r.config.has_visibility()).cloned().collect();
    let rows = &plain[..];
    let total = plan.configs().len();
    let _ = writeln!(s, "# vplab bench: {} preset on {}\n", plan.preset.name(), plan.scene);
    // The answer first (at most five lines), then the method, then the tables.
    {
        let patterns: Vec<String> = plan.patterns().iter().map(|p| format!("{}x{}", p.0, p.1)).collect();
        let max_vpls = plan.vpls.iter().copied().max().unwrap_or(0);
        for line in answer::answer(rows, &plan.techniques, &patterns, max_vpls, info.groundtruth, d) {
            let _ = writeln!(s, "- {line}");
        }
        let _ = writeln!(s, "\n## Method\n");
    }
    if !info.complete {
        let _ = writeln!(
            s,
            "**Partial: {} of {total} configurations.** Run the same command again (same `--out`) to measure the rest; finished configurations are kept.\n",
            all.len()
        );
    }
    let _ = writeln!(
        s,
        "- Device: {} ({}, driver {} {}, Vulkan {}){}.",
        d.name,
        d.device_type,
        d.driver_name,
        d.driver_info,
        d.vulkan_version,
        if d.validation { ", validation on" } else { "" }
    );
    if plan.renderdoc {
        let _ = writeln!(s, "- RenderDoc was loaded (`--renderdoc-capture`): its hooks add CPU overhead to every call, so these times are not representative.");
    }
    let _ = writeln!(
        s,
        "- Sizes: screen {}x{}, indirect buffer {}x{}, RSM {}x{}. Every configuration: {} measured frames after {} warm-up; times are medians (min–max in results.csv) of GPU timestamps.",
        plan.size.0, plan.size.1, plan.indirect_size.0, plan.indirect_size.1, plan.rsm_size.0, plan.rsm_size.1, plan.frames, plan.warmup
    );
    let _ = writeln!(
        s,
        "- Two spans (SPEC §5): `thesis_ms` runs from the first stage after `rsm` to the end of `blur` (of the lighting stage when not interleaved), without `upsample`: VPL selection, split, lighting, merge, discontinuity and blur, the span the thesis timed, which every comparison with the thesis uses. `indirect_ms` is the same plus `upsample`, the whole cost of the indirect light, shown beside it."
    );
    let _ = writeln!(
        s,
        "- Stage times{}: {}.",
        if plan.serialize_stages { " (`--serialize-stages`)" } else { "" },
        crate::render::stage_timing(plan.serialize_stages)
    );
    let _ = writeln!(
        s,
        "- Errors: SSD (the thesis' metric) against the same technique not interleaved; RMSE, relMSE, PSNR and mean FLIP against the exhaustive reference (every RSM texel a VPL, {} s to render). SSD, PSNR and FLIP are on the displayed image: exposure {:.4} (maps the reference's 99th-percentile luminance to 1), clamped to [0, 1].",
        opt(Some(info.reference.render_s), 1),
        info.reference.exposure
    );
    let work = |technique: Technique| {
        rows.iter()
            .filter(|r| r.config.technique == technique && !r.config.interleaved())
            .filter_map(|r| r.evaluations_per_pixel.map(|e| format!("{} at {}", opt(Some(e), 0), r.config.vpls)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let _ = writeln!(
        s,
        "- Work per pixel (`evaluations_per_pixel` in results.csv): the RSM gather evaluates N samples per receiver, every one on a texel of the map; SII evaluates one VPL per splat fragment ({}; splat fragments over the buffer's pixels, below N where bounded splats skip pixels a VPL barely lights).",
        match work(Technique::Sii) {
            w if w.is_empty() => "not counted on this device".to_string(),
            w => format!("not interleaved: {w} VPLs"),
        }
    );
    let render_s: f64 = all.iter().map(|r| r.render_s).sum();
    let _ = writeln!(
        s,
        "- Wall time: {:.0} s in all ({}): the reference {} s, the configurations' renders {:.0} s, their metrics and files the rest.",
        info.total_wall_s,
        if info.runs > 1 { format!("{} runs: the bench was resumed", info.runs) } else { "one run".to_string() },
        opt(Some(info.reference.render_s), 0),
        render_s
    );
    if d.is_cpu() {
        let _ = writeln!(
            s,
            "- **{} is a CPU driver**: its timestamps measure CPU execution. Compare ratios between configurations of this run, not absolute times with a GPU's.",
            d.name
        );
    }
    let _ = writeln!(s);
    lights_section(&mut s, plan, &info.reference.lights, &info.reference.emitters);

    goals::goals_section(&mut s, plan, rows, info.runs);

    let techniques: Vec<Technique> = plan.techniques.clone();
    let patterns: Vec<String> = plan.patterns().iter().map(|p| format!("{}x{}", p.0, p.1)).collect();
    let max_vpls = plan.vpls.iter().copied().max().unwrap_or(0);
    let min_vpls = plan.vpls.iter().copied().min().unwrap_or(0);
    let thesis_sizes = plan.size == (1280, 768) && plan.indirect_size == (512, 512) && plan.rsm_size == (1280, 768);

    // The thesis-style table at the largest VPL count.
    let _ = writeln!(s, "## At {max_vpls} VPLs: time and SSD, with the thesis'\n");
    let _ = writeln!(
        s,
        "Ratio = thesis_ms / thesis_ms not interleaved (the thesis' 1x1 → 8x8 time ratio: smaller is faster); indirect_ms and its ratio (with the upsample) beside it. Lighting = `gather` (RSM) or `splat_depth` + `splat` (SII).{}\n",
        if thesis_sizes {
            String::new()
        } else {
            format!(
                " This bench is not at the thesis' sizes: compare trends only (SSD sums over pixels, so at {}x{} it is on about {:.2}× the thesis' scale).",
                plan.size.0,
                plan.size.1,
                (plan.size.0 * plan.size.1) as f64 / (1280.0 * 768.0)
            )
        }
    );
    let _ = writeln!(s, "| technique | pattern | thesis_ms | ratio | thesis ratio | indirect_ms (ratio) | lighting ms | SSD vs 1x1 | thesis SSD | RMSE vs exhaustive | mean FLIP |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|");
    for &t in &techniques {
        let base = find(rows, t, max_vpls, "1x1");
        for p in &patterns {
            let r = find(rows, t, max_vpls, p);
            let ratio = r.zip(base).map(|(r, b)| r.thesis_ms.median / b.thesis_ms.median);
            let indirect_ratio = r.zip(base).map(|(r, b)| r.indirect_ms.median / b.indirect_ms.median);
            let th = |pat: &str| thesis::at(thesis::time_s(t.name(), pat), max_vpls);
            let th_ratio = th(p).zip(th("1x1")).map(|(a, b)| a / b);
            let _ = writeln!(
                s,
                "| {} | {p} | {} | {} | {} | {} ({}) | {} | {} | {} | {} | {} |",
                t.name(),
                opt(r.map(|r| r.thesis_ms.median), 2),
                opt(ratio, 3),
                opt(th_ratio, 3),
                opt(r.map(|r| r.indirect_ms.median), 2),
                opt(indirect_ratio, 3),
                opt(r.map(|r| r.lighting_ms()), 2),
                big(r.and_then(|r| r.vs_not_interleaved).map(|m| m.ssd)),
                big(thesis::at(thesis::ssd(t.name(), p), max_vpls)),
                opt(r.map(|r| r.vs_exhaustive.rmse), 5),
                opt(r.map(|r| r.vs_exhaustive.flip_mean), 4),
            );
        }
    }
    let _ = writeln!(s);

    let _ = writeln!(s, "## Against the thesis: where we agree, where we differ\n");
    for line in comparisons(rows, &techniques, &patterns, min_vpls, max_vpls) {
        let _ = writeln!(s, "- {line}");
    }
    let _ = writeln!(s);

    if let Some(gt) = info.groundtruth {
        groundtruth_section(&mut s, gt, rows, &techniques, &patterns, max_vpls);
    }
    visibility::visibility_section(&mut s, all, info.groundtruth);

    let _ = writeln!(s, "## Fastest configuration under an error budget\n");
    let _ = writeln!(s, "| budget | fastest configuration | indirect_ms | mean FLIP | RMSE |");
    let _ = writeln!(s, "|---|---|---|---|---|");
    let best_rmse = rows.iter().map(|r| r.vs_exhaustive.rmse).fold(f64::INFINITY, f64::min);
    // (name, largest mean FLIP, largest RMSE) against exhaustive; the answer
    // at the top quotes the middle ones.
    let mut budgets: Vec<(String, f64, f64)> =
        [0.02, answer::FLIP_BUDGET, 0.1].map(|f| (format!("mean FLIP ≤ {f}"), f, f64::INFINITY)).to_vec();
    for k in [1.1, answer::RMSE_BUDGET, 1.5] {
        budgets.push((
            format!("RMSE ≤ {k} × the lowest measured ({})", opt(Some(best_rmse * k), 5)),
            f64::INFINITY,
            best_rmse * k,
        ));
    }
    for (name, max_flip, max_rmse) in &budgets {
        match answer::fastest_within(rows, *max_flip, *max_rmse) {
            Some(r) => {
                let _ = writeln!(
                    s,
                    "| {name} | {} | {:.2} | {:.4} | {:.5} |",
                    r.label(),
                    r.indirect_ms.median,
                    r.vs_exhaustive.flip_mean,
                    r.vs_exhaustive.rmse
                );
            }
            None => {
                let _ = writeln!(s, "| {name} | none measured meets it | – | – | – |");
            }
        }
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "Pareto front of indirect time against mean FLIP (no configuration is both faster and more accurate):\n");
    for i in pareto_front(rows) {
        let r = &rows[i];
        let _ = writeln!(
            s,
            "- {}: {:.2} ms, FLIP {:.4}, RMSE {:.5}",
            r.label(),
            r.indirect_ms.median,
            r.vs_exhaustive.flip_mean,
            r.vs_exhaustive.rmse
        );
    }
    let _ = writeln!(s);

    let _ = writeln!(s, "## Charts\n");
    for c in charts {
        let _ = writeln!(s, "**{}**\n\n![{}]({})\n", c.title, c.title, c.file);
    }
    if let Some(m) = montage {
        let _ = writeln!(
            s,
            "**Indirect irradiance at {max_vpls} VPLs, as displayed**: per technique, the exhaustive reference, then each pattern (blurred, upsampled).\n\n![indirect images]({m})\n"
        );
    }

    let _ = writeln!(s, "## Stages at {max_vpls} VPLs (median ms)\n");
    let at_max: Vec<Row> = all.iter().filter(|r| r.config.vpls == max_vpls).cloned().collect();
    let stages = stage_order(&at_max);
    let _ = writeln!(s, "| configuration | {} | thesis_ms | indirect_ms |", stages.join(" | "));
    let _ = writeln!(s, "|---|{}---|---|", "---|".repeat(stages.len()));
    for r in &at_max {
        let cells: Vec<String> = stages.iter().map(|n| opt(r.stage(n).map(|st| st.ms.median), 2)).collect();
        let _ =
            writeln!(s, "| {} | {} | {:.2} | {:.2} |", r.label(), cells.join(" | "), r.thesis_ms.median, r.indirect_ms.median);
    }
    let _ = writeln!(s);

    for &t in &techniques {
        let tn = t.name();
        let _ = writeln!(s, "## {tn}: every VPL count\n");
        let _ = writeln!(s, "thesis_ms (ratio to 1x1) [thesis ratio]; indirect_ms (ratio to 1x1), with the upsample:\n");
        let _ = writeln!(s, "| VPLs | {} |", patterns.join(" | "));
        let _ = writeln!(s, "|---|{}", "---|".repeat(patterns.len()));
        for &v in &plan.vpls {
            let base = find(rows, t, v, "1x1");
            let th1 = thesis::at(thesis::time_s(tn, "1x1"), v);
            let cells: Vec<String> = patterns
                .iter()
                .map(|p| match find(rows, t, v, p) {
                    None => "–".into(),
                    Some(r) => {
                        let ratio = base.map(|b| r.thesis_ms.median / b.thesis_ms.median);
                        let indirect_ratio = base.map(|b| r.indirect_ms.median / b.indirect_ms.median);
                        let th = thesis::at(thesis::time_s(tn, p), v).zip(th1).map(|(a, b)| a / b);
                        format!(
                            "{:.2} ({}) [{}]; {:.2} ({})",
                            r.thesis_ms.median,
                            opt(ratio, 3),
                            opt(th, 3),
                            r.indirect_ms.median,
                            opt(indirect_ratio, 3)
                        )
                    }
                })
                .collect();
            let _ = writeln!(s, "| {v} | {} |", cells.join(" | "));
        }
        let _ = writeln!(s, "\nSSD against 1x1 [thesis]; RMSE / mean FLIP against exhaustive:\n");
        let _ = writeln!(s, "| VPLs | {} |", patterns.join(" | "));
        let _ = writeln!(s, "|---|{}", "---|".repeat(patterns.len()));
        for &v in &plan.vpls {
            let cells: Vec<String> = patterns
                .iter()
                .map(|p| match find(rows, t, v, p) {
                    None => "–".into(),
                    Some(r) => format!(
                        "{} [{}]; {:.5} / {:.4}",
                        big(r.vs_not_interleaved.map(|m| m.ssd)),
                        big(thesis::at(thesis::ssd(tn, p), v)),
                        r.vs_exhaustive.rmse,
                        r.vs_exhaustive.flip_mean
                    ),
                })
                .collect();
            let _ = writeln!(s, "| {v} | {} |", cells.join(" | "));
        }
        let _ = writeln!(s);
    }

    let _ = writeln!(s, "## Files\n");
    let _ = writeln!(s, "- `results.csv`, `results.json`: one row per configuration (every parameter, stage time and statistic, span and metric; `command` reproduces it with `vplab render`).");
    let _ = writeln!(s, "- `trace.json`: the median frame of every configuration, one track each, in Chrome's trace-event format (open in https://ui.perfetto.dev).");
    let _ = writeln!(s, "- `charts/*.png`, `images/*.png`; `reference/indirect.exr` and its `timings.json`; `configs/*.json`, the finished configurations (what a resumed bench keeps).");
    s
}

/// The scene's lights: each one's reflected flux and share, as the
/// reference's RSMs measured them, and the VPLs (or gather samples) the
/// flux budget gives it at each N of the plan.
fn lights_section(s: &mut String, plan: &Plan, lights: &[super::LightShare], emitters: &[String]) {
    if lights.is_empty() {
        return;
    }
    let _ = writeln!(
        s,
        "## Lights
"
    );
    let _ = writeln!(
        s,
        "{} light{} in every frame. The N VPLs (sii) or gather samples per receiver (rsm) are shared in proportion to each light's reflected flux, measured in its own RSM (each texel's largest channel; `--light-budget flux`), one at least for every light with flux; `exhaustive` sums every texel of every light's RSM.\n",
        lights.len(),
        if lights.len() == 1 { "" } else { "s" }
    );
    let ns: Vec<u32> = plan.vpls.clone();
    let head: Vec<String> = ns.iter().map(|n| format!("N = {n}")).collect();
    let _ = writeln!(s, "| light | type | reflected flux (W, RGB) | share | {} |", head.join(" | "));
    let _ = writeln!(s, "|---|---|---|---|{}", "---|".repeat(ns.len()));
    let shares: Vec<f64> = lights.iter().map(|l| l.share).collect();
    let counts: Vec<Vec<u32>> = ns.iter().map(|&n| crate::lights::allot(&shares, n).unwrap_or_default()).collect();
    for (i, l) in lights.iter().enumerate() {
        let f = l.reflected_flux_w;
        let per_n: Vec<String> = counts.iter().map(|c| c.get(i).map_or("–".to_string(), |v| v.to_string())).collect();
        let _ = writeln!(
            s,
            "| {i} {} | {} | {:.4}, {:.4}, {:.4} | {:.1} % | {} |",
            l.name,
            l.kind,
            f[0],
            f[1],
            f[2],
            100.0 * l.share,
            per_n.join(" | ")
        );
    }
    let _ = writeln!(s);
    if !emitters.is_empty() {
        let _ = writeln!(
            s,
            "The scene's emissive surfaces light it. The ground truth samples their triangles by flux (next-event estimation and cosine rays, balance heuristic); rsm, sii and exhaustive light by each one's patch lights (the `patch` rows above: points stratified by flux over its triangles, each a cosine lobe on the surface with its own cube of maps), which share the budget with the other lights by flux:\n"
        );
        for e in emitters {
            let _ = writeln!(s, "- {e}");
        }
        let _ = writeln!(s);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::bench::plan::Config;
    use crate::metrics::Metrics;
    use crate::timings::Summary;

    /// A synthetic row whose thesis_ms is `ms` and whose upsample adds
    /// `UPSAMPLE_MS` to it (indirect_ms).
    pub(super) fn row(technique: Technique, vpls: u32, pattern: (u32, u32), ms: f64, ssd: f64) -> Row {
        let m = |ssd| Metrics { ssd, rmse: 0.01, rel_mse: 0.0, psnr_db: 30.0, flip_mean: 0.05 };
        let t = Summary { median: ms, min: ms, max: ms };
        let indirect = Summary { median: ms + UPSAMPLE_MS, min: ms + UPSAMPLE_MS, max: ms + UPSAMPLE_MS };
        Row {
            id: String::new(),
            config: Config { technique, vpls, pattern, visibility: crate::domain::VplVisibility::None },
            command: String::new(),
            device: String::new(),
            driver: String::new(),
            frames: 2,
            warmup: 0,
            indirect_ms: indirect,
            thesis_ms: t,
            frame_ms: indirect,
            stages: Vec::new(),
            vs_not_interleaved: Some(m(ssd)),
            vs_exhaustive: m(0.0),
            vs_groundtruth: None,
            upsample_recomputed_pixels: None,
            evaluations_per_pixel: None,
            visibility_rays: None,
            indirect_hash: String::new(),
            validation_errors: 0,
            validation_warnings: 0,
            render_s: 0.0,
            trace: Vec::new(),
        }
    }

    pub(super) const UPSAMPLE_MS: f64 = 10.0;

    /// The findings on a synthetic grid, each against the thesis figure of
    /// the same pattern and VPL count: thesis_ms ratios, indirect_ms ones beside.
    #[test]
    fn findings_follow_the_rows_and_the_thesis_tables() {
        use Technique::{Rsm, Sii};
        let grid = |rsm_8x8: f64, patterns: &[(u32, u32)]| {
            let mut rows = Vec::new();
            for (t, big) in [(Rsm, rsm_8x8), (Sii, 200.0)] {
                rows.push(row(t, 64, (1, 1), 100.0, 0.0));
                rows.push(row(t, 64, (2, 4), 120.0, 20.0));
                rows.push(row(t, 64, (8, 8), 90.0, 100.0));
                rows.push(row(t, 1024, (1, 1), 1000.0, 0.0));
                rows.push(row(t, 1024, (2, 4), 400.0, 10.0));
                rows.push(row(t, 1024, (8, 8), big, 5.0));
            }
            rows.retain(|r| patterns.contains(&r.config.pattern));
            let names: Vec<String> = patterns.iter().map(|p| format!("{}x{}", p.0, p.1)).collect();
            comparisons(&rows, &[Rsm, Sii], &names, 64, 1024).join("\n")
        };
        let all = [(1, 1), (2, 4), (8, 8)];
        let text = grid(100.0, &all);
        for needle in [
            "**rsm at 8x8, 1024 VPLs**: time ratio 0.100 (10.0× faster than not interleaved) against the thesis' 0.077",
            // indirect_ms: (100 + 10) / (1000 + 10).
            "(thesis_ms; indirect_ms, with the upsample: 0.109)",
            "**RSM gains more from interleaving than SII** (0.100 against 0.200); in the thesis RSM gained more (0.077 against 0.219)",
            // 64 VPLs: 2x4 slower (1.20), where the thesis' RSM was faster at
            // 2x4 (0.67) and 8x8 (0.44); indirect_ms 130/110 and 100/110.
            "**rsm at 64 VPLs** (thesis_ms ratios, ours [thesis'] {indirect_ms}: 2x4 1.20 [0.67] {1.18}, 8x8 0.90 [0.44] {0.91}): slower interleaved at some pattern the thesis timed, where the thesis' was faster at every one",
            "**sii at 64 VPLs** (thesis_ms ratios, ours [thesis'] {indirect_ms}: 2x4 1.20 [2.44] {1.18}, 8x8 0.90 [1.70] {0.91}): slower interleaved at some pattern the thesis timed, as in the thesis",
            "**rsm SSD against 1x1 at 8x8** falls from 100 (64 VPLs) to 5.0 (1024 VPLs); the thesis' falls from 8,121 to 1,650.",
            "**sii SSD against 1x1 at 8x8** falls from 100 (64 VPLs) to 5.0 (1024 VPLs); the thesis' grows from 4,328 to 235,973. The thesis' SII subsets were not reweighted",
            "**rsm SSD at 1024 VPLs by pattern** (2x4 10.0, 8x8 5.0): does not grow monotonically with the pattern; the thesis' grows (1,027, 1,650).",
        ] {
            assert!(text.contains(needle), "missing:\n{needle}\nin:\n{text}");
        }
        // Slower than not interleaved is said so; equal gains are not a winner.
        assert!(grid(1500.0, &all).contains("time ratio 1.500 (1.5× slower than not interleaved)"));
        assert!(grid(200.0, &all).contains("**RSM and SII gain alike from interleaving** (0.200 and 0.200)"));
        // With 2x4 the largest pattern, the thesis' figures are its 2x4 ones.
        let text = grid(100.0, &[(1, 1), (2, 4)]);
        assert!(text.contains("in the thesis RSM gained more (0.274 against 0.364)"), "{text}");
        assert!(!text.contains("0.077"), "{text}");
        // SII gaining more names no cause without the splats' statistics.
        let text = grid(500.0, &all);
        assert!(text.contains("**SII gains more from interleaving than RSM** (0.200 against 0.500); in the thesis RSM gained more (0.077 against 0.219)."), "{text}");
        assert!(!text.contains("fragment invocations"), "{text}");
    }

    #[test]
    fn pareto_front_of_known_points() {
        // (time, error): 0 and 2 trade off, 1 is beaten by 0 in both, 3 ties 2 and comes later, 4 is fastest.
        let pts = [(2.0, 0.1), (3.0, 0.2), (5.0, 0.05), (5.0, 0.05), (1.0, 0.3)];
        assert_eq!(pareto(&pts), vec![4, 0, 2]);
        assert_eq!(pareto(&[]), Vec::<usize>::new());
    }

    #[test]
    fn thousands_and_thesis_lookup() {
        assert_eq!(big(Some(235972.6875)), "235,973");
        assert_eq!(big(Some(980.47)), "980");
        assert_eq!(big(Some(6.44)), "6.4");
        assert_eq!(big(None), "–");
        assert_eq!(thesis::at(thesis::time_s("rsm", "8x8"), 1024), Some(0.151679));
        assert_eq!(thesis::at(thesis::ssd("sii", "2x2"), 1024), Some(57875.63281));
        assert_eq!(thesis::at(thesis::time_s("rsm", "2x2"), 1024), None);
        assert_eq!(thesis::at(thesis::time_s("rsm", "1x1"), 100), None);
    }
}

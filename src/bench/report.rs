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

/// The thesis' tables (section 5; GeForce GT 525M, D3D10, 1280x768, RSM
/// 1280x768, indirect 512x512), at 64, 128, 256, 512, 768, 1024 VPLs.
pub mod thesis {
    use crate::bench::plan::THESIS_VPLS as VPLS;
    /// Indirect time in seconds by pattern (no 2x2 timing table exists).
    pub fn time_s(technique: &str, pattern: &str) -> Option<[f64; 6]> {
        Some(match (technique, pattern) {
            ("rsm", "1x1") => [0.125765, 0.25107, 0.50733, 0.9841, 1.4742, 1.958312],
            ("sii", "1x1") => [0.028453, 0.049206, 0.096885, 0.182759, 0.280525, 0.362722],
            ("rsm", "2x4") => [0.08456, 0.098897, 0.159836, 0.2856, 0.410798, 0.536653],
            ("sii", "2x4") => [0.069322, 0.0427, 0.066594, 0.084725, 0.106727, 0.132191],
            ("rsm", "4x4") => [0.051923, 0.079898, 0.117043, 0.191274, 0.265996, 0.34402],
            ("sii", "4x4") => [0.045131, 0.046408, 0.071349, 0.08334, 0.097725, 0.125335],
            ("rsm", "8x8") => [0.055492, 0.061867, 0.073805, 0.099867, 0.125432, 0.151679],
            ("sii", "8x8") => [0.048339, 0.048605, 0.05331, 0.061001, 0.077343, 0.079507],
            _ => return None,
        })
    }
    /// SSD of interleaved against not interleaved, by pattern.
    pub fn ssd(technique: &str, pattern: &str) -> Option<[f64; 6]> {
        Some(match (technique, pattern) {
            ("rsm", "2x2") => [1587.512573, 1157.870728, 1073.019775, 972.505066, 955.018005, 980.470825],
            ("sii", "2x2") => [56.348606, 177.745087, 4585.55127, 34976.08594, 5646.042969, 57875.63281],
            ("rsm", "2x4") => [986.992493, 1364.303833, 760.413147, 1096.026489, 1118.089722, 1027.150757],
            ("sii", "2x4") => [1263.057129, 3235.810547, 18706.07031, 75933.85938, 109779.5156, 113257.8828],
            ("rsm", "4x4") => [2513.528564, 1865.905762, 1463.996704, 1320.737671, 1207.255981, 1163.351929],
            ("sii", "4x4") => [2805.519531, 7069.297363, 37024.79297, 111802.6875, 143026.6875, 147412.0],
            ("rsm", "8x8") => [8121.203125, 4336.058105, 3264.121338, 2429.007324, 2008.491577, 1650.494141],
            ("sii", "8x8") => [4328.337402, 10934.37305, 57703.60547, 171104.3594, 220956.6719, 235972.6875],
            _ => return None,
        })
    }
    pub fn at(table: Option<[f64; 6]>, vpls: u32) -> Option<f64> {
        let i = VPLS.iter().position(|&v| v == vpls)?;
        table.map(|t| t[i])
    }
}

/// Indices of the rows on the Pareto front of (indirect time, mean FLIP),
/// by increasing time.
pub fn pareto_front(rows: &[Row]) -> Vec<usize> {
    pareto(&rows.iter().map(|r| (r.indirect_ms.median, r.vs_exhaustive.flip_mean)).collect::<Vec<_>>())
}

/// The rows measured against the ground truth, and their Pareto front of
/// indirect time against the RMSE against the truth (its noise taken out):
/// indices into `rows`.
pub fn pareto_front_groundtruth(rows: &[Row]) -> Vec<usize> {
    let with: Vec<usize> = (0..rows.len()).filter(|&i| rows[i].vs_groundtruth.is_some()).collect();
    let points: Vec<(f64, f64)> = with
        .iter()
        .map(|&i| (rows[i].indirect_ms.median, rows[i].vs_groundtruth.as_ref().map_or(f64::INFINITY, |g| g.rmse_corrected)))
        .collect();
    pareto(&points).into_iter().map(|k| with[k]).collect()
}

/// "Against the ground truth": each configuration's error split into its
/// sampling error (against exhaustive) and the bias every VPL technique
/// shares (exhaustive against the truth: no visibility).
fn groundtruth_section(
    s: &mut String,
    gt: &super::GroundTruth,
    rows: &[Row],
    techniques: &[Technique],
    patterns: &[String],
    max_vpls: u32,
) {
    let ex = &gt.exhaustive;
    let _ = writeln!(s, "## Against the ground truth (one bounce with visibility)\n");
    let _ = writeln!(
        s,
        "The ground truth (`groundtruth/`, `vplab render --technique groundtruth`: rays through a BVH, a shadow ray at every hit) took {} s at {} samples per pixel; its mean relative standard error over lit pixels is {}, and its noise adds {} to an MSE in expectation (√: {}), which the corrected RMSEs below take out (±: two standard deviations of that estimate).\n",
        opt(Some(gt.render_s), 1),
        gt.spp,
        opt(Some(gt.mean_relative_stderr), 4),
        sci(ex.noise_mse),
        sci(ex.noise_mse.sqrt()),
    );
    let _ = writeln!(
        s,
        "**The cost of ignoring visibility** (exhaustive against the ground truth, shared by every VPL technique here): RMSE {} (corrected; raw {}), relMSE {}, mean FLIP {}.\n",
        sci(ex.rmse_corrected),
        sci(ex.metrics.rmse),
        sci(ex.metrics.rel_mse),
        opt(Some(ex.metrics.flip_mean), 4),
    );
    let _ = writeln!(s, "At {max_vpls} VPLs: sampling error = RMSE against exhaustive; total = RMSE against the ground truth (corrected); bias share = exhaustive's corrected MSE against the truth over the configuration's (above 100%: the configuration is nearer the truth than exhaustive, its own error partly cancelling the bias).\n");
    let _ = writeln!(s, "| technique | pattern | sampling error (RMSE vs exhaustive) | total (RMSE vs ground truth) | bias share | mean FLIP vs ground truth (its noise not taken out) |");
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for &t in techniques {
        for p in patterns {
            let Some(r) = find(rows, t, max_vpls, p) else { continue };
            let Some(g) = &r.vs_groundtruth else { continue };
            let share = ex.rmse_corrected.powi(2) / g.rmse_corrected.powi(2).max(f64::MIN_POSITIVE);
            // The MSE's error bar in RMSE units (δ√x = δx / 2√x), at most √δx.
            let bar = if g.rmse_corrected > 0.0 {
                (g.noise_bar / (2.0 * g.rmse_corrected)).min(g.noise_bar.sqrt())
            } else {
                g.noise_bar.sqrt()
            };
            let _ = writeln!(
                s,
                "| {} | {p} | {} | {} ± {} | {:.0}% | {} |",
                t.name(),
                sci(r.vs_exhaustive.rmse),
                sci(g.rmse_corrected),
                sci(bar),
                100.0 * share,
                opt(Some(g.metrics.flip_mean), 4),
            );
        }
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "The thesis' conclusions against the truth:\n");
    // Among the rows measured against both.
    let measured = || rows.iter().filter(|r| r.config.vpls == max_vpls && r.vs_groundtruth.is_some());
    let truth = |r: &Row| r.vs_groundtruth.as_ref().map_or(f64::INFINITY, |g| g.rmse_corrected);
    let bar = |r: &Row| r.vs_groundtruth.as_ref().map_or(0.0, |g| g.noise_bar.sqrt());
    let a = measured().min_by(|x, y| x.vs_exhaustive.rmse.total_cmp(&y.vs_exhaustive.rmse));
    let b = measured().min_by(|x, y| truth(x).total_cmp(&truth(y)));
    if let (Some(a), Some(b)) = (a, b) {
        let verdict = if a.id == b.id {
            ": the same".to_string()
        } else if truth(a) - truth(b) <= bar(a) + bar(b) {
            format!(": apart by {} against the truth, within the ground truth's noise", sci(truth(a) - truth(b)))
        } else {
            ": visibility changes the ranking".to_string()
        };
        let _ = writeln!(
            s,
            "- The most accurate configuration at {max_vpls} VPLs is {} against exhaustive and {} against the truth{verdict}.",
            a.label(),
            b.label()
        );
    }
    for &t in techniques {
        let (Some(one), Some(eight)) = (find(rows, t, max_vpls, "1x1"), patterns.last().and_then(|p| find(rows, t, max_vpls, p)))
        else {
            continue;
        };
        let (Some(g1), Some(g8)) = (&one.vs_groundtruth, &eight.vs_groundtruth) else { continue };
        let _ = writeln!(
            s,
            "- {}: interleaving {} takes the RMSE against exhaustive from {} to {} (×{:.2}), against the truth from {} to {} (×{:.2}); the bias of ignoring visibility ({}) is {} what interleaving adds against exhaustive ({}).",
            t.name(),
            eight.config.pattern_name(),
            sci(one.vs_exhaustive.rmse),
            sci(eight.vs_exhaustive.rmse),
            eight.vs_exhaustive.rmse / one.vs_exhaustive.rmse.max(f64::MIN_POSITIVE),
            sci(g1.rmse_corrected),
            sci(g8.rmse_corrected),
            g8.rmse_corrected / g1.rmse_corrected.max(f64::MIN_POSITIVE),
            sci(ex.rmse_corrected),
            if ex.rmse_corrected > eight.vs_exhaustive.rmse - one.vs_exhaustive.rmse { "more than" } else { "less than" },
            sci(eight.vs_exhaustive.rmse - one.vs_exhaustive.rmse),
        );
    }
    let _ = writeln!(s, "\nPareto front of indirect time against RMSE against the truth (corrected):\n");
    for i in pareto_front_groundtruth(rows) {
        let r = &rows[i];
        let g = r.vs_groundtruth.as_ref().expect("the front holds measured rows");
        let _ = writeln!(
            s,
            "- {}: {:.2} ms, RMSE {}, FLIP {:.4}",
            r.label(),
            r.indirect_ms.median,
            sci(g.rmse_corrected),
            g.metrics.flip_mean
        );
    }
    let _ = writeln!(s);
}

/// Four significant digits in scientific notation.
fn sci(v: f64) -> String {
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

fn find<'a>(rows: &'a [Row], t: Technique, vpls: u32, pattern: &str) -> Option<&'a Row> {
    rows.iter().find(|r| r.config.technique == t && r.config.vpls == vpls && r.config.pattern_name() == pattern)
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.filter(|x| x.is_finite()).map(|x| format!("{x:.digits$}")).unwrap_or_else(|| "–".into())
}

/// A large number with thousands separators, as the thesis prints its SSDs.
fn big(v: Option<f64>) -> String {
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

pub fn markdown(info: &BenchInfo, rows: &[Row], charts: &[Chart], montage: Option<&str>) -> String {
    let plan = info.plan;
    let d = info.device;
    let mut s = String::new();
    let total = plan.configs().len();
    let _ = writeln!(s, "# vplab bench: {} preset on {}\n", plan.preset.name(), plan.scene);
    if !info.complete {
        let _ = writeln!(
            s,
            "**Partial: {} of {total} configurations.** Run the same command again (same `--out`) to measure the rest; finished configurations are kept.\n",
            rows.len()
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
        "- `indirect_ms` is the span from the first stage after `rsm` to the end of `upsample` (SPEC §5): VPL selection, split, lighting, merge, discontinuity, blur and upsample."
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
    let render_s: f64 = rows.iter().map(|r| r.render_s).sum();
    let _ = writeln!(
        s,
        "- Wall time: {:.0} s in all ({}): the reference {} s, the configurations' renders {:.0} s, their metrics and files the rest.",
        info.total_wall_s,
        if info.runs > 1 { format!("{} runs: the bench was resumed", info.runs) } else { "one run".to_string() },
        opt(Some(info.reference.render_s), 0),
        render_s
    );
    if d.device_type == "cpu" {
        let _ = writeln!(
            s,
            "- **{} is a CPU driver**: its timestamps measure CPU execution. Compare ratios between configurations of this run, not absolute times with a GPU's.",
            d.name
        );
    }
    let _ = writeln!(s);

    let techniques: Vec<Technique> = plan.techniques.clone();
    let patterns: Vec<String> = plan.patterns().iter().map(|p| format!("{}x{}", p.0, p.1)).collect();
    let max_vpls = plan.vpls.iter().copied().max().unwrap_or(0);
    let min_vpls = plan.vpls.iter().copied().min().unwrap_or(0);
    let thesis_sizes = plan.size == (1280, 768) && plan.indirect_size == (512, 512) && plan.rsm_size == (1280, 768);

    // The thesis-style table at the largest VPL count.
    let _ = writeln!(s, "## At {max_vpls} VPLs: time and SSD, with the thesis'\n");
    let _ = writeln!(
        s,
        "Ratio = indirect_ms / indirect_ms not interleaved (the thesis' 1x1 → 8x8 time ratio: smaller is faster). Lighting = `gather` (RSM) or `splat_depth` + `splat` (SII).{}\n",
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
    let _ = writeln!(s, "| technique | pattern | indirect_ms | ratio | thesis ratio | lighting ms | SSD vs 1x1 | thesis SSD | RMSE vs exhaustive | mean FLIP |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
    for &t in &techniques {
        let base = find(rows, t, max_vpls, "1x1");
        for p in &patterns {
            let r = find(rows, t, max_vpls, p);
            let ratio = r.zip(base).map(|(r, b)| r.indirect_ms.median / b.indirect_ms.median);
            let th = |pat: &str| thesis::at(thesis::time_s(t.name(), pat), max_vpls);
            let th_ratio = th(p).zip(th("1x1")).map(|(a, b)| a / b);
            let _ = writeln!(
                s,
                "| {} | {p} | {} | {} | {} | {} | {} | {} | {} | {} |",
                t.name(),
                opt(r.map(|r| r.indirect_ms.median), 2),
                opt(ratio, 3),
                opt(th_ratio, 3),
                opt(r.map(|r| r.lighting_ms()), 2),
                big(r.map(|r| r.vs_not_interleaved.ssd)),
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

    let _ = writeln!(s, "## Fastest configuration under an error budget\n");
    let _ = writeln!(s, "| budget | fastest configuration | indirect_ms | mean FLIP | RMSE |");
    let _ = writeln!(s, "|---|---|---|---|---|");
    let best_rmse = rows.iter().map(|r| r.vs_exhaustive.rmse).fold(f64::INFINITY, f64::min);
    // (name, largest mean FLIP, largest RMSE) against exhaustive.
    let mut budgets: Vec<(String, f64, f64)> = [0.02, 0.05, 0.1].map(|f| (format!("mean FLIP ≤ {f}"), f, f64::INFINITY)).to_vec();
    for k in [1.1, 1.25, 1.5] {
        budgets.push((
            format!("RMSE ≤ {k} × the lowest measured ({})", opt(Some(best_rmse * k), 5)),
            f64::INFINITY,
            best_rmse * k,
        ));
    }
    for (name, max_flip, max_rmse) in &budgets {
        let ok = |r: &&Row| r.vs_exhaustive.flip_mean <= *max_flip && r.vs_exhaustive.rmse <= *max_rmse;
        let best = rows.iter().filter(ok).min_by(|a, b| a.indirect_ms.median.total_cmp(&b.indirect_ms.median));
        match best {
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
    let at_max: Vec<Row> = rows.iter().filter(|r| r.config.vpls == max_vpls).cloned().collect();
    let stages = stage_order(&at_max);
    let _ = writeln!(s, "| configuration | {} | indirect_ms |", stages.join(" | "));
    let _ = writeln!(s, "|---|{}---|", "---|".repeat(stages.len()));
    for r in &at_max {
        let cells: Vec<String> = stages.iter().map(|n| opt(r.stage(n).map(|st| st.ms.median), 2)).collect();
        let _ = writeln!(s, "| {} | {} | {:.2} |", r.label(), cells.join(" | "), r.indirect_ms.median);
    }
    let _ = writeln!(s);

    for &t in &techniques {
        let tn = t.name();
        let _ = writeln!(s, "## {tn}: every VPL count\n");
        let _ = writeln!(s, "indirect_ms (ratio to 1x1) [thesis ratio]:\n");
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
                        let ratio = base.map(|b| r.indirect_ms.median / b.indirect_ms.median);
                        let th = thesis::at(thesis::time_s(tn, p), v).zip(th1).map(|(a, b)| a / b);
                        format!("{:.2} ({}) [{}]", r.indirect_ms.median, opt(ratio, 3), opt(th, 3))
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
                        big(Some(r.vs_not_interleaved.ssd)),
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

/// The bench's findings set beside the thesis', one sentence each, from the
/// rows measured; each says what was compared. `patterns` are in plan order
/// (1x1 first, then by N·M), so the last is the largest.
fn comparisons(rows: &[Row], techniques: &[Technique], patterns: &[String], min_vpls: u32, max_vpls: u32) -> Vec<String> {
    let mut out = Vec::new();
    let interleaved: Vec<&String> = patterns.iter().filter(|p| *p != "1x1").collect();
    let largest = interleaved.last().copied();
    let ratio = |t: Technique, v: u32, p: &str| -> Option<f64> {
        Some(find(rows, t, v, p)?.indirect_ms.median / find(rows, t, v, "1x1")?.indirect_ms.median)
    };
    let th_ratio = |t: Technique, v: u32, p: &str| -> Option<f64> {
        Some(thesis::at(thesis::time_s(t.name(), p), v)? / thesis::at(thesis::time_s(t.name(), "1x1"), v)?)
    };
    let faster = |r: f64| {
        if r <= 1.0 {
            format!("{:.1}× faster than not interleaved", 1.0 / r)
        } else {
            format!("{r:.1}× slower than not interleaved")
        }
    };
    // 1. The speed-up at the largest pattern and VPL count.
    if let Some(p) = largest {
        let mut ours = Vec::new();
        for &t in techniques {
            let Some(r) = ratio(t, max_vpls, p) else { continue };
            let th = th_ratio(t, max_vpls, p);
            let verdict = match th {
                Some(th) if (r / th - 1.0).abs() <= 0.25 => "within 25%: agrees".to_string(),
                Some(th) if r < th => format!("{:.1}× more speed-up than the thesis", th / r),
                Some(th) => format!("{:.1}× less speed-up than the thesis", r / th),
                None => "the thesis has no figure here".into(),
            };
            out.push(format!(
                "**{} at {p}, {max_vpls} VPLs**: time ratio {r:.3} ({}) against the thesis' {} — {verdict}.",
                t.name(),
                faster(r),
                opt(th, 3)
            ));
            ours.push((t, r));
        }
        // 2. Which technique gains more (the thesis, at 8x8 and 1024 VPLs: RSM, 0.077 against 0.219).
        let of = |t: Technique| ours.iter().find(|(x, _)| *x == t).map(|x| x.1);
        if let (Some(rsm), Some(sii)) = (of(Technique::Rsm), of(Technique::Sii)) {
            let thesis = th_ratio(Technique::Rsm, max_vpls, p).zip(th_ratio(Technique::Sii, max_vpls, p));
            let thesis_says = match thesis {
                Some((a, b)) => format!(
                    "in the thesis {} gained more ({:.3} against {:.3})",
                    if a < b { "RSM" } else { "SII" },
                    a.min(b),
                    a.max(b)
                ),
                None => "the thesis has no figures here".into(),
            };
            let sub_buffers =
                p.split_once('x').and_then(|(a, b)| Some(a.parse::<f64>().ok()? * b.parse::<f64>().ok()?)).unwrap_or(1.0);
            let splat_ratio = (|| {
                let a =
                    find(rows, Technique::Sii, max_vpls, "1x1")?.stage("splat")?.statistics?.fragment_shader_invocations as f64;
                let b = find(rows, Technique::Sii, max_vpls, p)?.stage("splat")?.statistics?.fragment_shader_invocations as f64;
                (b > 0.0).then_some(a / b)
            })();
            if (rsm - sii).abs() <= 0.01 * rsm.max(sii) {
                out.push(format!("**RSM and SII gain alike from interleaving** ({rsm:.3} and {sii:.3}); {thesis_says}."));
            } else if rsm < sii {
                out.push(format!(
                    "**RSM gains more from interleaving than SII** ({rsm:.3} against {sii:.3}); {thesis_says}. The gather's cost is per pixel and per sample, which interleaving divides by N·M; part of SII's is per splat, which it does not."
                ));
            } else {
                // The cause is said only where the statistics show it: the
                // splats' fragment work falling by at least half of N·M.
                let cause = match splat_ratio {
                    Some(f) if f >= 0.5 * sub_buffers => format!(
                        " SII's time here is the fragment work of its splats, which fall {f:.1}× in fragment invocations at {p} (N·M = {sub_buffers}); a GPU bound by per-splat vertex and set-up work, which interleaving does not divide, gains less (the thesis' smaller SII gain suggests its GPU was)."
                    ),
                    _ => String::new(),
                };
                out.push(format!(
                    "**SII gains more from interleaving than RSM** ({sii:.3} against {rsm:.3}); {thesis_says}.{cause}"
                ));
            }
        }
    }
    // 3. Few VPLs: the thesis found SII slower interleaved at 64 VPLs, and RSM faster.
    for &t in techniques {
        let ours: Vec<(&String, f64)> = interleaved.iter().filter_map(|p| ratio(t, min_vpls, p).map(|r| (*p, r))).collect();
        if ours.is_empty() || min_vpls == max_vpls {
            continue;
        }
        // Compared on the patterns both have timings for.
        let both: Vec<(f64, f64)> = ours.iter().filter_map(|(p, r)| th_ratio(t, min_vpls, p).map(|th| (*r, th))).collect();
        let verdict = if both.is_empty() {
            if ours.iter().any(|x| x.1 > 1.0) {
                "slower interleaved at some pattern (the thesis has no timings here)"
            } else {
                "faster interleaved at every pattern (the thesis has no timings here)"
            }
        } else {
            match (both.iter().any(|x| x.0 > 1.0), both.iter().any(|x| x.1 > 1.0)) {
                (true, true) => "slower interleaved at some pattern the thesis timed, as in the thesis",
                (false, false) => "faster interleaved at every pattern the thesis timed, as in the thesis",
                (false, true) => "faster interleaved at every pattern the thesis timed, where the thesis' was slower at some",
                (true, false) => "slower interleaved at some pattern the thesis timed, where the thesis' was faster at every one",
            }
        };
        let at_largest = largest.and_then(|p| find(rows, t, min_vpls, p));
        let sum = |r: &Row, names: &[&str]| names.iter().filter_map(|n| r.stage(n)).map(|s| s.ms.median).sum::<f64>();
        let overhead = at_largest.map(|r| sum(r, &["split", "merge", "discontinuity", "blur"]));
        let fixed = at_largest.map(|r| sum(r, &["vpl_select", "upsample"]));
        out.push(format!(
            "**{} at {min_vpls} VPLs** (time ratios, ours [thesis']: {}): {verdict}. Interleaving's own stages (split, merge, discontinuity, blur; none depends on the VPL count) cost {} ms at {}, and the stages it does not divide (vpl_select, upsample) {} ms, against a lighting stage of {} ms not interleaved.",
            t.name(),
            ours.iter().map(|(p, r)| format!("{p} {r:.2} [{}]", opt(th_ratio(t, min_vpls, p), 2))).collect::<Vec<_>>().join(", "),
            opt(overhead, 1),
            largest.map_or("the largest pattern", |s| s.as_str()),
            opt(fixed, 1),
            opt(find(rows, t, min_vpls, "1x1").map(|r| r.lighting_ms()), 1),
        ));
    }
    // 4. SSD trends with VPL count and pattern.
    let trend = |a: f64, b: f64| if b < a { "falls" } else { "grows" };
    for &t in techniques {
        let Some(p) = largest else { break };
        if let (Some(lo), Some(hi)) = (find(rows, t, min_vpls, p), find(rows, t, max_vpls, p)) {
            if min_vpls != max_vpls {
                let (a, b) = (lo.vs_not_interleaved.ssd, hi.vs_not_interleaved.ssd);
                let ours = trend(a, b);
                let table = thesis::ssd(t.name(), p);
                let th = thesis::at(table, min_vpls).zip(thesis::at(table, max_vpls));
                let why = match (t, th.map(|(x, y)| trend(x, y))) {
                    (Technique::Sii, Some("grows")) if ours == "falls" => " The thesis' SII subsets were not reweighted: each sub-buffer kept 1/(N·M) of the bounce, an error that grows with the light; ours are weighted to estimate the full sum (`--subset-weights scaled`), so only the sampling error is left, and it shrinks with more VPLs.",
                    _ => "",
                };
                out.push(format!(
                    "**{} SSD against 1x1 at {p}** {ours} from {} ({min_vpls} VPLs) to {} ({max_vpls} VPLs); {}.{why}",
                    t.name(),
                    big(Some(a)),
                    big(Some(b)),
                    match th {
                        Some((x, y)) => format!("the thesis' {} from {} to {}", trend(x, y), big(Some(x)), big(Some(y))),
                        None => "the thesis has no figures here".into(),
                    }
                ));
            }
        }
        let ours: Vec<(&String, f64)> =
            interleaved.iter().filter_map(|p| find(rows, t, max_vpls, p).map(|r| (*p, r.vs_not_interleaved.ssd))).collect();
        if ours.len() >= 2 {
            let grows = |v: &[f64]| v.windows(2).all(|w| w[1] >= w[0]);
            let theirs: Vec<f64> = ours.iter().filter_map(|(p, _)| thesis::at(thesis::ssd(t.name(), p), max_vpls)).collect();
            let thesis_says = if theirs.len() >= 2 {
                format!(
                    "the thesis' {} ({})",
                    if grows(&theirs) { "grows" } else { "does not grow monotonically" },
                    theirs.iter().map(|v| big(Some(*v))).collect::<Vec<_>>().join(", ")
                )
            } else {
                "the thesis has no figures here".into()
            };
            out.push(format!(
                "**{} SSD at {max_vpls} VPLs by pattern** ({}): {}; {thesis_says}.",
                t.name(),
                ours.iter().map(|(p, v)| format!("{p} {}", big(Some(*v)))).collect::<Vec<_>>().join(", "),
                if grows(&ours.iter().map(|x| x.1).collect::<Vec<_>>()) {
                    "grows with the pattern"
                } else {
                    "does not grow monotonically with the pattern"
                },
            ));
        }
        // Against the converged image, which the thesis did not have.
        if let (Some(a), Some(b)) = (find(rows, t, max_vpls, "1x1"), largest.and_then(|p| find(rows, t, max_vpls, p))) {
            out.push(format!(
                "**{} against exhaustive at {max_vpls} VPLs**: RMSE {:.5} not interleaved, {:.5} at {}; mean FLIP {:.4} and {:.4}. The thesis measured only the difference from not interleaving. Interleaved, the error against the converged image is {} by RMSE and {} by FLIP: the geometry-aware blur averages neighbouring sub-buffers' independent estimates (less noise) and smooths over the pattern's footprint within a surface (less detail).",
                t.name(),
                a.vs_exhaustive.rmse,
                b.vs_exhaustive.rmse,
                b.config.pattern_name(),
                a.vs_exhaustive.flip_mean,
                b.vs_exhaustive.flip_mean,
                if b.vs_exhaustive.rmse <= a.vs_exhaustive.rmse { "lower" } else { "higher" },
                if b.vs_exhaustive.flip_mean <= a.vs_exhaustive.flip_mean { "lower" } else { "higher" },
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::bench::plan::Config;
    use crate::metrics::Metrics;
    use crate::timings::Summary;

    fn row(technique: Technique, vpls: u32, pattern: (u32, u32), ms: f64, ssd: f64) -> Row {
        let m = |ssd| Metrics { ssd, rmse: 0.01, rel_mse: 0.0, psnr_db: 30.0, flip_mean: 0.05 };
        let t = Summary { median: ms, min: ms, max: ms };
        Row {
            id: String::new(),
            config: Config { technique, vpls, pattern },
            command: String::new(),
            device: String::new(),
            driver: String::new(),
            frames: 2,
            warmup: 0,
            indirect_ms: t,
            frame_ms: t,
            stages: Vec::new(),
            vs_not_interleaved: m(ssd),
            vs_exhaustive: m(0.0),
            vs_groundtruth: None,
            upsample_recomputed_pixels: None,
            evaluations_per_pixel: None,
            indirect_hash: String::new(),
            validation_errors: 0,
            validation_warnings: 0,
            render_s: 0.0,
            trace: Vec::new(),
        }
    }

    /// The findings on a synthetic grid, each against the thesis figure of
    /// the same pattern and VPL count.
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
            "**RSM gains more from interleaving than SII** (0.100 against 0.200); in the thesis RSM gained more (0.077 against 0.219)",
            // 64 VPLs: 2x4 slower (1.20), where the thesis' RSM was faster at 2x4 (0.67) and 8x8 (0.44).
            "**rsm at 64 VPLs** (time ratios, ours [thesis']: 2x4 1.20 [0.67], 8x8 0.90 [0.44]): slower interleaved at some pattern the thesis timed, where the thesis' was faster at every one",
            "**sii at 64 VPLs** (time ratios, ours [thesis']: 2x4 1.20 [2.44], 8x8 0.90 [1.70]): slower interleaved at some pattern the thesis timed, as in the thesis",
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

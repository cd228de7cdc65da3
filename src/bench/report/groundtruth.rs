//! report.md's "Against the ground truth": each configuration's error split
//! into its sampling error (against exhaustive) and the bias every VPL
//! technique shares (exhaustive against the truth: no visibility).
use super::{find, opt, pareto, sci};
use crate::bench::row::Row;
use crate::bench::GroundTruth;
use crate::domain::Technique;
use std::fmt::Write as _;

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
pub(super) fn groundtruth_section(
    s: &mut String,
    gt: &GroundTruth,
    rows: &[Row],
    techniques: &[Technique],
    patterns: &[String],
    max_vpls: u32,
) {
    let ex = &gt.exhaustive;
    let _ = writeln!(s, "## Against the ground truth (one bounce with visibility)\n");
    let _ = writeln!(
        s,
        "The ground truth (`groundtruth/`, `vplab render --technique groundtruth`: rays through a BVH, a shadow ray at every hit) took {} s at {} samples per pixel; its relative standard error over lit pixels (√mean(se²) / mean(E) of their luminance) is {}, and its noise adds {} to an MSE in expectation (√: {}), which the corrected RMSEs below take out (±: two standard deviations of that estimate).\n",
        opt(Some(gt.render_s), 1),
        gt.spp,
        opt(Some(gt.relative_stderr), 4),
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

//! report.md's first lines: the answer before the method. At most five
//! bullets: the fastest configuration within the error budgets, the
//! interleaving speed-ups beside the thesis', the cost of ignoring
//! visibility, and what the times were measured on.
use super::{find, opt, sci, thesis};
use crate::bench::row::Row;
use crate::bench::GroundTruth;
use crate::domain::Technique;
use crate::vk::DeviceInfo;

/// The budget the answer quotes: the middle of the report's FLIP budgets.
pub const FLIP_BUDGET: f64 = 0.05;
/// The RMSE budget the answer quotes, as a multiple of the lowest measured.
pub const RMSE_BUDGET: f64 = 1.25;

/// The fastest row (by indirect_ms) whose error against exhaustive is
/// within both bounds.
pub(super) fn fastest_within(rows: &[Row], max_flip: f64, max_rmse: f64) -> Option<&Row> {
    rows.iter()
        .filter(|r| r.vs_exhaustive.flip_mean <= max_flip && r.vs_exhaustive.rmse <= max_rmse)
        .min_by(|a, b| a.indirect_ms.median.total_cmp(&b.indirect_ms.median))
}

/// The answer's bullets (each one line of Markdown, at most five).
pub fn answer(
    rows: &[Row],
    techniques: &[Technique],
    patterns: &[String],
    max_vpls: u32,
    groundtruth: Option<&GroundTruth>,
    device: &DeviceInfo,
) -> Vec<String> {
    let mut lines = Vec::new();
    if rows.is_empty() {
        lines.push("**No configuration has been measured yet.**".to_string());
        return lines;
    }
    // Against the 1x1 of the same technique and VPL count.
    let faster = |r: &Row| {
        let base = find(rows, r.config.technique, r.config.vpls, "1x1").filter(|_| r.config.interleaved());
        base.map(|b| format!(", {:.1}× faster than its 1x1", b.indirect_ms.median / r.indirect_ms.median)).unwrap_or_default()
    };
    let best_rmse = rows.iter().map(|r| r.vs_exhaustive.rmse).fold(f64::INFINITY, f64::min);
    let pick = |max_flip: f64, max_rmse: f64| match fastest_within(rows, max_flip, max_rmse) {
        Some(r) => format!("{} ({:.2} ms indirect{})", r.label(), r.indirect_ms.median, faster(r)),
        None => "none measured".to_string(),
    };
    lines.push(format!(
        "**Fastest within the error budgets** (against exhaustive): {} within mean FLIP ≤ {FLIP_BUDGET}; {} within RMSE ≤ {RMSE_BUDGET} × the lowest measured ({}).",
        pick(FLIP_BUDGET, f64::INFINITY),
        pick(f64::INFINITY, best_rmse * RMSE_BUDGET),
        opt(Some(best_rmse * RMSE_BUDGET), 5),
    ));

    // The largest pattern at the largest VPL count, beside the thesis'.
    if let Some(last) = patterns.last().filter(|p| p.as_str() != "1x1") {
        let per_technique: Vec<String> = techniques
            .iter()
            .filter_map(|&t| {
                let (one, big) = (find(rows, t, max_vpls, "1x1")?, find(rows, t, max_vpls, last)?);
                let ours = one.thesis_ms.median / big.thesis_ms.median;
                let th = |p: &str| thesis::at(thesis::time_s(t.name(), p), max_vpls);
                let theirs = th("1x1").zip(th(last)).map(|(a, b)| format!(" (thesis: {:.1}×)", a / b)).unwrap_or_default();
                Some(format!("{} {ours:.1}× faster{theirs}", t.name()))
            })
            .collect();
        if !per_technique.is_empty() {
            lines.push(format!(
                "**Interleaving at {max_vpls} VPLs, 1x1 → {last}** (thesis_ms, the span the thesis timed): {}.",
                per_technique.join(", ")
            ));
        }
    }

    match groundtruth {
        Some(gt) => {
            let ex = gt.exhaustive.rmse_corrected.powi(2);
            let shares: Vec<f64> = rows
                .iter()
                .filter(|r| r.config.vpls == max_vpls)
                .filter_map(|r| r.vs_groundtruth.as_ref())
                .map(|g| 100.0 * ex / g.rmse_corrected.powi(2).max(f64::MIN_POSITIVE))
                .collect();
            let range = match (shares.iter().copied().reduce(f64::min), shares.iter().copied().reduce(f64::max)) {
                (Some(lo), Some(hi)) => {
                    format!(": {lo:.0}–{hi:.0}% of each configuration's squared error against the truth at {max_vpls} VPLs")
                }
                _ => String::new(),
            };
            lines.push(format!(
                "**Ignoring visibility** (as every technique here does) costs RMSE {} against the ray-traced ground truth{range}.",
                sci(gt.exhaustive.rmse_corrected)
            ));
        }
        None => lines.push(
            "**The cost of ignoring visibility was not measured**: this bench ran without the ground truth (`--groundtruth false`)."
                .to_string(),
        ),
    }
    lines.push(format!(
        "Measured on {}{}; the method, then every table, follow.",
        device.name,
        if device.is_cpu() { " (a CPU driver: compare ratios, not absolute times)" } else { "" }
    ));
    lines
}

#[cfg(test)]
mod tests {
    use super::super::tests::row;
    use super::*;
    use crate::domain::Technique::{Rsm, Sii};

    fn device() -> DeviceInfo {
        DeviceInfo { name: "llvmpipe".into(), device_type: "cpu".into(), ..Default::default() }
    }

    #[test]
    fn the_answer_names_the_fastest_within_budget_and_the_speedups() {
        let mut rows = vec![
            row(Rsm, 1024, (1, 1), 1000.0, 0.0),
            row(Rsm, 1024, (8, 8), 100.0, 5.0),
            row(Sii, 1024, (1, 1), 2000.0, 0.0),
            row(Sii, 1024, (8, 8), 50.0, 5.0),
        ];
        // sii 8x8 is fastest but over the FLIP budget; rsm 8x8 is within it.
        rows[3].vs_exhaustive.flip_mean = 0.08;
        rows[1].vs_exhaustive.flip_mean = 0.04;
        let patterns = ["1x1".to_string(), "8x8".to_string()];
        let lines = answer(&rows, &[Rsm, Sii], &patterns, 1024, None, &device());
        assert!(lines.len() <= 5, "{lines:?}");
        let text = lines.join("\n");
        // indirect_ms is thesis_ms + 10 in the synthetic rows: 1010 / 110.
        assert!(
            text.contains("rsm 1024 VPLs 8x8 (110.00 ms indirect, 9.2× faster than its 1x1) within mean FLIP ≤ 0.05"),
            "{text}"
        );
        // Every row has RMSE 0.01: the fastest overall is within the RMSE budget.
        assert!(text.contains("sii 1024 VPLs 8x8 (60.00 ms indirect, 33.5× faster than its 1x1) within RMSE ≤ 1.25"), "{text}");
        // thesis_ms ratios, with the thesis' 1x1 / 8x8 at 1024 VPLs.
        let th =
            |t: &str| thesis::at(thesis::time_s(t, "1x1"), 1024).unwrap() / thesis::at(thesis::time_s(t, "8x8"), 1024).unwrap();
        let want = format!("rsm 10.0× faster (thesis: {:.1}×), sii 40.0× faster (thesis: {:.1}×)", th("rsm"), th("sii"));
        assert!(text.contains(&want), "{want}\nnot in\n{text}");
        assert!(text.contains("was not measured"), "{text}");
        assert!(text.contains("a CPU driver"), "{text}");
        // Nothing within a budget is said so.
        for r in &mut rows {
            r.vs_exhaustive.flip_mean = 0.5;
        }
        assert!(answer(&rows, &[Rsm, Sii], &patterns, 1024, None, &device())[0].contains("none measured within mean FLIP"));
    }
}

//! report.md's "VPL visibility": the rows rendered with `--vpl-visibility
//! rays` or `ism`, each against the same configuration without visibility:
//! their error against the ground truth (the only reference with
//! visibility), the bias they remove, what they cost, and the Pareto front
//! against the truth with them in it.
use super::{opt, pareto_front_groundtruth, sci};
use crate::bench::row::Row;
use crate::bench::GroundTruth;
use crate::domain::{Choice, VplVisibility};
use std::fmt::Write as _;

/// The corrected RMSE against the ground truth, where measured.
fn truth(r: &Row) -> Option<f64> {
    r.vs_groundtruth.as_ref().map(|g| g.rmse_corrected)
}

/// Exhaustive's corrected MSE against the truth over the row's: the share
/// of the row's error that is the bias of ignoring visibility.
fn bias_share(gt: &GroundTruth, r: &Row) -> Option<f64> {
    truth(r).map(|t| gt.exhaustive.rmse_corrected.powi(2) / t.powi(2).max(f64::MIN_POSITIVE))
}

/// The share of the bias of ignoring visibility (exhaustive's corrected
/// MSE against the truth) that the row's visibility removes: its
/// counterpart's corrected MSE minus its own, over that bias (sampling
/// error moves it too, so it may leave [0, 1]).
pub(super) fn bias_removed(gt: &GroundTruth, with: &Row, without: Option<&Row>) -> Option<f64> {
    let (a, b) = (truth(with)?, truth(without?)?);
    let bias = gt.exhaustive.rmse_corrected.powi(2);
    (bias > 0.0).then(|| (b * b - a * a) / bias)
}

fn percent(v: Option<f64>) -> String {
    v.filter(|x| x.is_finite()).map(|x| format!("{:.0}%", 100.0 * x)).unwrap_or_else(|| "–".into())
}

/// A difference of times with its sign ("+1.23").
fn signed(v: Option<f64>) -> String {
    v.filter(|x| x.is_finite()).map(|x| format!("{x:+.2}")).unwrap_or_else(|| "–".into())
}

/// The visibility row's corrected RMSE against the truth over its
/// counterpart's without visibility (below 1: nearer the truth).
pub(super) fn truth_ratio(with: &Row, without: Option<&Row>) -> Option<f64> {
    let (a, b) = (truth(with)?, truth(without?)?);
    (b > 0.0).then(|| a / b).filter(|x| x.is_finite())
}

/// "VPL visibility": a table per technique and pattern with visibility
/// rows, then the Pareto front against the ground truth with them in it.
/// One line when no row has visibility.
pub(super) fn visibility_section(s: &mut String, rows: &[Row], gt: Option<&GroundTruth>) {
    let _ = writeln!(s, "## VPL visibility\n");
    let visible: Vec<&Row> = rows.iter().filter(|r| r.config.has_visibility()).collect();
    if visible.is_empty() {
        let _ = writeln!(
            s,
            "No configuration was rendered with VPL visibility (`--visibilities rays,ism`, or the presets' visibility rows when the grid is the preset's).\n"
        );
        return;
    }
    let _ = writeln!(
        s,
        "Rows rendered with VPL-to-receiver visibility (`vplab render --vpl-visibility`): `rays` casts a shadow ray through the ground truth's BVH for every receiver–VPL pair it evaluates, `ism` (sii only) looks each VPL's imperfect shadow map up. Each is set beside the same technique, VPL count and pattern without visibility (`none`, the thesis'). Their errors are against the ground truth, the only reference with visibility (corrected: its noise taken out); ratio = the row's over its `none` counterpart's (below 1: nearer the truth); bias share = exhaustive's corrected MSE against the truth (the bias of ignoring visibility) over the counterpart's, as in the section above; bias removed = the counterpart's corrected MSE minus the row's, over that bias (100%: the whole bias gone; sampling error moves it too). The exhaustive reference has no visibility: a visibility row's RMSE against it mixes its sampling error with the bias it removed, so it is shown for what it is, not as its error. Cost: the row's thesis_ms and indirect_ms minus its counterpart's, the `ism` stage's time, the shadow rays of the last frame (lighting + upsample) and the lighting's rays per second.\n"
    );
    if gt.is_none() {
        let _ = writeln!(
            s,
            "This bench did not render the ground truth (`--groundtruth false`): the errors against it are missing, and with them what visibility removes.\n"
        );
    }
    // Technique and pattern, in the order the rows were measured.
    let mut groups: Vec<(crate::domain::Technique, (u32, u32))> = Vec::new();
    for r in &visible {
        let key = (r.config.technique, r.config.pattern);
        if !groups.contains(&key) {
            groups.push(key);
        }
    }
    for (t, pattern) in groups {
        let mut mine: Vec<&Row> =
            visible.iter().copied().filter(|r| r.config.technique == t && r.config.pattern == pattern).collect();
        let order = |v: VplVisibility| VplVisibility::ALL.iter().position(|&x| x == v);
        mine.sort_by_key(|r| (r.config.vpls, order(r.config.visibility)));
        let _ = writeln!(s, "### {} {}x{}\n", t.name(), pattern.0, pattern.1);
        let _ = writeln!(s, "| visibility | VPLs | RMSE vs ground truth (corrected) | without visibility | ratio | bias share (without) | bias removed | RMSE vs exhaustive (without → with) | thesis_ms (+ vs without) | indirect_ms (+ vs without) | `ism` ms | rays per frame | lighting Mrays/s |");
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
        for r in mine {
            let none = rows.iter().find(|o| o.config == r.config.without_visibility());
            let rays = r.visibility_rays;
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} → {} | {:.2} ({}) | {:.2} ({}) | {} | {} | {} |",
                r.config.visibility.name(),
                r.config.vpls,
                truth(r).map_or("–".into(), sci),
                none.and_then(truth).map_or("–".into(), sci),
                opt(truth_ratio(r, none), 3),
                percent(gt.zip(none).and_then(|(g, n)| bias_share(g, n))),
                percent(gt.and_then(|g| bias_removed(g, r, none))),
                none.map_or("–".into(), |n| sci(n.vs_exhaustive.rmse)),
                sci(r.vs_exhaustive.rmse),
                r.thesis_ms.median,
                signed(none.map(|n| r.thesis_ms.median - n.thesis_ms.median)),
                r.indirect_ms.median,
                signed(none.map(|n| r.indirect_ms.median - n.indirect_ms.median)),
                opt(r.stage("ism").map(|st| st.ms.median), 2),
                rays.map_or("–".into(), |v| v.total().to_string()),
                opt(rays.map(|v| v.lighting_rays_per_second * 1e-6), 2),
            );
        }
        let _ = writeln!(s);
    }
    if gt.is_some() {
        let _ = writeln!(
            s,
            "Pareto front of indirect time against RMSE against the truth (corrected), every row with or without visibility (`charts/speed_vs_groundtruth_error.png` draws the visibility rows as labelled crosses):\n"
        );
        for i in pareto_front_groundtruth(rows) {
            let r = &rows[i];
            let _ = writeln!(
                s,
                "- {}{}: {:.2} ms, RMSE {}",
                r.label(),
                if r.config.has_visibility() { " (with visibility)" } else { "" },
                r.indirect_ms.median,
                truth(r).map_or("–".into(), sci),
            );
        }
        let _ = writeln!(s);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::report::tests::row;
    use crate::bench::row::VisibilityRays;
    use crate::domain::Technique::{Rsm, Sii};
    use crate::metrics::{Metrics, NoisyReferenceMetrics};
    use crate::timings::Summary;

    fn noisy(rmse_corrected: f64) -> NoisyReferenceMetrics {
        let metrics = Metrics { ssd: 0.0, rmse: rmse_corrected, rel_mse: 0.0, psnr_db: 30.0, flip_mean: 0.1 };
        NoisyReferenceMetrics { metrics, mse: rmse_corrected.powi(2), noise_mse: 0.0, noise_bar: 0.0, rmse_corrected }
    }

    /// A row at `ms` with `vis` and the given corrected RMSE against the truth.
    fn at(t: crate::domain::Technique, pattern: (u32, u32), vis: VplVisibility, ms: f64, truth: f64) -> Row {
        let mut r = row(t, 1024, pattern, ms, 0.0);
        r.config.visibility = vis;
        r.vs_groundtruth = Some(noisy(truth));
        r
    }

    fn truth_of(exhaustive: f64) -> GroundTruth {
        GroundTruth {
            indirect: Vec::new(),
            stderr: Vec::new(),
            render_s: 1.0,
            spp: 8,
            relative_stderr: 0.01,
            rendered: false,
            exhaustive: noisy(exhaustive),
        }
    }

    #[test]
    fn visibility_rows_against_their_counterparts() {
        let mut rays = at(Sii, (8, 8), VplVisibility::Rays, 30.0, 0.02);
        rays.visibility_rays = Some(VisibilityRays { lighting: 3_000_000, upsample: 1000, lighting_rays_per_second: 2.5e6 });
        let mut ism = at(Sii, (8, 8), VplVisibility::Ism, 14.0, 0.03);
        ism.stages.push(crate::bench::row::StageRow {
            name: "ism".into(),
            ms: Summary { median: 3.5, min: 3.0, max: 4.0 },
            statistics: None,
        });
        // rsm's counterpart without visibility is not measured: no ratio.
        let lone = at(Rsm, (8, 8), VplVisibility::Rays, 40.0, 0.025);
        let rows = vec![at(Sii, (8, 8), VplVisibility::None, 10.0, 0.04), rays, ism, lone];
        let gt = truth_of(0.03);
        let mut s = String::new();
        visibility_section(&mut s, &rows, Some(&gt));
        assert!(s.contains("### sii 8x8") && s.contains("### rsm 8x8"), "{s}");
        // Ratio 0.02 / 0.04; bias share 0.03² / 0.04²; bias removed
        // (0.04² − 0.02²) / 0.03²; 20 ms more (thesis_ms and indirect_ms);
        // 3,001,000 rays at 2.5 Mrays/s.
        let line = s.lines().find(|l| l.starts_with("| rays | 1024 |") && l.contains("0.500")).unwrap_or_else(|| panic!("{s}"));
        for cell in ["| 2.000e-2 | 4.000e-2 | 0.500 |", "| 56% | 133% |", "| 30.00 (+20.00) |", "| – | 3001000 | 2.50 |"] {
            assert!(line.contains(cell), "'{cell}' not in {line}");
        }
        let line = s.lines().find(|l| l.starts_with("| ism |")).unwrap();
        // (0.04² − 0.03²) / 0.03²: 78%.
        assert!(line.contains("| 0.750 | 56% | 78% |") && line.contains("| 3.50 | – | – |"), "{line}");
        let line = s.lines().find(|l| l.starts_with("| rays |") && l.contains("2.500e-2")).unwrap();
        assert!(line.contains("| 2.500e-2 | – | – | – | – |") && line.contains("(–)"), "{line}");
        // The front (indirect_ms): sii none (20 ms), ism (24 ms, 0.03), rays (40 ms, 0.02); rsm rays is beaten by sii rays.
        let front: Vec<&str> = s.lines().filter(|l| l.starts_with("- ")).collect();
        assert_eq!(front.len(), 3, "{s}");
        assert!(front[1].starts_with("- sii 1024 VPLs 8x8 ism (with visibility): 24.00 ms"), "{}", front[1]);

        // Without the ground truth: no errors against it, nothing invented.
        let mut s = String::new();
        visibility_section(&mut s, &rows, None);
        assert!(s.contains("did not render the ground truth") && !s.contains("Pareto"), "{s}");
        // No visibility rows: one line.
        let mut s = String::new();
        visibility_section(&mut s, &rows[..1], Some(&gt));
        assert_eq!(s.trim().lines().count(), 3, "{s}");
        assert!(s.contains("No configuration was rendered with VPL visibility"), "{s}");
    }
}

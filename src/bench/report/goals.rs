//! report.md's "Goals" section: the targets of issue 28 ("Interleaving's
//! own stages at the cost of a copy"), each with the figure this run
//! measured and whether it is met. The goals are set for lavapipe at the
//! thesis' sizes, 1024 VPLs, one run, as ratios between configurations and
//! stages of that run; the thresholds are the constants below, and nowhere
//! else. (Issue 18's RSM and SII 8x8 ≥ 25× over thesis_ms and lighting
//! ≥ 50× were withdrawn: the same samples per pixel done coherently already
//! take 1/30–1/35 of the 1x1 gather on lavapipe.)
use super::{find, opt};
use crate::bench::plan::Plan;
use crate::bench::row::Row;
use crate::domain::Technique;
use std::fmt::Write as _;

/// The VPL count the goals are set at (else the run's largest, said so).
pub const GOAL_VPLS: u32 = 1024;
/// The interleaving pattern the goals are set at, and the one it is measured against.
pub const GOAL_PATTERN: &str = "8x8";
pub const BASE_PATTERN: &str = "1x1";
/// The goal pattern's sub-buffers: the coherent twin has GOAL_VPLS / this.
pub const GOAL_SUB_BUFFERS: u32 = 64;
/// RSM and SII at 8x8 at least this many times faster than at 1x1 (thesis_ms).
pub const MIN_SPEEDUP_RSM: f64 = 22.0;
pub const MIN_SPEEDUP_SII: f64 = 26.0;
/// The blur (both passes) per indirect pixel at most this many times the
/// composite per screen pixel, at every pattern.
pub const MAX_BLUR_OVER_COMPOSITE: f64 = 3.0;
/// The upsample's median at most this many times the composite's, in every configuration.
pub const MAX_UPSAMPLE_OVER_COMPOSITE: f64 = 1.5;
/// The interleaved gather (8x8) at most this many times the gather of the
/// same samples per pixel at 1x1 (GOAL_VPLS / GOAL_SUB_BUFFERS VPLs).
pub const MAX_GATHER_OVER_COHERENT: f64 = 1.1;
/// split + merge + discontinuity + blur at most this share of the 8x8 thesis_ms (issue 18).
pub const MAX_INTERLEAVING_SHARE: f64 = 0.25;
/// The previous errors against exhaustive at 8x8 (no worse than these):
/// RMSE of RSM and SII, mean FLIP of RSM.
pub const PREVIOUS_RMSE_RSM: f64 = 0.0266;
pub const PREVIOUS_RMSE_SII: f64 = 0.0185;
pub const PREVIOUS_FLIP_RSM: f64 = 0.081;
/// SII's mean FLIP against exhaustive at 8x8, at most.
pub const MAX_FLIP_SII: f64 = 0.030;
/// Where the previous errors were measured: screen, indirect buffer, RSM (1024 VPLs).
pub const PREVIOUS_SIZES: [(u32, u32); 3] = [(640, 384), (256, 256), (320, 192)];
/// Interleaving's own stages (an absent one counts nothing).
pub const INTERLEAVING_STAGES: [&str; 4] = ["split", "merge", "discontinuity", "blur"];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    Met,
    NotMet,
    /// The rows the goal needs were not measured.
    NotInRun,
}

impl Verdict {
    fn of(met: bool) -> Verdict {
        if met {
            Verdict::Met
        } else {
            Verdict::NotMet
        }
    }

    fn text(self) -> &'static str {
        match self {
            Verdict::Met => "met",
            Verdict::NotMet => "**not met**",
            Verdict::NotInRun => "not in this run",
        }
    }
}

/// One row of the table.
#[derive(Clone, Debug, PartialEq)]
pub struct Goal {
    pub goal: String,
    /// The measured figure, computed (or what is missing).
    pub figure: String,
    pub verdict: Verdict,
}

/// The VPL count the goals are judged at: `GOAL_VPLS` when the run has it,
/// else its largest.
pub fn goal_vpls(rows: &[Row]) -> Option<u32> {
    if rows.iter().any(|r| r.config.vpls == GOAL_VPLS) {
        Some(GOAL_VPLS)
    } else {
        rows.iter().map(|r| r.config.vpls).max()
    }
}

fn missing(goal: String, what: &[(Technique, &str)], vpls: u32) -> Goal {
    let names: Vec<String> = what.iter().map(|(t, p)| format!("{} {p}", t.name())).collect();
    Goal { goal, figure: format!("no {} at {vpls} VPLs", names.join(" or ")), verdict: Verdict::NotInRun }
}

/// Pixels of the screen and of the indirect buffer (per-pixel costs).
#[derive(Clone, Copy, Debug)]
pub struct Pixels {
    pub screen: f64,
    pub indirect: f64,
}

impl Pixels {
    pub fn of(plan: &Plan) -> Pixels {
        let px = |s: (u32, u32)| s.0 as f64 * s.1 as f64;
        Pixels { screen: px(plan.size), indirect: px(plan.indirect_size) }
    }
}

/// Every goal, at `vpls` VPLs, from the rows measured.
pub fn goals(rows: &[Row], vpls: u32, pixels: Pixels) -> Vec<Goal> {
    let mut out = Vec::new();
    let (base, goal) = (BASE_PATTERN, GOAL_PATTERN);
    let pair = |t: Technique| find(rows, t, vpls, base).zip(find(rows, t, vpls, goal));
    let both = |t: Technique| [(t, base), (t, goal)];
    for (t, min) in [(Technique::Rsm, MIN_SPEEDUP_RSM), (Technique::Sii, MIN_SPEEDUP_SII)] {
        let g = format!("{} {goal} ≥ {min}× faster than {base} (thesis_ms)", t.name());
        out.push(match pair(t) {
            None => missing(g, &both(t), vpls),
            Some((a, b)) => {
                let x = a.thesis_ms.median / b.thesis_ms.median;
                Goal {
                    goal: g,
                    figure: format!("{x:.1}× ({:.2} ms / {:.2} ms)", a.thesis_ms.median, b.thesis_ms.median),
                    verdict: Verdict::of(x >= min),
                }
            }
        });
    }
    out.push(blur_goal(rows, vpls, pixels));
    out.push(upsample_goal(rows, vpls));
    let coherent_vpls = vpls / GOAL_SUB_BUFFERS;
    let g = format!(
        "rsm: the interleaved gather at {goal} ≤ {MAX_GATHER_OVER_COHERENT}× the same samples per pixel coherently ({base} at {coherent_vpls} VPLs)"
    );
    out.push(match find(rows, Technique::Rsm, vpls, goal).zip(find(rows, Technique::Rsm, coherent_vpls, base)) {
        None => Goal {
            goal: g,
            figure: format!("no rsm {goal} at {vpls} VPLs or rsm {base} at {coherent_vpls} VPLs"),
            verdict: Verdict::NotInRun,
        },
        Some((a, b)) => match a.stage("gather").zip(b.stage("gather")) {
            None => Goal { goal: g, figure: "no gather stage".into(), verdict: Verdict::NotInRun },
            Some((a, b)) => {
                let x = a.ms.median / b.ms.median;
                Goal {
                    goal: g,
                    figure: format!("{x:.2}× ({:.2} ms / {:.2} ms)", a.ms.median, b.ms.median),
                    verdict: Verdict::of(x <= MAX_GATHER_OVER_COHERENT),
                }
            }
        },
    });
    for t in [Technique::Rsm, Technique::Sii] {
        let g = format!(
            "{}: {} ≤ {:.0}% of the {goal} thesis_ms (issue 18)",
            t.name(),
            INTERLEAVING_STAGES.join(" + "),
            100.0 * MAX_INTERLEAVING_SHARE
        );
        out.push(match find(rows, t, vpls, goal) {
            None => missing(g, &[(t, goal)], vpls),
            Some(r) => {
                let own: f64 = INTERLEAVING_STAGES.iter().filter_map(|n| r.stage(n)).map(|s| s.ms.median).sum();
                let share = own / r.thesis_ms.median;
                Goal {
                    goal: g,
                    figure: format!("{:.1}% ({own:.2} of {:.2} ms)", 100.0 * share, r.thesis_ms.median),
                    verdict: Verdict::of(share <= MAX_INTERLEAVING_SHARE),
                }
            }
        });
    }
    let error_goals: [(Technique, &str, f64, &str); 4] = [
        (Technique::Rsm, "RMSE", PREVIOUS_RMSE_RSM, "previous"),
        (Technique::Sii, "RMSE", PREVIOUS_RMSE_SII, "previous"),
        (Technique::Rsm, "mean FLIP", PREVIOUS_FLIP_RSM, "previous"),
        (Technique::Sii, "mean FLIP", MAX_FLIP_SII, "goal"),
    ];
    for (t, metric, limit, kind) in error_goals {
        let g = format!("{} {goal}: {metric} against exhaustive ≤ {limit} ({kind})", t.name());
        out.push(match find(rows, t, vpls, goal) {
            None => missing(g, &[(t, goal)], vpls),
            Some(r) => {
                let v = if metric == "RMSE" { r.vs_exhaustive.rmse } else { r.vs_exhaustive.flip_mean };
                Goal { goal: g, figure: format!("{v:.4}"), verdict: Verdict::of(v <= limit) }
            }
        });
    }
    out
}

/// The blur's per-pixel cost over the composite's, at `vpls` VPLs without
/// visibility, at every pattern: the worst, and each technique's at the
/// goal's pattern.
fn blur_goal(rows: &[Row], vpls: u32, pixels: Pixels) -> Goal {
    let g = format!(
        "blur ≤ {MAX_BLUR_OVER_COMPOSITE}× composite per pixel (both passes per indirect pixel over the composite per screen pixel, medians), every pattern"
    );
    let ratio = |r: &Row| {
        let blur = r.stage("blur")?.ms.median / pixels.indirect;
        Some(blur / (r.stage("composite")?.ms.median / pixels.screen))
    };
    let measured = rows.iter().filter(|r| r.config.vpls == vpls && !r.config.has_visibility());
    let worst = measured.filter_map(|r| ratio(r).map(|x| (r, x))).max_by(|a, b| a.1.total_cmp(&b.1));
    let Some((worst_row, worst)) = worst else {
        return Goal { goal: g, figure: format!("no interleaved configuration at {vpls} VPLs"), verdict: Verdict::NotInRun };
    };
    let at_goal: Vec<String> = [Technique::Rsm, Technique::Sii]
        .iter()
        .filter_map(|&t| find(rows, t, vpls, GOAL_PATTERN).map(|r| format!("{} {}×", t.name(), opt(ratio(r), 2))))
        .collect();
    Goal {
        goal: g,
        figure: format!("worst {worst:.2}× ({}); at {GOAL_PATTERN}: {}", worst_row.label(), at_goal.join(", ")),
        verdict: Verdict::of(worst <= MAX_BLUR_OVER_COMPOSITE),
    }
}

/// upsample / composite (medians) in every configuration that has both: the
/// worst, and each technique's at the goal's pattern.
fn upsample_goal(rows: &[Row], vpls: u32) -> Goal {
    let g = format!("upsample ≤ {MAX_UPSAMPLE_OVER_COMPOSITE}× composite (medians), every configuration");
    let ratio = |r: &Row| Some(r.stage("upsample")?.ms.median / r.stage("composite")?.ms.median);
    let worst = rows.iter().filter_map(|r| ratio(r).map(|x| (r, x))).max_by(|a, b| a.1.total_cmp(&b.1));
    let Some((worst_row, worst)) = worst else {
        return Goal { goal: g, figure: "no configuration with an upsample and a composite".into(), verdict: Verdict::NotInRun };
    };
    let at_goal: Vec<String> = [Technique::Rsm, Technique::Sii]
        .iter()
        .filter_map(|&t| find(rows, t, vpls, GOAL_PATTERN).map(|r| format!("{} {}×", t.name(), opt(ratio(r), 2))))
        .collect();
    let at_goal = if at_goal.is_empty() {
        format!("no {GOAL_PATTERN} at {vpls} VPLs")
    } else {
        format!("at {GOAL_PATTERN}, {vpls} VPLs: {}", at_goal.join(", "))
    };
    Goal {
        goal: g,
        figure: format!("worst {worst:.2}× ({}); {at_goal}", worst_row.label()),
        verdict: Verdict::of(worst <= MAX_UPSAMPLE_OVER_COMPOSITE),
    }
}

/// The section: what the goals were set for, this run's sizes and VPL
/// count, and the table; `runs` is how many runs measured the rows (a
/// resumed bench's ratios mix runs).
pub(super) fn goals_section(s: &mut String, plan: &Plan, rows: &[Row], runs: usize) {
    let _ = writeln!(s, "## Goals (issue 28: interleaving's own stages at the cost of a copy)\n");
    let Some(vpls) = goal_vpls(rows) else {
        let _ = writeln!(s, "No configuration measured yet.\n");
        return;
    };
    let size = |p: (u32, u32)| format!("{}x{}", p.0, p.1);
    let thesis_sizes = plan.size == (1280, 768) && plan.indirect_size == (512, 512) && plan.rsm_size == (1280, 768);
    let _ = writeln!(
        s,
        "Set for lavapipe at the thesis' sizes (1280x768, indirect 512x512, RSM 1280x768), {GOAL_VPLS} VPLs, one run, as ratios between its configurations. This bench: screen {}, indirect {}, RSM {}{}; judged at {vpls} VPLs{}{}.",
        size(plan.size),
        size(plan.indirect_size),
        size(plan.rsm_size),
        if thesis_sizes { " (the thesis' sizes)" } else { ", not the thesis' sizes" },
        if vpls == GOAL_VPLS { String::new() } else { format!(", the largest count in the run ({GOAL_VPLS} is not in it)") },
        if runs > 1 { format!("; measured over {runs} runs (resumed), so its ratios mix runs") } else { String::new() }
    );
    let _ = writeln!(
        s,
        "Issue 18's RSM and SII {GOAL_PATTERN} ≥ 25× over {BASE_PATTERN} (thesis_ms) and lighting ≥ 50× are withdrawn: the same samples per pixel done coherently already take 1/30–1/35 of the {BASE_PATTERN} gather on lavapipe. In their place, the costs of interleaving's own stages per pixel against the composite (which reads three images and writes one), the interleaved gather against its coherent twin (`rsm {BASE_PATTERN}` at {} VPLs, measured besides the grid), and the speed-ups they lead to.",
        GOAL_VPLS / GOAL_SUB_BUFFERS
    );
    let [ps, pi, pr] = PREVIOUS_SIZES;
    let _ = writeln!(
        s,
        "The previous error figures (RMSE rsm {PREVIOUS_RMSE_RSM}, sii {PREVIOUS_RMSE_SII}; FLIP rsm {PREVIOUS_FLIP_RSM}) were measured at screen {}, indirect {}, RSM {}, {GOAL_VPLS} VPLs (near the quick preset's 480x288, 192x192, 480x288); errors at other sizes compare only roughly.\n",
        size(ps),
        size(pi),
        size(pr)
    );
    let _ = writeln!(s, "| goal | measured | verdict |");
    let _ = writeln!(s, "|---|---|---|");
    for g in goals(rows, vpls, Pixels::of(plan)) {
        let _ = writeln!(s, "| {} | {} | {} |", g.goal, g.figure, g.verdict.text());
    }
    let _ = writeln!(s);
}

#[cfg(test)]
mod tests {
    use super::super::tests::row;
    use super::*;
    use crate::bench::row::StageRow;
    use crate::timings::Summary;
    use Technique::{Rsm, Sii};

    fn stage(name: &str, ms: f64) -> StageRow {
        StageRow { name: name.into(), ms: Summary { median: ms, min: ms, max: ms }, statistics: None }
    }

    fn with(mut r: Row, stages: &[(&str, f64)], rmse: f64, flip: f64) -> Row {
        r.stages = stages.iter().map(|&(n, ms)| stage(n, ms)).collect();
        r.vs_exhaustive.rmse = rmse;
        r.vs_exhaustive.flip_mean = flip;
        r
    }

    /// A grid at 1024 VPLs: RSM meets its speed goals, SII misses them; the
    /// figures are the ratios of the rows' medians.
    fn grid() -> Vec<Row> {
        vec![
            with(row(Rsm, 1024, (1, 1), 1000.0, 0.0), &[("gather", 990.0), ("upsample", 3.0), ("composite", 2.0)], 0.03, 0.09),
            // The coherent twin of rsm 1024 8x8.
            with(row(Rsm, 16, (1, 1), 30.0, 0.0), &[("gather", 14.0), ("upsample", 1.0), ("composite", 2.0)], 0.05, 0.1),
            with(
                row(Rsm, 1024, (8, 8), 20.0, 5.0),
                &[("split", 1.0), ("gather", 15.0), ("merge", 1.0), ("blur", 2.0), ("upsample", 2.0), ("composite", 2.0)],
                0.025,
                0.08,
            ),
            with(
                row(Sii, 1024, (1, 1), 400.0, 0.0),
                &[("vpl_select", 1.0), ("splat_depth", 9.0), ("splat", 391.0), ("upsample", 4.0), ("composite", 2.0)],
                0.02,
                0.03,
            ),
            with(
                row(Sii, 1024, (8, 8), 40.0, 5.0),
                &[
                    ("vpl_select", 1.0),
                    ("split", 2.0),
                    ("splat_depth", 2.0),
                    ("splat", 18.0),
                    ("discontinuity", 3.0),
                    ("blur", 8.0),
                    ("upsample", 2.5),
                    ("composite", 2.0),
                ],
                0.019,
                0.031,
            ),
        ]
    }

    const PIXELS: Pixels = Pixels { screen: 1.0, indirect: 1.0 };

    #[test]
    fn figures_and_verdicts_follow_the_rows() {
        let rows = grid();
        assert_eq!(goal_vpls(&rows), Some(1024));
        let g = goals(&rows, 1024, PIXELS);
        let got: Vec<(&str, Verdict)> = g.iter().map(|g| (g.figure.as_str(), g.verdict)).collect();
        use Verdict::*;
        assert_eq!(
            got,
            [
                ("50.0× (1000.00 ms / 20.00 ms)", Met),
                ("10.0× (400.00 ms / 40.00 ms)", NotMet),
                // blur over composite per pixel (both one pixel here): 2 / 2, 8 / 2.
                ("worst 4.00× (sii 1024 VPLs 8x8); at 8x8: rsm 1.00×, sii 4.00×", NotMet),
                ("worst 2.00× (sii 1024 VPLs 1x1); at 8x8, 1024 VPLs: rsm 1.00×, sii 1.25×", NotMet),
                // gather 15 at 8x8 over 14 at 1x1 with 1024 / 64 VPLs.
                ("1.07× (15.00 ms / 14.00 ms)", Met),
                // split 1 + merge 1 + blur 2 (no discontinuity) of 20.
                ("20.0% (4.00 of 20.00 ms)", Met),
                // split 2 + discontinuity 3 + blur 8 (no merge) of 40.
                ("32.5% (13.00 of 40.00 ms)", NotMet),
                ("0.0250", Met),
                ("0.0190", NotMet),
                ("0.0800", Met),
                ("0.0310", NotMet),
            ]
        );
        assert_eq!(g[0].goal, "rsm 8x8 ≥ 22× faster than 1x1 (thesis_ms)");
        assert_eq!(g[1].goal, "sii 8x8 ≥ 26× faster than 1x1 (thesis_ms)");
        assert_eq!(g[6].goal, "sii: split + merge + discontinuity + blur ≤ 25% of the 8x8 thesis_ms (issue 18)");
        // The per-pixel ratio scales with the buffers' pixels.
        let quarter = Pixels { screen: 4.0, indirect: 1.0 };
        assert!(goals(&rows, 1024, quarter)[2].figure.starts_with("worst 16.00× (sii 1024 VPLs 8x8)"));
        // Exactly at a threshold is met.
        let mut rows = grid();
        rows[4].vs_exhaustive.flip_mean = MAX_FLIP_SII;
        assert_eq!(goals(&rows, 1024, PIXELS)[10].verdict, Met);
    }

    #[test]
    fn goals_without_their_rows_are_not_in_this_run() {
        // No 1x1 and no SII, at 256 VPLs only.
        let rows: Vec<Row> = grid()
            .into_iter()
            .filter(|r| r.config.technique == Rsm && r.config.pattern == (8, 8))
            .map(|mut r| {
                r.config.vpls = 256;
                r
            })
            .collect();
        assert_eq!(goal_vpls(&rows), Some(256));
        let g = goals(&rows, 256, PIXELS);
        let verdicts: Vec<Verdict> = g.iter().map(|g| g.verdict).collect();
        use Verdict::*;
        assert_eq!(verdicts, [NotInRun, NotInRun, Met, Met, NotInRun, Met, NotInRun, Met, NotInRun, Met, NotInRun]);
        assert_eq!(g[0].figure, "no rsm 1x1 or rsm 8x8 at 256 VPLs");
        assert_eq!(g[3].figure, "worst 1.00× (rsm 256 VPLs 8x8); at 8x8, 256 VPLs: rsm 1.00×");
        assert_eq!(g[4].figure, "no rsm 8x8 at 256 VPLs or rsm 1x1 at 4 VPLs");
        assert_eq!(g[6].figure, "no sii 8x8 at 256 VPLs");
        assert_eq!(goal_vpls(&[]), None);
    }
}

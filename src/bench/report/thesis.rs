//! The thesis' tables (section 5; GeForce GT 525M, D3D10, 1280x768, RSM
//! 1280x768, indirect 512x512), at 64, 128, 256, 512, 768, 1024 VPLs, and the
//! bench's findings set beside them.
use super::{big, find, opt};
use crate::bench::plan::THESIS_VPLS as VPLS;
use crate::bench::row::Row;
use crate::domain::Technique;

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

/// The bench's findings set beside the thesis', one sentence each, from the
/// rows measured; each says what was compared. `patterns` are in plan order
/// (1x1 first, then by N·M), so the last is the largest.
pub(super) fn comparisons(
    rows: &[Row],
    techniques: &[Technique],
    patterns: &[String],
    min_vpls: u32,
    max_vpls: u32,
) -> Vec<String> {
    let mut out = Vec::new();
    let interleaved: Vec<&String> = patterns.iter().filter(|p| *p != "1x1").collect();
    let largest = interleaved.last().copied();
    // Against the thesis: thesis_ms (its span, without the upsample); the
    // whole indirect cost's ratio is said beside it.
    let ratio = |t: Technique, v: u32, p: &str| -> Option<f64> {
        Some(find(rows, t, v, p)?.thesis_ms.median / find(rows, t, v, "1x1")?.thesis_ms.median)
    };
    let indirect_ratio = |t: Technique, v: u32, p: &str| -> Option<f64> {
        Some(find(rows, t, v, p)?.indirect_ms.median / find(rows, t, v, "1x1")?.indirect_ms.median)
    };
    let th_ratio =
        |t: Technique, v: u32, p: &str| -> Option<f64> { Some(at(time_s(t.name(), p), v)? / at(time_s(t.name(), "1x1"), v)?) };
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
                "**{} at {p}, {max_vpls} VPLs**: time ratio {r:.3} ({}) against the thesis' {} — {verdict} (thesis_ms; indirect_ms, with the upsample: {}).",
                t.name(),
                faster(r),
                opt(th, 3),
                opt(indirect_ratio(t, max_vpls, p), 3)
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
            "**{} at {min_vpls} VPLs** (thesis_ms ratios, ours [thesis'] {{indirect_ms}}: {}): {verdict}. Interleaving's own stages (split, merge, discontinuity, blur; none depends on the VPL count) cost {} ms at {}, and the stages it does not divide (vpl_select, upsample) {} ms, against a lighting stage of {} ms not interleaved.",
            t.name(),
            ours.iter()
                .map(|(p, r)| {
                    format!("{p} {r:.2} [{}] {{{}}}", opt(th_ratio(t, min_vpls, p), 2), opt(indirect_ratio(t, min_vpls, p), 2))
                })
                .collect::<Vec<_>>()
                .join(", "),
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
        let ssd_at = |vpls| find(rows, t, vpls, p).and_then(|r| r.vs_not_interleaved).map(|m| m.ssd);
        if let (Some(a), Some(b)) = (ssd_at(min_vpls), ssd_at(max_vpls)) {
            if min_vpls != max_vpls {
                let ours = trend(a, b);
                let table = ssd(t.name(), p);
                let th = at(table, min_vpls).zip(at(table, max_vpls));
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
        let ours: Vec<(&String, f64)> = interleaved
            .iter()
            .filter_map(|p| find(rows, t, max_vpls, p).and_then(|r| Some((*p, r.vs_not_interleaved?.ssd))))
            .collect();
        if ours.len() >= 2 {
            let grows = |v: &[f64]| v.windows(2).all(|w| w[1] >= w[0]);
            let theirs: Vec<f64> = ours.iter().filter_map(|(p, _)| at(ssd(t.name(), p), max_vpls)).collect();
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

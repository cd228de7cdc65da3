//! The report's PNG charts (plotters, drawn into a buffer that the image
//! crate encodes) and the side-by-side image of the indirect buffers.
use super::plan::{dedup, Config, Plan};
use super::report::{pareto_front, pareto_front_groundtruth};
use super::row::Row;
use crate::domain::Technique;
use crate::output::write_png;
use crate::{Error, Result};
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// DejaVu Sans, copied from the system by build.rs.
const FONT: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/chart_font.ttf"));
const FAMILY: &str = "sans-serif";

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The font was parsed when it was embedded; failing here is a build defect.
        plotters::style::register_font(FAMILY, FontStyle::Normal, FONT)
            .unwrap_or_else(|_| panic!("the embedded chart font does not parse"));
    });
}

/// One colour per pattern, in plan order (Okabe–Ito, readable by the colour-blind).
const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 0, 0),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 158, 115),
    RGBColor(213, 94, 0),
    RGBColor(0, 114, 178),
    RGBColor(204, 121, 167),
];

/// A chart written to the report.
pub struct Chart {
    /// Relative to the report folder.
    pub file: String,
    pub title: String,
}

fn chart_err<E: std::fmt::Display>(path: &Path) -> impl Fn(E) -> Error + '_ {
    move |e| Error::Write { path: path.to_path_buf(), source: std::io::Error::other(format!("drawing the chart: {e}")) }
}

/// Draws `w`×`h` with `draw` into a white RGB buffer and writes it as a PNG.
fn png(
    path: &Path,
    (w, h): (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend, plotters::coord::Shift>) -> Result<()>,
) -> Result<()> {
    register_font();
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        draw(&root)?;
        root.present().map_err(chart_err(path))?;
    }
    write_png(path, w, h, &buf)
}

fn techniques(rows: &[Row]) -> Vec<Technique> {
    dedup(rows.iter().map(|r| r.config.technique).collect())
}

fn patterns(rows: &[Row]) -> Vec<String> {
    dedup(rows.iter().map(|r| r.config.pattern_name()).collect())
}

/// An axis label with three significant digits (none after the point from 100 up).
fn tick(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return "0".into();
    }
    let digits = (2 - v.abs().log10().floor() as i32).max(0) as usize;
    format!("{v:.digits$}")
}

/// The series' legend, boxed, at `position`.
fn legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> std::result::Result<(), String> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FAMILY, 13))
        .draw()
        .map_err(|e| e.to_string())
}

/// A value against VPL count, one panel per technique, one line per pattern
/// (as the thesis' graphs). `skip_1x1` leaves out the non-interleaved line
/// where it is zero by definition.
fn per_pattern(path: &Path, rows: &[Row], y_desc: &str, value: &dyn Fn(&Row) -> f64, skip_1x1: bool) -> Result<()> {
    let techniques = techniques(rows);
    let patterns: Vec<String> = patterns(rows).into_iter().filter(|p| !(skip_1x1 && p == "1x1")).collect();
    let size = (560 * techniques.len().max(1) as u32, 420);
    png(path, size, |root| {
        let e = chart_err(path);
        root.fill(&WHITE).map_err(&e)?;
        let panels = root.split_evenly((1, techniques.len().max(1)));
        for (panel, t) in panels.iter().zip(&techniques) {
            let mine: Vec<&Row> = rows.iter().filter(|r| r.config.technique == *t).collect();
            let x_max = mine.iter().map(|r| r.config.vpls).max().unwrap_or(1) as f64 * 1.05;
            let y_max = mine
                .iter()
                .filter(|r| patterns.contains(&r.config.pattern_name()))
                .map(|r| value(r))
                .filter(|v| v.is_finite())
                .fold(0.0, f64::max);
            let y_max = if y_max > 0.0 { y_max * 1.08 } else { 1.0 };
            let mut chart = ChartBuilder::on(panel)
                .caption(format!("{} — {y_desc}", t.name()), (FAMILY, 18))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(64)
                .build_cartesian_2d(0.0..x_max, 0.0..y_max)
                .map_err(&e)?;
            chart
                .configure_mesh()
                .max_light_lines(2)
                .x_label_formatter(&|v| format!("{v:.0}"))
                .y_label_formatter(&|v| tick(*v))
                .x_desc("VPLs")
                .y_desc(y_desc)
                .label_style((FAMILY, 13))
                .axis_desc_style((FAMILY, 14))
                .draw()
                .map_err(&e)?;
            for (k, p) in patterns.iter().enumerate() {
                let mut pts: Vec<(f64, f64)> = mine
                    .iter()
                    .filter(|r| r.config.pattern_name() == *p)
                    .map(|r| (r.config.vpls as f64, value(r)))
                    .filter(|(_, v)| v.is_finite())
                    .collect();
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                let color = PALETTE[k % PALETTE.len()];
                chart
                    .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
                    .map_err(&e)?
                    .label(p.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2)));
                chart.draw_series(pts.iter().map(|&q| Circle::new(q, 3, color.filled()))).map_err(&e)?;
            }
            legend(&mut chart, SeriesLabelPosition::UpperLeft).map_err(chart_err(path))?;
        }
        Ok(())
    })
}

/// What a speed-against-error chart plots on its error axis.
struct ErrorAxis {
    caption: &'static str,
    desc: &'static str,
    value: fn(&Row) -> f64,
    /// The front's rows (indices into the rows plotted).
    front: fn(&[Row]) -> Vec<usize>,
}

/// Every configuration's indirect time against an error, with the Pareto
/// front (no other configuration both faster and more accurate).
fn speed_vs_error(path: &Path, rows: &[Row], axis: &ErrorAxis) -> Result<()> {
    let patterns = patterns(rows);
    png(path, (900, 600), |root| {
        let e = chart_err(path);
        root.fill(&WHITE).map_err(&e)?;
        let times: Vec<f64> = rows.iter().map(|r| r.indirect_ms.median).filter(|t| *t > 0.0).collect();
        let (t_min, t_max) = (times.iter().copied().fold(f64::INFINITY, f64::min), times.iter().copied().fold(0.0, f64::max));
        let (t_min, t_max) = if t_min.is_finite() && t_max > t_min { (t_min / 1.2, t_max * 1.2) } else { (0.1, 10.0) };
        let f_max = rows.iter().map(axis.value).filter(|v| v.is_finite()).fold(0.0, f64::max);
        let f_max = if f_max > 0.0 { f_max * 1.1 } else { 1.0 };
        let mut chart = ChartBuilder::on(root)
            .caption(axis.caption, (FAMILY, 20))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d((t_min..t_max).log_scale(), 0.0..f_max)
            .map_err(&e)?;
        chart
            .configure_mesh()
            .max_light_lines(2)
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
            .x_desc("indirect_ms (median, log scale)")
            .y_desc(axis.desc)
            .label_style((FAMILY, 13))
            .axis_desc_style((FAMILY, 14))
            .draw()
            .map_err(&e)?;
        let point = |r: &Row| (r.indirect_ms.median, (axis.value)(r));
        for (k, p) in patterns.iter().enumerate() {
            let color = PALETTE[k % PALETTE.len()];
            let of = |t: Technique| {
                rows.iter()
                    .filter(move |r| {
                        r.config.pattern_name() == *p
                            && r.config.technique == t
                            && !r.config.has_visibility()
                            && (axis.value)(r).is_finite()
                    })
                    .map(point)
            };
            chart
                .draw_series(of(Technique::Rsm).map(|q| Circle::new(q, 5, color.filled())))
                .map_err(&e)?
                .label(p.to_string())
                .legend(move |(x, y)| Circle::new((x + 8, y), 5, color.filled()));
            chart.draw_series(of(Technique::Sii).map(|q| TriangleMarker::new(q, 6, color.filled()))).map_err(&e)?;
            // Rows with VPL visibility: a cross in the pattern's colour,
            // labelled with the technique and visibility.
            let visible: Vec<&Row> = rows
                .iter()
                .filter(|r| r.config.pattern_name() == *p && r.config.has_visibility() && (axis.value)(r).is_finite())
                .collect();
            chart.draw_series(visible.iter().map(|r| Cross::new(point(r), 7, color.stroke_width(2)))).map_err(&e)?;
            chart
                .draw_series(visible.iter().map(|r| {
                    let label = format!("{} {} {}", r.config.technique.name(), r.config.vpls, r.config.visibility.name());
                    EmptyElement::at(point(r)) + Text::new(label, (9, -6), (FAMILY, 12).into_font().color(&BLACK))
                }))
                .map_err(&e)?;
        }
        if rows.iter().any(|r| r.config.has_visibility() && (axis.value)(r).is_finite()) {
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                .map_err(&e)?
                .label("× with VPL visibility (labelled)")
                .legend(|(x, y)| Cross::new((x + 8, y), 6, BLACK.stroke_width(2)));
        }
        let front: Vec<(f64, f64)> = (axis.front)(rows).into_iter().map(|i| point(&rows[i])).collect();
        chart
            .draw_series(LineSeries::new(front.clone(), BLACK.stroke_width(1)))
            .map_err(&e)?
            .label("Pareto front (● rsm, ▲ sii)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK.stroke_width(1)));
        chart.draw_series(front.iter().map(|&q| Circle::new(q, 9, BLACK.stroke_width(1)))).map_err(&e)?;
        legend(&mut chart, SeriesLabelPosition::UpperRight).map_err(chart_err(path))?;
        Ok(())
    })
}

/// Writes every chart into DIR/charts/.
pub fn write_all(dir: &Path, rows: &[Row]) -> Result<Vec<Chart>> {
    let charts = dir.join("charts");
    let mut out = Vec::new();
    let mut add = |file: &str, title: &str| {
        out.push(Chart { file: format!("charts/{file}"), title: title.to_string() });
        charts.join(file)
    };
    // (file, title, y axis, value, leave out 1x1 where it is zero by definition)
    type Value = fn(&Row) -> f64;
    let per_vpl_count: [(&str, &str, &str, Value, bool); 4] = [
        ("time_vs_vpls.png", "indirect time against VPL count", "indirect_ms (median)", |r| r.indirect_ms.median, false),
        ("rmse_vs_vpls.png", "RMSE against exhaustive", "RMSE against exhaustive", |r| r.vs_exhaustive.rmse, false),
        (
            "flip_vs_vpls.png",
            "mean FLIP against exhaustive",
            "mean FLIP against exhaustive",
            |r| r.vs_exhaustive.flip_mean,
            false,
        ),
        (
            "ssd_vs_vpls.png",
            "thesis SSD against the same technique at 1x1",
            "SSD against 1x1 (thesis)",
            |r| r.vs_not_interleaved.map_or(f64::NAN, |m| m.ssd),
            true,
        ),
    ];
    // The thesis' grid: visibility rows are only on the chart against the
    // ground truth (against exhaustive, which has no visibility, the bias
    // they remove would count as error).
    let all = rows;
    let plain: Vec<Row> = rows.iter().filter(|r| !r.config.has_visibility()).cloned().collect();
    let rows = &plain[..];
    for (file, title, y_desc, value, skip_1x1) in per_vpl_count {
        per_pattern(&add(file, title), rows, y_desc, &value, skip_1x1)?;
    }
    let flip = ErrorAxis {
        caption: "speed against error (every configuration)",
        desc: "mean FLIP against exhaustive",
        value: |r| r.vs_exhaustive.flip_mean,
        front: pareto_front,
    };
    speed_vs_error(&add("speed_vs_error.png", "speed against error, Pareto front marked"), rows, &flip)?;
    if all.iter().any(|r| r.vs_groundtruth.is_some()) {
        let truth = ErrorAxis {
            caption: "speed against error against the ground truth",
            desc: "RMSE against the ground truth (its noise out)",
            value: |r| r.vs_groundtruth.as_ref().map_or(f64::NAN, |g| g.rmse_corrected),
            front: pareto_front_groundtruth,
        };
        let title =
            "speed against RMSE against the ground truth (visibility), Pareto front marked, rows with VPL visibility as crosses";
        speed_vs_error(&add("speed_vs_groundtruth_error.png", title), all, &truth)?;
    }
    Ok(out)
}

/// DIR/images/side_by_side.png: at the largest VPL count, one row per
/// technique: the exhaustive reference, then each pattern, as displayed
/// (the bench's exposure, clamped). None until one such image exists.
pub fn side_by_side(dir: &Path, plan: &Plan, rows: &[Row]) -> Result<Option<String>> {
    let Some(&max_vpls) = plan.vpls.iter().max() else { return Ok(None) };
    let techniques: Vec<Technique> = techniques(rows);
    let patterns = plan.patterns();
    let load = |id: &str| -> Option<image::RgbImage> { image::open(super::image_path(dir, id)).ok().map(|i| i.to_rgb8()) };
    let reference = load("exhaustive");
    let cell_w = 320u32.min(plan.size.0);
    let cell_h = (plan.size.1 as u64 * cell_w as u64 / plan.size.0 as u64).max(1) as u32;
    let label_h = 22;
    let (cols, nrows) = (patterns.len() as u32 + 1, techniques.len() as u32);
    if nrows == 0 {
        return Ok(None);
    }
    let (w, h) = (cols * (cell_w + 4) + 4, nrows * (cell_h + label_h + 4) + 4);
    let mut canvas = image::RgbImage::from_pixel(w, h, image::Rgb([255, 255, 255]));
    let mut labels = Vec::new();
    for (j, t) in techniques.iter().enumerate() {
        let y = 4 + j as u32 * (cell_h + label_h + 4);
        let mut cells = vec![(reference.clone(), "exhaustive".to_string())];
        for &pattern in &patterns {
            let c = Config { technique: *t, vpls: max_vpls, pattern, visibility: crate::domain::VplVisibility::None };
            cells.push((load(&c.id()), format!("{} {}", t.name(), c.pattern_name())));
        }
        for (i, (img, label)) in cells.into_iter().enumerate() {
            let x = 4 + i as u32 * (cell_w + 4);
            labels.push((x, y, label));
            if let Some(img) = img {
                let small = image::imageops::resize(&img, cell_w, cell_h, image::imageops::FilterType::Triangle);
                image::imageops::overlay(&mut canvas, &small, x as i64, (y + label_h) as i64);
            }
        }
    }
    let path: PathBuf = dir.join("images").join("side_by_side.png");
    let mut buf = canvas.into_raw();
    register_font();
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let e = chart_err(&path);
        for (x, y, label) in labels {
            root.draw(&Text::new(label, (x as i32 + 2, y as i32 + 3), (FAMILY, 15).into_font().color(&BLACK))).map_err(&e)?;
        }
        root.present().map_err(&e)?;
    }
    write_png(&path, w, h, &buf)?;
    Ok(Some("images/side_by_side.png".into()))
}

#[cfg(test)]
mod tests {
    #[test]
    fn ticks_have_three_significant_digits() {
        assert_eq!(super::tick(1600.0), "1600");
        assert_eq!(super::tick(12.5), "12.5");
        assert_eq!(super::tick(0.0213), "0.0213");
        assert_eq!(super::tick(0.0), "0");
    }
}

//! Interleaved sampling (SPEC §4): the split and merge are the layout of
//! src/interleave.rs bit for bit (so split → merge is the identity), the
//! lighting in place reads what the split would have written, 1x1
//! through every interleaving stage is the non-interleaved image, every
//! pattern keeps the energy (and the thesis' unweighted SII does not), the
//! blur never crosses a depth or normal edge, and the splats shade about
//! 1/(N·M) of the fragments.
mod common;
use common::gltf_files::write_quads;
use common::{indirect_source_pixel, render_checked_with};
use vplab::interleave::Layout;
use vplab::render::RenderRun;

const PATTERNS: [&str; 6] = ["1x1", "2x2", "2x4", "3x5", "4x4", "8x8"];

fn render(args: &[&str]) -> RenderRun {
    let mut all = vec!["--frames", "1", "--warmup", "0", "--exposure", "1"];
    all.extend(args);
    render_checked_with(&all, true)
}

fn pattern(p: &str) -> (u32, u32) {
    let (n, m) = p.split_once('x').unwrap();
    (n.parse().unwrap(), m.parse().unwrap())
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn mean(v: &[f32]) -> f64 {
    v.iter().map(|&x| x as f64).sum::<f64>() / v.len() as f64
}

/// For every pattern at indirect size `size` (output 64x48): the split
/// holds, at each split pixel, the G-buffer sample of the pixel the layout
/// puts there; the merge puts back each lit value where the layout took it
/// from; and the remap and direct implementations agree bit for bit.
fn split_and_merge_follow_the_layout(size: &str) {
    let (w, h) = pattern(size);
    let (out_w, out_h) = (64u32, 48u32);
    for p in PATTERNS {
        let mut runs = Vec::new();
        for split in ["direct", "remap"] {
            let args = [
                "--technique",
                "rsm",
                "--size",
                "64x48",
                "--indirect-size",
                size,
                "--rsm-size",
                "16x16",
                "--vpls",
                "64",
                "--pattern",
                p,
                "--interleave",
                "always",
                "--split",
                split,
                "--reconstruction",
                "gaussian",
            ];
            let run = render(&args);
            let il = run.interleave.as_ref().expect("the interleaving stages ran");
            let layout = Layout::new(pattern(p), w, h);
            let o = &run.outputs;
            for sy in 0..h {
                for sx in 0..w {
                    let (x, y) = (layout.x.unsplit(sx), layout.y.unsplit(sy));
                    let (low, full) = ((w as usize, h as usize), (out_w as usize, out_h as usize));
                    let g = 3 * indirect_source_pixel((y * w + x) as usize, low, full);
                    let s = 4 * (sy * w + sx) as usize;
                    for c in 0..3 {
                        let (position, normal) = (il.split_position.as_ref().unwrap(), il.split_normal.as_ref().unwrap());
                        assert_eq!(position[s + c].to_bits(), o.position[g + c].to_bits(), "{p} {split}: position");
                        assert_eq!(normal[s + c].to_bits(), o.normal[g + c].to_bits(), "{p} {split}: normal");
                    }
                    // The merge: merged(x, y) = lit(split(x, y)).
                    let m = 4 * (y * w + x) as usize;
                    assert_eq!(bits(&il.merged[m..m + 4]), bits(&il.lit[s..s + 4]), "{p} {split}: merged ({x},{y})");
                }
            }
            runs.push(run);
        }
        let (a, b) = (runs[0].interleave.as_ref().unwrap(), runs[1].interleave.as_ref().unwrap());
        assert_eq!(a.split_position, b.split_position, "{p}: remap and direct split positions differ");
        assert_eq!(a.split_normal, b.split_normal, "{p}: remap and direct split normals differ");
        assert_eq!(bits(&a.merged), bits(&b.merged), "{p}: remap and direct merges differ");
        assert_eq!(bits(&runs[0].outputs.indirect), bits(&runs[1].outputs.indirect), "{p}: remap and direct images differ");
        // What the remap costs: four lookup tables of 4 bytes per pixel.
        let lookups = runs[1].parameters["interleave"]["split_lookup_bytes"].as_u64().unwrap();
        assert_eq!(lookups, 4 * 4 * (w * h) as u64);
        assert_eq!(runs[0].parameters["interleave"]["split_lookup_bytes"].as_u64(), Some(0));
    }
}

#[test]
fn split_and_merge_follow_the_layout_512x512() {
    split_and_merge_follow_the_layout("512x512");
}

#[test]
fn split_and_merge_follow_the_layout_511x289() {
    split_and_merge_follow_the_layout("511x289");
}

#[test]
fn split_and_merge_follow_the_layout_7x3_and_1x1() {
    split_and_merge_follow_the_layout("7x3");
    split_and_merge_follow_the_layout("1x1");
}

#[test]
fn pattern_1x1_through_every_stage_is_the_non_interleaved_image() {
    let sizes = ["--size", "160x96", "--indirect-size", "61x47", "--rsm-size", "40x24", "--vpls", "48"];
    for technique in ["rsm", "sii"] {
        let plain = render(&[&["--technique", technique][..], &sizes].concat());
        assert!(plain.interleave.is_none());
        for (split, reconstruction) in [
            ("direct", "gaussian"),
            ("remap", "gaussian"),
            ("none", "gaussian"),
            ("none", "box"),
            ("direct", "box"),
            ("remap", "box"),
        ] {
            let args = [
                &["--technique", technique, "--interleave", "always", "--split", split, "--reconstruction", reconstruction][..],
                &sizes,
            ]
            .concat();
            let run = render(&args);
            let names: Vec<&str> = run.timings.stages.iter().map(|s| s.name.as_str()).collect();
            let gaussian = reconstruction == "gaussian";
            for (stage, present) in [("split", split != "none"), ("merge", gaussian), ("discontinuity", true), ("blur", true)] {
                assert_eq!(names.contains(&stage), present, "{technique} {split} {reconstruction}: {stage} stage in {names:?}");
            }
            let what = format!("{technique} {split} {reconstruction}");
            assert_eq!(bits(&run.outputs.indirect), bits(&plain.outputs.indirect), "{what}: 1x1 differs");
        }
    }
}

#[test]
fn every_pattern_keeps_the_energy_and_unscaled_subsets_lose_it() {
    let sizes = ["--size", "320x192", "--indirect-size", "128x128", "--rsm-size", "160x96", "--vpls", "256"];
    // The lit buffer's mean (in pixel order, before the reconstruction) and
    // the reconstruction's.
    let means = |run: &RenderRun| {
        let il = run.interleave.as_ref().unwrap();
        let red = |v: &[f32]| v.chunks(4).map(|c| c[0] as f64).sum::<f64>() / (v.len() / 4) as f64;
        (red(&il.merged), red(&il.blurred))
    };
    for technique in ["rsm", "sii"] {
        // 1x1 through the same stages.
        let (plain, _) = means(&render(&[&["--technique", technique, "--interleave", "always"][..], &sizes].concat()));
        assert!(plain > 0.0);
        for p in ["2x2", "2x4", "3x5", "4x4", "8x8"] {
            for assign in ["strided", "coherent"] {
                let args = [&["--technique", technique, "--pattern", p, "--vpl-assign", assign][..], &sizes].concat();
                let (lit, blurred) = means(&render(&args));
                let ratio = lit / plain;
                // One seed: within 3%, or 5% for coherent subsets, each of
                // which covers one region of the gather's disc, so that one
                // seed's image mean varies more (tests/unbiased.rs checks
                // the estimators' means over 16 seeds to 2.5%).
                let tolerance = if assign == "coherent" { 0.05 } else { 0.03 };
                assert!(
                    (ratio - 1.0).abs() < tolerance,
                    "{technique} {p} {assign}: mean lit value {ratio} of the non-interleaved"
                );
                // The reconstruction weighs every residue alike at edges,
                // so a surface's pixels next to an edge (the box's creases,
                // bright) are read by more of their neighbours than one
                // pattern's worth: it raises the image's mean, measured
                // on rsm 8x8 strided by 4.7, 3.5, 2.6, 3.0 % (seeds 1–4; the
                // Gaussian 2.1, 1.7, 1.3, 1.5 %; 4x4 1.0–1.4 %).
                assert!(
                    (blurred / lit - 1.0).abs() < 0.06,
                    "{technique} {p} {assign}: the reconstruction changes the mean by {:.2} %",
                    100.0 * (blurred / lit - 1.0)
                );
            }
        }
    }
    // The thesis' SII: each VPL keeps its full-estimate weight but lights
    // 1/(N·M) of the pixels, so the image holds about 1/(N·M) of the light.
    let plain = mean(&render(&[&["--technique", "sii"][..], &sizes].concat()).outputs.indirect);
    for p in ["2x2", "4x4"] {
        let (n, m) = pattern(p);
        let args = [&["--technique", "sii", "--pattern", p, "--subset-weights", "unscaled"][..], &sizes].concat();
        let ratio = mean(&render(&args).outputs.indirect) / plain;
        let expected = 1.0 / (n * m) as f64;
        assert!((ratio / expected - 1.0).abs() < 0.1, "unscaled {p}: {ratio} of the light, not about {expected}");
        assert!((ratio - 1.0).abs() > 0.02, "unscaled {p} passes the energy test");
    }
}

/// Sizes of the two blur tests.
const EDGE_SIZES: [&str; 8] = ["--size", "160x120", "--indirect-size", "80x60", "--rsm-size", "32x32", "--vpls", "128"];

/// Mean relative jump between horizontal neighbours that are both lit
/// (RGBA rows of `width`).
fn roughness(v: &[f32], width: u32) -> f64 {
    let (mut sum, mut count) = (0.0, 0);
    for (i, px) in v.chunks(4).enumerate() {
        if (i as u32 + 1).is_multiple_of(width) {
            continue;
        }
        let (a, b) = (px[0] as f64, v[4 * (i + 1)] as f64);
        if a > 0.0 && b > 0.0 {
            sum += (a - b).abs() / (a + b);
            count += 1;
        }
    }
    sum / count.max(1) as f64
}

/// Indirect values of the pixels whose world normal is `normal`, and of
/// those whose normal is not.
fn by_normal(run: &RenderRun, normal: [f32; 3]) -> (Vec<f32>, Vec<f32>) {
    let o = &run.outputs;
    let (mut on, mut off) = (Vec::new(), Vec::new());
    for i in 0..(o.width * o.height) as usize {
        let n = [o.normal[3 * i], o.normal[3 * i + 1], o.normal[3 * i + 2]];
        if n == [0.0; 3] {
            continue;
        }
        let e = o.indirect[3 * i..3 * i + 3].iter().cloned().fold(0.0f32, f32::max);
        let d: f32 = n.iter().zip(normal).map(|(a, b)| a * b).sum();
        if d > 0.999 {
            on.push(e);
        } else {
            off.push(e);
        }
    }
    (on, off)
}

#[test]
fn the_blur_never_crosses_a_normal_edge() {
    // The corner under a sun straight down: the wall is unlit, so only the
    // floor reflects, and only onto the wall (its own plane gets cos 0).
    // The floor's indirect light is exactly zero, next to a lit wall.
    let base = [&["--scene", "corner", "--sun", "0,-1,0:1"][..], &EDGE_SIZES].concat();
    for technique in ["rsm", "sii"] {
        let plain = render(&[&["--technique", technique][..], &base].concat());
        let (floor, wall) = by_normal(&plain, [0.0, 1.0, 0.0]);
        assert!(floor.iter().all(|&e| e == 0.0), "{technique}: the premise (an unlit floor) fails");
        assert!(wall.iter().cloned().fold(0.0, f32::max) > 0.0);
        for (p, reconstruction) in [("4x4", "box"), ("8x8", "box"), ("3x5", "box"), ("8x8", "gaussian"), ("3x5", "gaussian")] {
            let args = [&["--technique", technique, "--pattern", p, "--reconstruction", reconstruction][..], &base].concat();
            let run = render(&args);
            let p = format!("{p} {reconstruction}");
            let (floor, wall) = by_normal(&run, [0.0, 1.0, 0.0]);
            let leaked = floor.iter().filter(|&&e| e != 0.0).count();
            assert_eq!(leaked, 0, "{technique} {p}: {leaked} floor pixels took light from the wall");
            assert!(mean(&wall) > 0.5 * mean(&by_normal(&plain, [0.0, 1.0, 0.0]).1), "{technique} {p}: the wall lost its light");
            // And the blur does blur: the pattern's pixel-to-pixel jumps
            // on the lit wall shrink.
            let il = run.interleave.as_ref().unwrap();
            let (before, after) = (roughness(&il.merged, il.width), roughness(&il.blurred, il.width));
            assert!(after < 0.5 * before, "{technique} {p}: the blur left jumps of {after} (before: {before})");
        }
    }
}

#[test]
fn the_blur_never_crosses_a_depth_edge() {
    // Two planes facing the camera side by side, a depth jump of 1 m apart
    // (the same normal), and a sunlit floor strip between their depths:
    // the strip lights the far plane and lies behind the near one, whose
    // indirect light is exactly zero.
    let near = [[-1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 1.0, 0.0]];
    let far = [[0.0, 0.0, -1.0], [1.0, 0.0, -1.0], [1.0, 1.0, -1.0], [0.0, 1.0, -1.0]];
    let strip = [[0.0, 0.0, -1.0], [1.0, 0.0, -1.0], [1.0, 0.0, -0.2], [0.0, 0.0, -0.2]];
    let dir = tempfile::tempdir().unwrap();
    let path = write_quads(dir.path(), "step.gltf", &[near, far, strip]);
    let base = [&["--scene", &path, "--sun", "0,-1,0:1", "--camera", "0,0.5,3:0,0.5,0:40"][..], &EDGE_SIZES].concat();
    // The near plane's pixels: normal +z and depth z = 0.
    let near_plane = |run: &RenderRun| -> (Vec<f32>, Vec<f32>) {
        let o = &run.outputs;
        let (mut near, mut far) = (Vec::new(), Vec::new());
        for i in 0..(o.width * o.height) as usize {
            if o.normal[3 * i + 2] < 0.999 {
                continue;
            }
            let e = o.indirect[3 * i..3 * i + 3].iter().cloned().fold(0.0f32, f32::max);
            if o.position[3 * i + 2].abs() < 1e-4 {
                near.push(e);
            } else {
                far.push(e);
            }
        }
        (near, far)
    };
    for technique in ["rsm", "sii"] {
        let plain = render(&[&["--technique", technique][..], &base].concat());
        let (near, far) = near_plane(&plain);
        assert!(!near.is_empty() && !far.is_empty(), "{technique}: both planes in view");
        assert!(near.iter().all(|&e| e == 0.0), "{technique}: the premise (an unlit near plane) fails");
        assert!(mean(&far) > 0.0);
        for (p, reconstruction) in [("4x4", "box"), ("8x8", "box"), ("8x8", "gaussian")] {
            let args = [&["--technique", technique, "--pattern", p, "--reconstruction", reconstruction][..], &base].concat();
            let run = render(&args);
            let p = format!("{p} {reconstruction}");
            let (near, far_lit) = near_plane(&run);
            let leaked = near.iter().filter(|&&e| e != 0.0).count();
            assert_eq!(leaked, 0, "{technique} {p}: {leaked} near-plane pixels took light from the far plane");
            assert!(mean(&far_lit) > 0.5 * mean(&far), "{technique} {p}: the far plane lost its light");
        }
    }
}

#[test]
fn interleaved_splats_do_not_depend_on_how_they_are_drawn() {
    // Small lobes (t = 1) on an odd pattern and size: the tile viewports'
    // rectangles, full-tile splats, per-VPL draws and the depth test all
    // give the same image, bit for bit.
    let base = [
        "--technique",
        "sii",
        "--size",
        "200x120",
        "--indirect-size",
        "101x67",
        "--rsm-size",
        "64x40",
        "--vpls",
        "150",
        "--pattern",
        "3x5",
        "--splat-threshold",
        "1",
    ];
    let reference = render(&base);
    for extra in [
        &["--splat-coverage", "screen"][..],
        &["--splat-draws", "per-vpl"],
        &["--splat-depth-test", "false"],
        &["--split", "remap"],
        &["--split", "direct"],
    ] {
        let run = render(&[&base[..], extra].concat());
        assert_eq!(bits(&run.outputs.indirect), bits(&reference.outputs.indirect), "{extra:?} changes the image");
    }
}

#[test]
fn splats_shade_about_one_in_n_m_fragments() {
    let sizes = ["--size", "320x192", "--indirect-size", "128x128", "--rsm-size", "80x48", "--vpls", "256"];
    let fragments = |run: &RenderRun, stage: &str| {
        let s = run.timings.stages.iter().find(|s| s.name == stage).unwrap();
        s.statistics.map(|st| st.fragment_shader_invocations as f64)
    };
    for threshold in ["0", "0.1"] {
        let base = [&["--technique", "sii", "--splat-threshold", threshold][..], &sizes].concat();
        let plain = render(&base);
        let Some(full) = common::statistics_or_skip(fragments(&plain, "splat"), "splat") else {
            return;
        };
        for p in ["2x2", "4x4", "8x8"] {
            let (n, m) = pattern(p);
            let run = render(&[&base[..], &["--pattern", p]].concat());
            let ratio = full / fragments(&run, "splat").unwrap();
            let k = (n * m) as f64;
            // Unbounded splats cover their tile exactly, but the helper
            // invocations along each rectangle's diagonal are a larger share
            // of a smaller tile (measured: 14.7 of 16 at 4x4 on 32² tiles);
            // bounded ones also gain padding.
            println!("t {threshold} {p}: splat fragments fell {ratio:.2}× (N·M = {k})");
            let low = if threshold == "0" { 0.8 * k } else { 0.6 * k };
            assert!(ratio > low && ratio < 1.05 * k, "t {threshold} {p}: splat fragments fell {ratio}×, not about {k}×");
        }
    }
    // The gather shades every pixel once whatever the pattern (its samples
    // per pixel fall N·M-fold instead).
    let base = [&["--technique", "rsm"][..], &sizes].concat();
    let plain = fragments(&render(&base), "gather").unwrap();
    let tiled = fragments(&render(&[&base[..], &["--pattern", "4x4"]].concat()), "gather").unwrap();
    assert!((tiled / plain - 1.0).abs() < 0.2, "gather fragments {plain} → {tiled}");
}

#[test]
fn lighting_in_place_reads_what_the_split_would_have_written() {
    // Without a split pass the lighting reads the G-buffer where each
    // sub-buffer pixel lies (interleave_unsplit per pixel): the lit
    // sub-buffers are the split lighting's, bit for bit, at odd sizes.
    for technique in ["rsm", "sii"] {
        for (p, size) in [("3x5", "61x47"), ("8x8", "64x64"), ("2x4", "33x29")] {
            let args = |split: &'static str| {
                ["--technique", technique, "--size", "160x96", "--indirect-size", size, "--rsm-size", "40x24", "--vpls", "120"]
                    .into_iter()
                    .chain(["--pattern", p, "--split", split])
                    .collect::<Vec<_>>()
            };
            let (in_place, split) = (render(&args("none")), render(&args("direct")));
            let (a, b) = (in_place.interleave.as_ref().unwrap(), split.interleave.as_ref().unwrap());
            assert!(a.split_position.is_none() && b.split_position.is_some());
            assert_eq!(bits(&a.lit), bits(&b.lit), "{technique} {p} at {size}: the lit sub-buffers differ");
            assert_eq!(bits(&in_place.outputs.indirect), bits(&split.outputs.indirect), "{technique} {p}: the images differ");
        }
    }
}

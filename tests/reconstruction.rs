//! The box reconstruction (`--reconstruction box`, shaders/blur.comp): on
//! each surface it is exactly the separable tent (the pattern's box
//! convolved with itself) of the merged image (its weights and its
//! in-place reads of the lit sub-buffers checked against a direct sum on
//! the CPU, at odd sizes and patterns, across depth edges, at every build
//! of the shader's window; the thesis' Gaussian alike), and on
//! a small object lit by nearby VPLs it leaves less pattern-periodic
//! structure than the thesis' Gaussian (measured).
mod common;
use common::gltf_files::write_quads;
use common::indirect_source_pixel;
use common::render_checked_with;
use vplab::passes::blur::{kernel, tent_weight};
use vplab::render::RenderRun;

/// A 2 m floor (facing +y) and, along its far edge, a 2 m wall (facing +z):
/// the stage of the small-object tests.
const FLOOR: [[f32; 3]; 4] = [[-1.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 0.0, -1.0], [-1.0, 0.0, -1.0]];
const WALL: [[f32; 3]; 4] = [[-1.0, 0.0, -1.0], [1.0, 0.0, -1.0], [1.0, 2.0, -1.0], [-1.0, 2.0, -1.0]];

fn render(args: &[&str]) -> RenderRun {
    let mut all = vec!["--frames", "1", "--warmup", "0", "--exposure", "1"];
    all.extend(args);
    render_checked_with(&all, true)
}

/// One axis of a reconstruction on the CPU (RGBA rows of `w`; `surface`:
/// each pixel's surface): for each pixel t, `weigh(t, start, end, value)`
/// gives the weighted sum and the total weight from its run [start, end]
/// along the line (`value(u)`: pixel u's RGB); the pixel is their ratio.
fn axis(
    src: &[f32],
    surface: &[u8],
    (w, h): (usize, usize),
    horizontal: bool,
    weigh: impl Fn(i64, i64, i64, &dyn Fn(i64) -> [f64; 3]) -> ([f64; 3], f64),
) -> Vec<f32> {
    let (along, lines) = if horizontal { (w, h) } else { (h, w) };
    let mut out = vec![0.0f32; src.len()];
    for line in 0..lines {
        let index = |u: i64| if horizontal { line * w + u as usize } else { u as usize * w + line };
        let value = |u: i64| -> [f64; 3] { [0, 1, 2].map(|c| src[4 * index(u) + c] as f64) };
        for t in 0..along as i64 {
            let (mut start, mut end) = (t, t);
            while start > 0 && surface[index(start - 1)] == surface[index(t)] {
                start -= 1;
            }
            while end + 1 < along as i64 && surface[index(end + 1)] == surface[index(t)] {
                end += 1;
            }
            let (sum, weight) = weigh(t, start, end, &value);
            let i = index(t);
            for c in 0..3 {
                out[4 * i + c] = (sum[c] / weight) as f32;
            }
            out[4 * i + 3] = 1.0;
        }
    }
    out
}

/// One axis of the box, as its definition reads: for each residue mod the
/// pattern's size n, its value at the pixel linearly interpolated between
/// its nearest pixels on the pixel's surface (its run along the line) at
/// −d and n − d, or the one of them there is; the mean over the residues
/// present. `truncated`: the tent n − |k| normalised by the weight it
/// keeps instead (the reconstruction before the per-residue one), for the
/// test to show that it tells the two apart.
fn box_axis(src: &[f32], surface: &[u8], size: (usize, usize), n: u32, horizontal: bool, truncated: bool) -> Vec<f32> {
    let n = n as i64;
    axis(src, surface, size, horizontal, |t, start, end, value| {
        let (mut sum, mut weight) = ([0.0f64; 3], 0.0f64);
        let mut add = |v: [f64; 3], k: f64| {
            (0..3).for_each(|c| sum[c] += k * v[c]);
            weight += k;
        };
        if truncated {
            for u in (t - n + 1).max(start)..=(t + n - 1).min(end) {
                add(value(u), tent_weight(n as u32, (u - t).unsigned_abs() as u32));
            }
        } else {
            add(value(t), 1.0);
            for d in 1..n {
                let (left, right) = (t - d, t - d + n);
                match (left >= start, right <= end) {
                    (true, true) => {
                        let (l, r) = (value(left), value(right));
                        add([0, 1, 2].map(|c| (1.0 - d as f64 / n as f64) * l[c] + d as f64 / n as f64 * r[c]), 1.0)
                    }
                    (true, false) => add(value(left), 1.0),
                    (false, true) => add(value(right), 1.0),
                    (false, false) => {}
                }
            }
        }
        (sum, weight)
    })
}

/// One axis of the thesis' Gaussian: σ and radius from `kernel`, its
/// weights over the pixel's run within the radius, normalised by those kept.
fn gaussian_axis(src: &[f32], surface: &[u8], size: (usize, usize), n: u32, horizontal: bool) -> Vec<f32> {
    let (radius, sigma) = kernel(n, 0.5);
    axis(src, surface, size, horizontal, |t, start, end, value| {
        let (mut sum, mut weight) = ([0.0f64; 3], 0.0f64);
        for u in (t - radius as i64).max(start)..=(t + radius as i64).min(end) {
            let k = (u - t) as f64;
            let g = if sigma > 0.0 { (-k * k / (2.0 * sigma as f64 * sigma as f64)).exp() } else { 1.0 };
            (0..3).for_each(|c| sum[c] += g * value(u)[c]);
            weight += g;
        }
        (sum, weight)
    })
}

#[test]
fn the_box_is_the_separable_box_of_the_block_on_each_surface() {
    // A wall filling the view and, in front of its lower left part, a panel half
    // a metre nearer (depth edges across rows and columns), both lit by a sunlit floor below the
    // view: two surfaces, each pixel's known from its depth.
    let dir = tempfile::tempdir().unwrap();
    let wall = [[-4.0, -1.0, -1.0], [4.0, -1.0, -1.0], [4.0, 4.0, -1.0], [-4.0, 4.0, -1.0]];
    let panel = [[-4.0, -1.0, -0.5], [-0.23, -1.0, -0.5], [-0.23, 1.5, -0.5], [-4.0, 1.5, -0.5]];
    let floor = [[-4.0, 0.0, 2.0], [4.0, 0.0, 2.0], [4.0, 0.0, -1.0], [-4.0, 0.0, -1.0]];
    let scene = write_quads(dir.path(), "wall.gltf", &[wall, panel, floor]);
    // Reaches of every build of the shader (1, 3, 7, 15, 31, 63).
    let patterns = [
        ("8x8", "97x61"),
        ("3x5", "64x64"),
        ("2x4", "51x40"),
        ("1x6", "40x33"),
        ("12x2", "97x61"),
        ("3x24", "64x97"),
        ("40x1", "97x40"),
    ];
    for (pattern, size) in patterns {
        for (technique, reconstruction) in [("rsm", "box"), ("sii", "box"), ("sii", "gaussian")] {
            let args = [
                "--scene",
                &scene,
                "--technique",
                technique,
                "--sun",
                "0.3,-1,-0.6:2",
                "--camera",
                "0,1.6,1:0,1.6,-1:40",
                "--size",
                "160x120",
                "--indirect-size",
                size,
                "--rsm-size",
                "64x64",
                "--vpls",
                "480",
                "--pattern",
                pattern,
                "--reconstruction",
                reconstruction,
            ];
            let run = render(&args);
            let il = run.interleave.as_ref().unwrap();
            let (w, h) = (il.width as usize, il.height as usize);
            // The premise: every indirect pixel is the lit wall.
            let lit = il.blurred.chunks(4).filter(|p| p[0] > 0.0).count();
            assert_eq!(lit, w * h, "{technique} {pattern}: the wall and panel fill the view, lit");
            // Each indirect pixel's surface (frame.glsl's indirect_source_pixel): the panel's z is −0.5.
            let o = &run.outputs;
            let full = (o.width as usize, o.height as usize);
            let surface: Vec<u8> =
                (0..w * h).map(|i| (o.position[3 * indirect_source_pixel(i, (w, h), full) + 2] > -0.75) as u8).collect();
            let panel = surface.iter().filter(|&&s| s == 1).count();
            assert!(
                panel > w * h / 8 && panel < w * h / 2,
                "{technique} {pattern}: the panel covers {panel} of {} pixels",
                w * h
            );
            let (n, m) = pattern.split_once('x').map(|(a, b)| (a.parse().unwrap(), b.parse().unwrap())).unwrap();
            let worst = |truncated: bool| {
                let expected = if reconstruction == "gaussian" {
                    gaussian_axis(&gaussian_axis(&il.merged, &surface, (w, h), n, true), &surface, (w, h), m, false)
                } else {
                    box_axis(&box_axis(&il.merged, &surface, (w, h), n, true, truncated), &surface, (w, h), m, false, truncated)
                };
                il.blurred
                    .chunks(4)
                    .zip(expected.chunks(4))
                    .flat_map(|(a, b)| (0..3).map(move |c| ((a[c] - b[c]).abs() / b[c].abs().max(1e-30)) as f64))
                    .fold(0.0, f64::max)
            };
            let (worst, truncated) = (worst(false), worst(true));
            let against_tent =
                if reconstruction == "box" { format!(", from the truncated tent {truncated:.2e}") } else { String::new() };
            println!("{technique} {reconstruction} {pattern} at {size}: largest relative difference from the CPU's {worst:.2e}{against_tent}");
            // The test tells the weights apart: at edges the truncated tent
            // weighs some residues up to 2n − 1 times others.
            if reconstruction == "box" {
                assert!(
                    n == 1 && m == 1 || truncated > 1e-3,
                    "{technique} {pattern}: the truncated tent is within {truncated:.2e}"
                );
            }
            assert!(
                worst < 1e-5,
                "{technique} {reconstruction} {pattern} at {size}: the blur differs from the CPU's by {worst:.2e}"
            );
        }
    }
}

/// The pattern-periodic part of the difference between `image` and
/// `reference` over `region` (RGBA rows of `w`): each residue class's (x mod
/// N, y mod M) relative difference of the sums over its pixels, and the
/// spread of those (largest minus smallest). Blocks (steps or ripples of the
/// pattern's period) make some classes brighter than others; a
/// reconstruction that gives every pixel every subset alike leaves about
/// the same mean in every class.
fn periodic_spread(image: &[f32], reference: &[f32], region: &[bool], w: usize, pattern: (usize, usize)) -> f64 {
    let (n, m) = pattern;
    let (mut sum, mut total) = (vec![0.0f64; n * m], vec![0.0f64; n * m]);
    for (i, &inside) in region.iter().enumerate() {
        if inside {
            let k = (i / w % m) * n + i % w % n;
            sum[k] += image[4 * i] as f64;
            total[k] += reference[4 * i] as f64;
        }
    }
    let means: Vec<f64> = sum.iter().zip(&total).map(|(s, t)| s / t - 1.0).collect();
    means.iter().cloned().fold(f64::MIN, f64::max) - means.iter().cloned().fold(f64::MAX, f64::min)
}

#[test]
fn a_small_object_lit_by_nearby_vpls_shows_fewer_blocks_with_the_box() {
    // A 0.2 m cube on a floor before a wall, under a low sun: the floor
    // around the cube is lit by the VPLs on its faces, a few centimetres
    // away, each subset's estimate steep and different from the others'.
    let dir = tempfile::tempdir().unwrap();
    let (s, h) = (0.1f32, 0.2f32);
    let cube = [
        [[-s, 0.0, s], [s, 0.0, s], [s, h, s], [-s, h, s]],
        [[s, 0.0, -s], [-s, 0.0, -s], [-s, h, -s], [s, h, -s]],
        [[s, 0.0, s], [s, 0.0, -s], [s, h, -s], [s, h, s]],
        [[-s, 0.0, -s], [-s, 0.0, s], [-s, h, s], [-s, h, -s]],
        [[-s, h, s], [s, h, s], [s, h, -s], [-s, h, -s]],
    ];
    let scene = write_quads(dir.path(), "cube.gltf", &[&[FLOOR, WALL][..], &cube].concat());
    let base = [
        "--scene",
        &scene,
        "--sun",
        "-0.5,-1,-0.3:3",
        "--camera",
        "0.3,0.2,0.35:0,0.05,0:50",
        "--size",
        "320x192",
        "--indirect-size",
        "160x96",
        "--rsm-size",
        "256x256",
        "--vpls",
        "1024",
        "--technique",
        "sii",
    ];
    // The reference: the same VPLs not interleaved, through the same
    // (identity, at 1x1) stages, so that the difference is interleaving's.
    let plain = render(&[&base[..], &["--interleave", "always"]].concat());
    let il = plain.interleave.as_ref().unwrap();
    let (w, h) = (il.width as usize, il.height as usize);
    // The floor: its normal is +y.
    let o = &plain.outputs;
    let full = (o.width as usize, o.height as usize);
    let floor: Vec<bool> = (0..w * h).map(|i| o.normal[3 * indirect_source_pixel(i, (w, h), full) + 1] > 0.999).collect();
    assert!(floor.iter().filter(|&&f| f).count() > w * h / 3, "the floor fills a third of the view");
    let spread = |reconstruction: &str| {
        let run = render(&[&base[..], &["--pattern", "8x8", "--reconstruction", reconstruction]].concat());
        let spread = periodic_spread(&run.interleave.as_ref().unwrap().blurred, &il.blurred, &floor, w, (8, 8));
        println!("8x8 {reconstruction}: the residue classes' mean relative difference from 1x1 spreads over {spread:.4}");
        spread
    };
    let (boxed, gaussian) = (spread("box"), spread("gaussian"));
    // Measured on lavapipe: box 0.0190 (the tent normalised by the weights
    // it kept, before the box was per residue: 0.0388), Gaussian 0.0471. What the box leaves is the
    // aliasing of contributions narrower than the pattern's spacing (a VPL
    // a few centimetres from the floor lights a spot that only every 8th
    // pixel samples), which no reconstruction of the sub-buffers removes;
    // the Gaussian adds its unequal weights per subset.
    assert!(boxed < 0.025, "the box leaves blocks: residue classes {boxed:.4} apart");
    assert!(gaussian > 2.0 * boxed, "the Gaussian ({gaussian:.4}) is not blockier than the box ({boxed:.4})");
}

/// The squared horizontal and vertical differences of neighbours within
/// `region` (RGBA rows of `w`), averaged per phase of the pattern (x mod N
/// for horizontal pairs, y mod M for vertical ones): plateaus one pattern
/// wide with hard sides put their steps at one phase; a reconstruction
/// without blocks leaves every phase alike. Returns, per axis, the largest
/// phase's mean over the median phase's.
fn phase_gradient_ratio(image: &[f32], region: &[bool], w: usize, pattern: (usize, usize)) -> [f64; 2] {
    let h = region.len() / w;
    let luminance = |i: usize| (image[4 * i] + image[4 * i + 1] + image[4 * i + 2]) as f64 / 3.0;
    let mut out = [0.0; 2];
    for (axis, (n, step)) in [(pattern.0, 1usize), (pattern.1, w)].into_iter().enumerate() {
        let (mut sum, mut count) = (vec![0.0f64; n], vec![0usize; n]);
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                let (along, limit) = if axis == 0 { (x, w) } else { (y, h) };
                if along + 1 < limit && region[i] && region[i + step] {
                    let d = luminance(i + step) - luminance(i);
                    sum[along % n] += d * d;
                    count[along % n] += 1;
                }
            }
        }
        let mut means: Vec<f64> = sum.iter().zip(&count).map(|(s, &c)| s / c.max(1) as f64).collect();
        let largest = means.iter().cloned().fold(0.0, f64::max);
        means.sort_by(f64::total_cmp);
        out[axis] = largest / means[n / 2].max(1e-30);
    }
    out
}

/// A sphere 14 pixels across on a floor, lit by the floor's VPLs a few
/// centimetres away: its normal turns up to 30° per pixel near its rim. The
/// old same-surface test (normals within 25.8°) cut it there into runs of
/// a pixel or two, each keeping one subset's estimate: plateaus with hard
/// sides. Measured on lavapipe (sphere pixels, RMSE against exhaustive;
/// the largest phase's mean squared neighbour difference over the median
/// phase's, per axis): rsm 1x1 0.101, [6.1, 5.1]; 8x8 with the 25.8° bound
/// 0.352, [87.3, 82.2]; 8x8 by default 0.265, [5.0, 1.6]. sii 1x1 0.412,
/// [9.9, 3.4]; 8x8 with the bound 0.428, [58.1, 32.5]; by default 0.417,
/// [12.2, 1.2]. What 8x8 still loses against 1x1 on rsm is the sphere's
/// width, under two patterns: a run shorter than the pattern holds only
/// some residues, and each of its pixels gets their mean (blur.comp).
#[test]
fn a_small_curved_object_shows_no_plateaus_at_8x8() {
    let dir = tempfile::tempdir().unwrap();
    let radius = 0.05f32;
    let mut mesh = common::gltf_files::Mesh::default();
    mesh.quad(FLOOR, [0.0, 1.0, 0.0]).quad(WALL, [0.0, 0.0, 1.0]).sphere([0.0, radius, 0.0], radius, 48, 96);
    let scene = mesh.write(dir.path(), "sphere.gltf");
    let base = [
        "--scene",
        &scene,
        "--sun",
        "-0.5,-1,-0.3:3",
        "--camera",
        "0.8,0.5,0.9:0,0.05,0:30",
        "--size",
        "160x96",
        "--indirect-size",
        "160x96",
        "--rsm-size",
        "256x256",
        "--vpls",
        "1024",
    ];
    let exhaustive = render(&[&base[..], &["--technique", "exhaustive"]].concat());
    let o = &exhaustive.outputs;
    let (w, h) = (o.width as usize, o.height as usize);
    // The sphere: geometry whose normal is neither the floor's nor the wall's.
    let sphere: Vec<bool> = (0..w * h)
        .map(|i| {
            o.normal[3 * i + 1] < 0.999 && o.normal[3 * i + 2] < 0.999 && o.normal[3 * i..3 * i + 3].iter().any(|&v| v != 0.0)
        })
        .collect();
    let count = sphere.iter().filter(|&&s| s).count();
    assert!((100..400).contains(&count), "the sphere covers {count} pixels");
    for technique in ["rsm", "sii"] {
        let measure = |extra: &[&str]| {
            let run = render(&[&base[..], &["--technique", technique, "--pattern", "8x8"], extra].concat());
            let il = run.interleave.as_ref().unwrap();
            // Edges between two sphere pixels.
            let cuts = (0..w * h)
                .filter(|&i| {
                    sphere[i]
                        && ((il.edges[i] & 1 != 0 && i % w + 1 < w && sphere[i + 1])
                            || (il.edges[i] & 2 != 0 && i + w < w * h && sphere[i + w]))
                })
                .count();
            let se: f64 = (0..w * h)
                .filter(|&i| sphere[i])
                .map(|i| (0..3).map(|c| ((il.blurred[4 * i + c] - o.indirect[3 * i + c]) as f64).powi(2)).sum::<f64>())
                .sum();
            let ratio = phase_gradient_ratio(&il.blurred, &sphere, w, (8, 8));
            let rmse = (se / (3 * count) as f64).sqrt();
            println!("{technique} 8x8 {extra:?}: {cuts} cuts inside the sphere, RMSE {rmse:.3} against exhaustive, phase gradient ratios {ratio:.1?}");
            (cuts, ratio[0].max(ratio[1]))
        };
        let (cuts, ratio) = measure(&[]);
        assert_eq!(cuts, 0, "{technique}: the sphere is cut into {} runs", cuts + 1);
        assert!(ratio < 25.0, "{technique}: plateaus: one phase's gradients are {ratio:.1}× the median phase's");
        // The test tells: with the old bound on the normals the sphere is cut, and plateaus show.
        let (cuts, ratio) = measure(&["--edge-normal-cos", "0.9"]);
        assert!(cuts > 0 && ratio > 25.0, "{technique} with normals within 25.8°: {cuts} cuts, ratio {ratio:.1}");
    }
}

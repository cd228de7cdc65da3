//! The box reconstruction (`--reconstruction box`, shaders/blur.comp): on
//! each surface it is exactly the separable tent (the pattern's box
//! convolved with itself) of the merged image (its weights and its
//! in-place reads of the lit sub-buffers checked against a direct sum on
//! the CPU, at odd sizes and patterns, across depth edges), and on
//! a small object lit by nearby VPLs it leaves less pattern-periodic
//! structure than the thesis' Gaussian (measured).
mod common;
use common::gltf_files::write_quads;
use common::indirect_source_pixel;
use common::render_checked_with;
use vplab::passes::blur::{tent_radius, tent_weight};
use vplab::render::RenderRun;

fn render(args: &[&str]) -> RenderRun {
    let mut all = vec!["--frames", "1", "--warmup", "0", "--exposure", "1"];
    all.extend(args);
    render_checked_with(&all, true)
}

/// One axis of the box on the CPU (RGBA rows of `w`; `surface`: each
/// pixel's surface): the tent of the pattern's size n (its box convolved
/// with itself, `vplab::passes::blur::tent_weight`) over the pixel's
/// surface (its run along the line), normalised by the weight kept.
fn box_axis(src: &[f32], surface: &[u8], w: usize, h: usize, n: u32, horizontal: bool) -> Vec<f32> {
    let radius = tent_radius(n) as i64;
    let (along, lines) = if horizontal { (w, h) } else { (h, w) };
    let mut out = vec![0.0f32; src.len()];
    for line in 0..lines {
        let index = |u: i64| if horizontal { line * w + u as usize } else { u as usize * w + line };
        for t in 0..along as i64 {
            let (mut start, mut end) = (t, t);
            while start > 0 && surface[index(start - 1)] == surface[index(t)] {
                start -= 1;
            }
            while end + 1 < along as i64 && surface[index(end + 1)] == surface[index(t)] {
                end += 1;
            }
            let (mut sum, mut weight) = ([0.0f64; 3], 0.0f64);
            for u in (t - radius).max(start)..=(t + radius).min(end) {
                let k = tent_weight(n, (u - t).unsigned_abs() as u32);
                for c in 0..3 {
                    sum[c] += k * src[4 * index(u) + c] as f64;
                }
                weight += k;
            }
            let i = index(t);
            for c in 0..3 {
                out[4 * i + c] = (sum[c] / weight) as f32;
            }
            out[4 * i + 3] = 1.0;
        }
    }
    out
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
    for (pattern, size) in [("8x8", "97x61"), ("3x5", "64x64"), ("2x4", "51x40"), ("1x6", "40x33")] {
        for technique in ["rsm", "sii"] {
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
            let expected = box_axis(&box_axis(&il.merged, &surface, w, h, n, true), &surface, w, h, m, false);
            let worst = il
                .blurred
                .chunks(4)
                .zip(expected.chunks(4))
                .flat_map(|(a, b)| (0..3).map(move |c| ((a[c] - b[c]).abs() / b[c].abs().max(1e-30)) as f64))
                .fold(0.0, f64::max);
            println!("{technique} {pattern} at {size}: largest relative difference from the CPU box {worst:.2e}");
            assert!(worst < 1e-5, "{technique} {pattern} at {size}: the box differs from the CPU's by {worst:.2e}");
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
    let floor = [[-1.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 0.0, -1.0], [-1.0, 0.0, -1.0]];
    let wall = [[-1.0, 0.0, -1.0], [1.0, 0.0, -1.0], [1.0, 2.0, -1.0], [-1.0, 2.0, -1.0]];
    let scene = write_quads(dir.path(), "cube.gltf", &[&[floor, wall][..], &cube].concat());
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
    // Measured on lavapipe: box 0.0388, Gaussian 0.0471. What the box leaves is the
    // aliasing of contributions narrower than the pattern's spacing (a VPL
    // a few centimetres from the floor lights a spot that only every 8th
    // pixel samples), which no reconstruction of the sub-buffers removes;
    // the Gaussian adds its unequal weights per subset.
    assert!(boxed < 0.042, "the box leaves blocks: residue classes {boxed:.4} apart");
    assert!(gaussian > 1.15 * boxed, "the Gaussian ({gaussian:.4}) is not blockier than the box ({boxed:.4})");
}

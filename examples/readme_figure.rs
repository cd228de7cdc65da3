//! The README's figure: a final image beside two indirect images shown at
//! one exposure (the bench's display transform), side by side.
//!
//! cargo run --release --example readme_figure -- OUT.png FINAL.png A.exr B.exr EXPOSURE
//!
//! docs/figure.png was made from `vplab render --technique rsm --vpls 1024
//! --pattern 8x8 --size 480x288 --indirect-size 192x192 --rsm-size 480x288`
//! (final.png, indirect.exr) and the quick bench's groundtruth/indirect.exr,
//! at the bench's display exposure (results.json `display_exposure`).
use std::path::Path;
use vplab::metrics::display_srgb8;
use vplab::output::{read_rgb32f, write_png};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [out, final_png, a, b, exposure] = args.as_slice() else {
        anyhow::bail!("usage: readme_figure OUT.png FINAL.png A.exr B.exr EXPOSURE");
    };
    let exposure: f32 = exposure.parse()?;
    let final_rgb = image::open(final_png)?.to_rgb8();
    let (w, h) = final_rgb.dimensions();
    let mut panels = vec![final_rgb.into_raw()];
    for exr in [a, b] {
        let (ew, eh, rgb) = read_rgb32f(Path::new(exr))?;
        anyhow::ensure!((ew, eh) == (w, h), "{exr} is {ew}x{eh}, {final_png} is {w}x{h}");
        panels.push(display_srgb8(&rgb, exposure));
    }
    const GAP: u32 = 4;
    let width = 3 * w + 2 * GAP;
    let mut canvas = vec![255u8; (width * h * 3) as usize];
    for (k, panel) in panels.iter().enumerate() {
        let x0 = k as u32 * (w + GAP);
        for y in 0..h {
            let src = &panel[(y * w * 3) as usize..((y + 1) * w * 3) as usize];
            let dst = ((y * width + x0) * 3) as usize;
            canvas[dst..dst + src.len()].copy_from_slice(src);
        }
    }
    write_png(Path::new(out), width, h, &canvas)?;
    Ok(())
}

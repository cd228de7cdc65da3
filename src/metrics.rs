//! Error metrics between two RGB float images of the same size (SPEC §6),
//! over every channel of every pixel. RMSE and relMSE are taken on the
//! linear values; SSD, PSNR and FLIP on the images as displayed: times a
//! display exposure, clamped to [0, 1] (and sRGB-encoded to 8 bits for FLIP,
//! which is defined on such images).
use serde::{Deserialize, Serialize};

/// Every metric of SPEC §6 between a test image and a reference.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// The thesis' SSD of displayed luminance.
    pub ssd: f64,
    pub rmse: f64,
    pub rel_mse: f64,
    /// PSNR of the displayed RGB, peak 1; infinite for identical images
    /// (null in JSON, which has no infinity).
    #[serde(with = "infinity_as_null")]
    pub psnr_db: f64,
    /// Mean LDR-FLIP of the displayed sRGB images at 67 pixels per degree.
    pub flip_mean: f64,
}

mod infinity_as_null {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else {
            s.serialize_none()
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
    }
}

/// `a` against `reference` (both width·height·3 linear RGB values).
pub fn compare(a: &[f32], reference: &[f32], width: u32, height: u32, exposure: f32) -> Metrics {
    Metrics {
        ssd: thesis_ssd(a, reference, exposure),
        rmse: rmse(a, reference),
        rel_mse: rel_mse(a, reference),
        psnr_db: psnr(a, reference, exposure),
        flip_mean: flip_mean(a, reference, width, height, exposure),
    }
}

/// A test image against a noisy reference (the ground truth, whose
/// per-pixel standard error is known): the metrics as against any
/// reference, and the MSE with the reference's own noise taken out.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NoisyReferenceMetrics {
    pub metrics: Metrics,
    /// Mean of (a − g)² over every channel (RMSE²).
    pub mse: f64,
    /// Mean of the reference's squared standard error: what its noise adds
    /// to `mse` in expectation (E[(a − g)²] = (a − t)² + se², t the truth).
    pub noise_mse: f64,
    /// Two standard deviations of `mse − noise_mse` as an estimate of the
    /// MSE against the truth: 2·√(3·Σ (4 d² se² + 2 se⁴))/n, d = a − g, the
    /// 3 counting a pixel's channels (the same samples) as fully correlated.
    pub noise_bar: f64,
    /// √max(mse − noise_mse, 0): the RMSE against the truth itself.
    pub rmse_corrected: f64,
}

/// `a` against the noisy `reference` with per-value standard error `stderr`.
pub fn compare_noisy(
    a: &[f32],
    reference: &[f32],
    stderr: &[f32],
    width: u32,
    height: u32,
    exposure: f32,
) -> NoisyReferenceMetrics {
    assert_eq!(reference.len(), stderr.len(), "a standard error per value");
    let n = a.len().max(1) as f64;
    let (mut mse, mut noise, mut var) = (0.0, 0.0, 0.0);
    for ((&x, &g), &se) in a.iter().zip(reference).zip(stderr) {
        let (d2, s2) = ((x as f64 - g as f64).powi(2), (se as f64).powi(2));
        mse += d2;
        noise += s2;
        var += 4.0 * d2 * s2 + 2.0 * s2 * s2;
    }
    let (mse, noise_mse) = (mse / n, noise / n);
    NoisyReferenceMetrics {
        metrics: compare(a, reference, width, height, exposure),
        mse,
        noise_mse,
        noise_bar: 2.0 * (3.0 * var).sqrt() / n,
        rmse_corrected: (mse - noise_mse).max(0.0).sqrt(),
    }
}

/// The display exposure of the bench and of `compare`: the one that maps
/// the 99th percentile of the reference's nonzero luminance to 1 (the
/// thesis' images are not calibrated, so its SSD needs some such choice).
/// 1 for an image with no light.
pub fn display_exposure(reference: &[f32]) -> f32 {
    let mut y: Vec<f32> = reference.chunks_exact(3).map(luminance).filter(|&y| y > 0.0 && y.is_finite()).collect();
    if y.is_empty() {
        return 1.0;
    }
    y.sort_by(f32::total_cmp);
    let e = 1.0 / y[(y.len() - 1) * 99 / 100];
    // A subnormal percentile would make the exposure infinite (and 0·∞ NaN).
    if e.is_finite() {
        e
    } else {
        1.0
    }
}

fn luminance(p: &[f32]) -> f32 {
    0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2]
}

/// A value as displayed: times the exposure, clamped to [0, 1].
fn displayed(v: f32, exposure: f32) -> f64 {
    (v * exposure).clamp(0.0, 1.0) as f64
}

/// PSNR in dB of the displayed RGB values, peak 1: 10·log10(1 / MSE).
pub fn psnr(a: &[f32], reference: &[f32], exposure: f32) -> f64 {
    assert_eq!(a.len(), reference.len(), "images of different sizes");
    let sum: f64 = a.iter().zip(reference).map(|(&x, &y)| (displayed(x, exposure) - displayed(y, exposure)).powi(2)).sum();
    let mse = sum / a.len().max(1) as f64;
    if mse == 0.0 {
        f64::INFINITY
    } else {
        -10.0 * mse.log10()
    }
}

/// The displayed image as 8-bit sRGB (what FLIP, PNGs and viewers take).
pub fn display_srgb8(rgb: &[f32], exposure: f32) -> Vec<u8> {
    rgb.iter()
        .map(|&v| {
            let c = displayed(v, exposure) as f32;
            let s = if c <= 0.0031308 { 12.92 * c } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 };
            (s * 255.0 + 0.5).clamp(0.0, 255.0) as u8
        })
        .collect()
}

/// Mean LDR-FLIP (NVIDIA's perceptual error, 0 = identical, 1 = most
/// different) of the displayed sRGB images, at FLIP's default 67 pixels per
/// degree (a 0.7 m viewing distance from a 24" 4K monitor).
pub fn flip_mean(a: &[f32], reference: &[f32], width: u32, height: u32, exposure: f32) -> f64 {
    assert_eq!(a.len(), reference.len(), "images of different sizes");
    assert_eq!(a.len(), (width * height * 3) as usize, "image size");
    let (test, refr) = (display_srgb8(a, exposure), display_srgb8(reference, exposure));
    if test == refr {
        // FLIP of identical images is 0; skip the filtering.
        return 0.0;
    }
    let error = nv_flip::flip(
        nv_flip::FlipImageRgb8::with_data(width, height, &refr),
        nv_flip::FlipImageRgb8::with_data(width, height, &test),
        nv_flip::DEFAULT_PIXELS_PER_DEGREE,
    );
    nv_flip::FlipPool::from_image(&error).mean() as f64
}

/// Root-mean-square error.
pub fn rmse(a: &[f32], reference: &[f32]) -> f64 {
    assert_eq!(a.len(), reference.len(), "images of different sizes");
    let sum: f64 = a.iter().zip(reference).map(|(x, y)| (*x as f64 - *y as f64).powi(2)).sum();
    (sum / a.len().max(1) as f64).sqrt()
}

/// Relative MSE: the mean of (a − b)² / (b² + ε), with ε = (0.01 · mean b)²
/// so that pixels a hundred times darker than the average (and background,
/// where both are zero) do not dominate.
pub fn rel_mse(a: &[f32], reference: &[f32]) -> f64 {
    assert_eq!(a.len(), reference.len(), "images of different sizes");
    let n = a.len().max(1) as f64;
    let mean = reference.iter().map(|&y| y as f64).sum::<f64>() / n;
    let eps = (0.01 * mean).powi(2).max(f64::MIN_POSITIVE);
    a.iter().zip(reference).map(|(x, y)| (*x as f64 - *y as f64).powi(2) / ((*y as f64).powi(2) + eps)).sum::<f64>() / n
}

/// The thesis' SSD: Σ over pixels of (Y_a − Y_b)², Y = 0.299R + 0.587G +
/// 0.114B of each image as displayed (times `exposure`, clamped to [0, 1]).
pub fn thesis_ssd(a: &[f32], b: &[f32], exposure: f32) -> f64 {
    assert_eq!(a.len(), b.len(), "images of different sizes");
    let y = |p: &[f32]| {
        let c = |v: f32| displayed(v, exposure);
        0.299 * c(p[0]) + 0.587 * c(p[1]) + 0.114 * c(p[2])
    };
    a.chunks_exact(3).zip(b.chunks_exact(3)).map(|(p, q)| (y(p) - y(q)).powi(2)).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_noisy_reference_s_noise_comes_out_of_the_mse() {
        // The truth t, a test image off it by 0.1 everywhere, and a reference
        // t + noise of known standard error 0.3: the raw MSE is about
        // 0.1² + 0.3², the corrected one about 0.1².
        let n = 180_000;
        let mut rng = crate::sampling::SplitMix64(3);
        let truth: Vec<f32> = (0..n).map(|i| 1.0 + (i % 7) as f32).collect();
        let a: Vec<f32> = truth.iter().map(|t| t + 0.1).collect();
        // Uniform noise of s.d. 0.3: ±0.3·√3.
        let reference: Vec<f32> = truth.iter().map(|t| t + ((rng.next_f64() * 2.0 - 1.0) * 0.3 * 3f64.sqrt()) as f32).collect();
        let stderr = vec![0.3f32; n];
        let m = compare_noisy(&a, &reference, &stderr, 300, 200, 1.0);
        assert!((m.mse - 0.1).abs() < 0.005, "raw MSE {}", m.mse);
        assert!((m.noise_mse - 0.09).abs() < 1e-6);
        assert!((m.rmse_corrected - 0.1).abs() < 0.01, "corrected RMSE {}", m.rmse_corrected);
        assert!(m.noise_bar > 0.0 && m.noise_bar < 0.005, "{}", m.noise_bar);
    }

    #[test]
    fn hand_computed_values() {
        assert_eq!(rmse(&[1.0, 2.0, 3.0], &[1.0, 2.0, 3.0]), 0.0);
        // Errors 0, 2, 0, 2: MSE 2.
        assert!((rmse(&[1.0, 3.0, 1.0, 3.0], &[1.0, 1.0, 1.0, 1.0]) - 2f64.sqrt()).abs() < 1e-12);
        // Reference 1 everywhere: ε = 1e-4; relative errors 0 and 4/(1 + 1e-4).
        let r = rel_mse(&[1.0, 3.0], &[1.0, 1.0]);
        assert!((r - 2.0 / (1.0 + 1e-4)).abs() < 1e-9, "{r}");
        assert_eq!(rel_mse(&[0.0, 0.0], &[0.0, 0.0]), 0.0);
        // Pixel 1: Y 0.5 against 0 (green 0.5/0.587 after exposure 2 is
        // 0.852 → Y 0.5); pixel 2 clamps to white against black: Y 1.
        let g = 0.25 / 0.587;
        let ssd = thesis_ssd(&[0.0, g as f32, 0.0, 5.0, 5.0, 5.0], &[0.0; 6], 2.0);
        assert!((ssd - 1.25).abs() < 1e-6, "{ssd}");
        assert_eq!(thesis_ssd(&[0.3; 6], &[0.3; 6], 1.0), 0.0);
    }

    #[test]
    fn psnr_and_flip_of_known_pairs() {
        // Two pixels, displayed values off by 0.1 in every channel: MSE 0.01, 20 dB.
        let a = [0.5f32; 6];
        let b = [0.25f32; 6];
        // (0.4 · 0.5 and 0.4 · 0.25 are rounded to f32.)
        assert!((psnr(&a, &b, 0.4) - 20.0).abs() < 1e-6, "{}", psnr(&a, &b, 0.4));
        // Clamping: 10 and 2 both display as white.
        assert_eq!(psnr(&[10.0; 3], &[2.0; 3], 1.0), f64::INFINITY);
        // Black against white: MSE 1, 0 dB.
        assert!(psnr(&[0.0; 3], &[1.0; 3], 1.0).abs() < 1e-12);
        let (w, h) = (32u32, 16u32);
        let grey = vec![0.18f32; (w * h * 3) as usize];
        assert_eq!(flip_mean(&grey, &grey, w, h, 1.0), 0.0);
        let white = vec![1.0f32; grey.len()];
        let (near, far) = (flip_mean(&vec![0.2; grey.len()], &grey, w, h, 1.0), flip_mean(&white, &grey, w, h, 1.0));
        assert!(near > 0.0 && near < far && far <= 1.0, "FLIP grows with the difference: {near} {far}");
    }

    #[test]
    fn exposure_maps_the_99th_percentile_to_one() {
        // 100 lit pixels of luminance 1..=100 and background: the 99th
        // percentile of the lit ones is index 98 (value 99).
        let mut img: Vec<f32> = (1..=100).flat_map(|i| [i as f32; 3]).collect();
        img.extend([0.0; 30]);
        assert!((display_exposure(&img) - 1.0 / 99.0).abs() < 1e-7);
        assert_eq!(display_exposure(&[0.0; 9]), 1.0);
        assert_eq!(display_exposure(&[1e-44; 3]), 1.0, "a subnormal percentile");
        // sRGB encoding: 0 → 0, 1 → 255, 0.5 (displayed) → 188, 2 (clamped) → 255.
        assert_eq!(display_srgb8(&[0.0, 0.5, 0.25, 1.0], 2.0), vec![0, 255, 188, 255]);
    }
}

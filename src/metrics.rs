//! Error metrics between two RGB float images of the same size (SPEC §6),
//! over every channel of every pixel.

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
        let c = |v: f32| (v * exposure).clamp(0.0, 1.0) as f64;
        0.299 * c(p[0]) + 0.587 * c(p[1]) + 0.114 * c(p[2])
    };
    a.chunks_exact(3).zip(b.chunks_exact(3)).map(|(p, q)| (y(p) - y(q)).powi(2)).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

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
}

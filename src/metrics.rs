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
    }
}

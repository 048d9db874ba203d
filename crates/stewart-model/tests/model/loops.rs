//! Helpers the model tests share: the spectral radius of a loop written as one period on its state.

use nalgebra::{DMatrix, DVector};

/// The spectral radius of one control period of a loop written as `step` on its state (the
/// matrix built column by column from the unit states), balanced by the diagonal similarity
/// `scale` (positions over T, forces over k T), which leaves the eigenvalues as they are and
/// the rounding small; the eigenvalues by nalgebra.
pub fn period_radius(
    size: usize,
    scale: &[f64],
    step: impl Fn(&DVector<f64>) -> DVector<f64>,
) -> f64 {
    let mm = DMatrix::from_fn(size, size, |i, j| {
        let mut e = DVector::zeros(size);
        e[j] = 1.0;
        step(&e)[i] * scale[j] / scale[i]
    });
    mm.complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

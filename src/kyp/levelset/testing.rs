pub use super::LevelSet;
use nalgebra::DMatrix;

/// [`super::level_set_index`].
#[allow(clippy::too_many_arguments)]
pub fn level_set_index(
    sys: &crate::StateSpace,
    q0: &DMatrix<f64>,
    q1: &DMatrix<f64>,
    s0: &DMatrix<f64>,
    s1: &DMatrix<f64>,
    r0: &DMatrix<f64>,
    r1: &DMatrix<f64>,
    maximize: bool,
    rtol: f64,
) -> Result<LevelSet, super::KypError> {
    super::level_set_index(sys, q0, q1, s0, s1, r0, r1, maximize, rtol)
}

//! Truncated inner products $\langle a, Mb\rangle_T = \int_0^T a^\top M b\,dt$ of sampled
//! signals, exact for the interpolation of the samples ([`Interpolation`]), and the cumulative
//! supply $\int_0^{t_k} w(u, y)\,dt$.

use nalgebra::{DMatrix, DVector};

use super::{check_finite, Interpolation, SupplyError, SupplyRate};

fn check_samples(
    name: &'static str,
    samples: &[Vec<f64>],
    len: usize,
    dim: usize,
) -> Result<(), SupplyError> {
    if samples.len() != len {
        return Err(SupplyError::Signal {
            name,
            reason: format!(
                "has {} samples, expected one per time ({len})",
                samples.len()
            ),
        });
    }
    for (k, s) in samples.iter().enumerate() {
        if s.len() != dim {
            return Err(SupplyError::Signal {
                name,
                reason: format!("sample {k} has length {}, expected {dim}", s.len()),
            });
        }
        if !s.iter().all(|v| v.is_finite()) {
            return Err(SupplyError::Signal {
                name,
                reason: format!("sample {k} is not finite"),
            });
        }
    }
    Ok(())
}

pub(crate) fn check_times(times: &[f64]) -> Result<(), SupplyError> {
    if times.is_empty() {
        return Err(SupplyError::Signal {
            name: "times",
            reason: "is empty".into(),
        });
    }
    if !times.iter().all(|t| t.is_finite()) {
        return Err(SupplyError::Signal {
            name: "times",
            reason: "has a non-finite entry".into(),
        });
    }
    if times.windows(2).any(|w| w[1] <= w[0]) {
        return Err(SupplyError::Signal {
            name: "times",
            reason: "must be strictly increasing".into(),
        });
    }
    Ok(())
}

/// Cumulative truncated inner products $\langle a, M b\rangle_{t_k}$, $k = 0, \dots, K$, of two
/// sampled signals with weight $M$ ($\dim a \times \dim b$), exactly for the given interpolation.
///
/// The value at $t_0$ is 0: the integral starts at the first sample time.
pub fn truncated_inner_products(
    times: &[f64],
    a: &[Vec<f64>],
    weight: &DMatrix<f64>,
    b: &[Vec<f64>],
    interpolation: Interpolation,
) -> Result<Vec<f64>, SupplyError> {
    check_times(times)?;
    check_samples("a", a, times.len(), weight.nrows())?;
    check_samples("b", b, times.len(), weight.ncols())?;
    check_finite("weight", weight)?;
    let av: Vec<DVector<f64>> = a.iter().map(|v| DVector::from_column_slice(v)).collect();
    let mb: Vec<DVector<f64>> = b
        .iter()
        .map(|v| weight * DVector::from_column_slice(v))
        .collect();
    let mut out = Vec::with_capacity(times.len());
    let mut acc = 0.0;
    out.push(0.0);
    for k in 0..times.len() - 1 {
        let h = times[k + 1] - times[k];
        acc += match interpolation {
            Interpolation::PiecewiseConstant => h * av[k].dot(&mb[k]),
            Interpolation::PiecewiseLinear => {
                h / 6.0
                    * (2.0 * av[k].dot(&mb[k])
                        + av[k].dot(&mb[k + 1])
                        + av[k + 1].dot(&mb[k])
                        + 2.0 * av[k + 1].dot(&mb[k + 1]))
            }
        };
        out.push(acc);
    }
    Ok(out)
}

impl SupplyRate {
    /// Cumulative supply $\int_0^{t_k} w(u, y)\,dt$ at every sample time, exact for the
    /// interpolation of the samples.
    pub fn supply_integral(
        &self,
        times: &[f64],
        u: &[Vec<f64>],
        y: &[Vec<f64>],
        interpolation: Interpolation,
    ) -> Result<Vec<f64>, SupplyError> {
        let yy = truncated_inner_products(times, y, &self.q, y, interpolation)?;
        let yu = truncated_inner_products(times, y, &self.s, u, interpolation)?;
        let uu = truncated_inner_products(times, u, &self.r, u, interpolation)?;
        Ok((0..times.len())
            .map(|k| yy[k] + 2.0 * yu[k] + uu[k])
            .collect())
    }
}

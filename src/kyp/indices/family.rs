//! The one-parameter supply families behind each index of [`super::IndexKind`]: $(Q_0 + \theta Q_1,
//! S_0 + \theta S_1, R_0 + \theta R_1)$, and whether the index is the largest (OSP, ISP, the
//! largest $\varepsilon$) or the smallest ($\gamma^2$, $r^2$, $\rho$) feasible $\theta$.

use nalgebra::DMatrix;

use super::super::lmi::SupplyFamily;
use super::super::KypError;
use super::IndexKind;
use crate::lti::StateSpace;
use crate::supply::SupplyRate;

pub(super) struct Family {
    pub(super) fam: SupplyFamily,
    pub(super) maximize: bool,
    /// The index reported is $\sqrt\theta$ ($\gamma$, the conic radius $r$), whose relative
    /// change is half that of $\theta$: back-offs in $\theta$ are doubled for the same
    /// precision of the reported index.
    pub(super) reports_square_root: bool,
}

/// The family $(Q_0 + \theta Q_1, S_0 + \theta S_1, R_0 + \theta R_1)$.
fn affine(
    q: (DMatrix<f64>, DMatrix<f64>),
    s: (DMatrix<f64>, DMatrix<f64>),
    r: (DMatrix<f64>, DMatrix<f64>),
    maximize: bool,
) -> Family {
    Family {
        fam: SupplyFamily {
            q0: q.0,
            q1: q.1,
            s0: s.0,
            s1: s.1,
            r0: r.0,
            r1: r.1,
        },
        maximize,
        reports_square_root: false,
    }
}

/// The index needs $n_u = n_y$.
fn square(sys: &StateSpace, kind: &IndexKind) -> Result<usize, KypError> {
    let (nu, ny) = (sys.n_u(), sys.n_y());
    if nu == ny {
        Ok(nu)
    } else {
        Err(KypError::Parameter {
            name: "kind",
            reason: format!(
                "index '{}' needs a square system (n_u = n_y), got n_u = {nu}, n_y = {ny}",
                kind.name()
            ),
        })
    }
}

pub(super) fn family(sys: &StateSpace, kind: &IndexKind) -> Result<Family, KypError> {
    let (nu, ny) = (sys.n_u(), sys.n_y());
    let z = |r, c| DMatrix::<f64>::zeros(r, c);
    let eye = |n| DMatrix::<f64>::identity(n, n);
    let reports_square_root = matches!(kind, IndexKind::L2Gain | IndexKind::Conic { .. });
    let f = match kind {
        IndexKind::Osp => {
            let n = square(sys, kind)?;
            let half = eye(n) * 0.5;
            affine(
                (z(n, n), -eye(n)),
                (half, z(n, n)),
                (z(n, n), z(n, n)),
                true,
            )
        }
        IndexKind::Isp => {
            let n = square(sys, kind)?;
            let half = eye(n) * 0.5;
            affine(
                (z(n, n), z(n, n)),
                (half, z(n, n)),
                (z(n, n), -eye(n)),
                true,
            )
        }
        IndexKind::L2Gain => affine(
            (-eye(ny), z(ny, ny)),
            (z(ny, nu), z(ny, nu)),
            (z(nu, nu), eye(nu)),
            false,
        ),
        IndexKind::Conic { center } => {
            let n = square(sys, kind)?;
            if !center.is_finite() {
                return Err(KypError::Parameter {
                    name: "center",
                    reason: "must be finite".into(),
                });
            }
            let (s0, r0) = (eye(n) * *center, -eye(n) * (center * center));
            affine((-eye(n), z(n, n)), (s0, z(n, n)), (r0, eye(n)), false)
        }
        IndexKind::MinR { q, s } => {
            let sr = SupplyRate::new(q.clone(), s.clone(), z(s.ncols(), s.ncols()))?;
            super::super::check_dims(sys, &sr)?;
            let (q0, s0) = (sr.q().clone(), sr.s().clone());
            affine(
                (q0, z(ny, ny)),
                (s0, z(ny, nu)),
                (z(nu, nu), eye(nu)),
                false,
            )
        }
        IndexKind::MaxQ { s, r } => {
            let sr = SupplyRate::new(z(s.nrows(), s.nrows()), s.clone(), r.clone())?;
            super::super::check_dims(sys, &sr)?;
            let (s0, r0) = (sr.s().clone(), sr.r().clone());
            affine(
                (z(ny, ny), -eye(ny)),
                (s0, z(ny, nu)),
                (r0, z(nu, nu)),
                true,
            )
        }
    };
    Ok(Family {
        reports_square_root,
        ..f
    })
}

#[cfg(test)]
mod tests {
    use approx::relative_eq;
    use nalgebra::DMatrix;

    use super::super::{supply_at, IndexKind};
    use super::family;
    use crate::lti::StateSpace;
    use crate::supply::SupplyRate;

    fn same(a: &SupplyRate, b: &SupplyRate) -> bool {
        let eq = |x: &DMatrix<f64>, y: &DMatrix<f64>| {
            x.shape() == y.shape()
                && x.iter()
                    .zip(y.iter())
                    .all(|(u, v)| relative_eq!(u, v, epsilon = 1e-15, max_relative = 1e-15))
        };
        eq(a.q(), b.q()) && eq(a.s(), b.s()) && eq(a.r(), b.r())
    }

    /// Each family at $\theta$ is the supply its index names: OSP at $\varepsilon$, ISP at
    /// $\delta$, $\mathcal L_2$ at $\gamma^2$ and the cone of centre $c$ at $r^2$ (so that the
    /// index is $\theta$ or $\sqrt\theta$ whatever the centre: $c \in \{-3, 0, \tfrac12, 10\}$).
    #[test]
    fn each_family_at_theta_is_the_supply_of_its_index() {
        let sys = StateSpace::new(
            DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 1.0, -2.0]),
            DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 1.0]),
            DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 0.0, 1.0]),
            DMatrix::zeros(2, 2),
        )
        .expect("valid");
        let at = |kind: &IndexKind, theta: f64| {
            supply_at(&family(&sys, kind).expect("square").fam, theta).expect("valid")
        };
        for v in [0.25, 2.0] {
            let osp = SupplyRate::osp(2, v).expect("valid");
            assert!(same(&at(&IndexKind::Osp, v), &osp), "OSP {v}");
            let isp = SupplyRate::isp(2, v).expect("valid");
            assert!(same(&at(&IndexKind::Isp, v), &isp), "ISP {v}");
            let l2 = SupplyRate::l2_gain(2, 2, v).expect("valid");
            assert!(same(&at(&IndexKind::L2Gain, v * v), &l2), "L2 {v}");
            for center in [-3.0, 0.0, 0.5, 10.0] {
                let conic = SupplyRate::conic_cr(2, center, v).expect("valid");
                let kind = IndexKind::Conic { center };
                assert!(same(&at(&kind, v * v), &conic), "conic {center} {v}");
            }
        }
    }
}

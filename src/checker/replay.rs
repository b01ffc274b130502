//! Witnesses checked by plain simulation: the exact $J_k$ of a given $(x_0, u)$, its replay
//! through [`StateSpace::simulate_piecewise_constant`](crate::lti::StateSpace::simulate_piecewise_constant) and [`SupplyRate::supply_integral`] on
//! a refined grid with Richardson extrapolation, and random Monte Carlo trials comparing both.

use nalgebra::DVector;
use rand::SeedableRng;

use self::rand_distr_free::standard_normal;
use super::{CheckerError, CheckerSettings, ScheduledLti};
use crate::linalg::{norm2, symmetrize};
use crate::supply::{Interpolation, SupplyRate};

/// The witness $(x_0, u_0, \dots, u_{k-1})$ of an eigenvector $z$ of $J_k$, per subsystem and
/// interval.
pub(super) fn split_z(
    plant: &ScheduledLti,
    z: &DVector<f64>,
    k: usize,
) -> (Vec<DVector<f64>>, Vec<DVector<f64>>) {
    let mut off = 0;
    let x0 = plant
        .subsystems
        .iter()
        .map(|s| {
            let v = z.rows(off, s.system.n_x()).into_owned();
            off += s.system.n_x();
            v
        })
        .collect();
    let inputs = (0..k)
        .map(|j| z.rows(off + j * plant.n_u, plant.n_u).into_owned())
        .collect();
    (x0, inputs)
}

/// $J_k(x_0, u)$ for $k = 1..$`inputs.len()` along one trajectory, from the exact per-interval
/// Van Loan forms (the exact value that [`replay`] approximates by simulation).
///
/// # Errors
/// [`CheckerError`] when the claim, $x_0$ or the inputs do not match the plant.
pub fn exact_values(
    plant: &ScheduledLti,
    supply: &SupplyRate,
    weights: &[f64],
    x0: &[DVector<f64>],
    inputs: &[DVector<f64>],
) -> Result<Vec<f64>, CheckerError> {
    plant.check_claim(supply, weights)?;
    let x0 = stack_x0(plant, x0, inputs)?;
    let (n, nu) = (plant.n_x(), plant.n_u());
    let a = plant.a();
    let pt = plant.p_tilde(weights);
    let v0 = x0.dot(&(&pt * &x0));
    let mut x = x0;
    let mut sup = 0.0;
    let mut out = Vec::with_capacity(inputs.len());
    for (k, u) in inputs.iter().enumerate() {
        let (w, e22) = plant.interval(&a, supply, k);
        let mut xi = DVector::zeros(n + nu);
        xi.rows_mut(0, n).copy_from(&x);
        xi.rows_mut(n, nu).copy_from(u);
        sup += xi.dot(&(&w * &xi));
        x = e22.view((0, 0), (n, n + nu)) * &xi;
        out.push(sup - (x.dot(&(&pt * &x)) - v0));
    }
    Ok(out)
}

fn stack_x0(
    plant: &ScheduledLti,
    x0: &[DVector<f64>],
    inputs: &[DVector<f64>],
) -> Result<DVector<f64>, CheckerError> {
    if x0.len() != plant.subsystems.len() {
        return Err(CheckerError::Count {
            name: "x0 (one per subsystem)",
            expected: plant.subsystems.len(),
            got: x0.len(),
        });
    }
    if inputs.is_empty() || inputs.len() > plant.intervals() {
        return Err(CheckerError::Count {
            name: "inputs (1..=K)",
            expected: plant.intervals(),
            got: inputs.len(),
        });
    }
    for (i, u) in inputs.iter().enumerate() {
        if u.len() != plant.n_u() {
            return Err(CheckerError::Dimension {
                name: "input length",
                index: i,
                expected: plant.n_u(),
                got: u.len(),
            });
        }
    }
    let mut out = DVector::zeros(plant.n_x());
    let mut off = 0;
    for (i, (s, v)) in plant.subsystems.iter().zip(x0).enumerate() {
        if v.len() != s.system.n_x() {
            return Err(CheckerError::Dimension {
                name: "x0 length",
                index: i,
                expected: s.system.n_x(),
                got: v.len(),
            });
        }
        out.rows_mut(off, v.len()).copy_from(v);
        off += v.len();
    }
    Ok(out)
}

/// Length, relative to its interval, of the extra sub-step that [`replay`] places just before
/// every grid time: the piecewise-linear interpolation of $(u, y)$ then smears the input's jump
/// over this sub-step only, an error of at most `REPLAY_JUMP_FRACTION`$\cdot h$ times twice the
/// largest $|w(u, y)|$ on it (which Richardson extrapolation does not remove).
pub const REPLAY_JUMP_FRACTION: f64 = 1e-9;

/// $J_k$ for $k = 1..$`inputs.len()` by plain simulation: each subsystem through
/// [`StateSpace::simulate_piecewise_constant`](crate::lti::StateSpace::simulate_piecewise_constant) on a refined grid (`substeps` per interval, plus a
/// sub-step of relative length [`REPLAY_JUMP_FRACTION`] before every grid time so that the linear
/// interpolation of [`SupplyRate::supply_integral`] does not smear the input's jumps), the
/// supply by [`SupplyRate::supply_integral`] (trapezoid-exact for linear pieces), and
/// Richardson extrapolation between `substeps` and `2·substeps`.
///
/// # Errors
/// [`CheckerError`] when the claim, $x_0$ or the inputs do not match the plant, or a simulation or
/// supply integral fails.
pub fn replay(
    plant: &ScheduledLti,
    supply: &SupplyRate,
    weights: &[f64],
    x0: &[DVector<f64>],
    inputs: &[DVector<f64>],
    substeps: usize,
) -> Result<Vec<f64>, CheckerError> {
    plant.check_claim(supply, weights)?;
    stack_x0(plant, x0, inputs)?;
    let m = substeps.max(1);
    let coarse = replay_once(plant, supply, weights, x0, inputs, m)?;
    let fine = replay_once(plant, supply, weights, x0, inputs, 2 * m)?;
    Ok(coarse
        .iter()
        .zip(&fine)
        .map(|(c, f)| (4.0 * f - c) / 3.0)
        .collect())
}

/// The refined times of [`replay_once`] on `grid` ($t_0 < \dots < t_K$): $m$ equal sub-steps of
/// each interval, then one more at $t_{j+1} - $[`REPLAY_JUMP_FRACTION]$\cdot h_j$, and $t_K$.
struct RefinedGrid {
    times: Vec<f64>,
    /// The interval of the sub-interval that starts at each refined time (the last: $K - 1$).
    owner: Vec<usize>,
    /// The refined index of each $t_{j+1}$.
    marks: Vec<usize>,
}

fn refined_grid(grid: &[f64], m: usize) -> RefinedGrid {
    let k = grid.len() - 1;
    let (mut times, mut owner, mut marks) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..k {
        let (a, b) = (grid[j], grid[j + 1]);
        let h = b - a;
        for p in 0..m {
            times.push(a + h * p as f64 / m as f64);
            owner.push(j);
        }
        times.push(b - REPLAY_JUMP_FRACTION * h);
        owner.push(j);
        marks.push(times.len());
    }
    times.push(grid[k]);
    owner.push(k - 1);
    RefinedGrid {
        times,
        owner,
        marks,
    }
}

fn replay_once(
    plant: &ScheduledLti,
    supply: &SupplyRate,
    weights: &[f64],
    x0: &[DVector<f64>],
    inputs: &[DVector<f64>],
    m: usize,
) -> Result<Vec<f64>, CheckerError> {
    let RefinedGrid {
        times,
        owner,
        marks,
    } = refined_grid(&plant.times()[..=inputs.len()], m);
    let u_samples: Vec<Vec<f64>> = owner
        .iter()
        .map(|&j| inputs[j].iter().copied().collect())
        .collect();
    let mut y = vec![DVector::<f64>::zeros(plant.n_y()); times.len()];
    let mut dv = vec![0.0; times.len()];
    for (i, s) in plant.subsystems.iter().enumerate() {
        let ui: Vec<DVector<f64>> = owner[..owner.len() - 1]
            .iter()
            .map(|&j| &plant.phi_u[i].values()[j] * &inputs[j])
            .collect();
        let traj = s.system.simulate_piecewise_constant(&times, &ui, &x0[i])?;
        let p = symmetrize(&s.storage) * weights[i];
        let v0 = x0[i].dot(&(&p * &x0[i]));
        for (idx, (yi, xi)) in traj.outputs.iter().zip(&traj.states).enumerate() {
            y[idx] += &plant.phi_y[i].values()[owner[idx]] * yi;
            dv[idx] += xi.dot(&(&p * xi)) - v0;
        }
    }
    let y_samples: Vec<Vec<f64>> = y.iter().map(|v| v.iter().copied().collect()).collect();
    let cum = supply.supply_integral(
        &times,
        &u_samples,
        &y_samples,
        Interpolation::PiecewiseLinear,
    )?;
    Ok(marks.iter().map(|&idx| cum[idx] - dv[idx]).collect())
}

/// Result of [`monte_carlo`].
#[derive(Debug, Clone, PartialEq)]
pub struct MonteCarloReport {
    /// Trials run.
    pub trials: usize,
    /// Smallest $J_k/\mathrm{scale}$ seen over all trials and horizons, where the scale is
    /// $\sum|{\rm terms}|$ (supply magnitude plus both storages).
    pub min_relative: f64,
    /// Largest relative disagreement between the simulated and exact $J_k$.
    pub max_disagreement: f64,
}

/// Random Gaussian $(x_0, u)$ trials, simulated by [`replay`] and compared with
/// [`exact_values`].
///
/// # Errors
/// As [`replay`] and [`exact_values`]; [`CheckerError::Parameter`] for invalid settings
/// ([`CheckerSettings::validate`]).
pub fn monte_carlo(
    plant: &ScheduledLti,
    supply: &SupplyRate,
    weights: &[f64],
    trials: usize,
    seed: u64,
    settings: &CheckerSettings,
) -> Result<MonteCarloReport, CheckerError> {
    settings.validate()?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut min_relative = f64::INFINITY;
    let mut max_dis: f64 = 0.0;
    let pt = plant.p_tilde(weights);
    for _ in 0..trials {
        let x0: Vec<DVector<f64>> = plant
            .subsystems
            .iter()
            .map(|s| DVector::from_fn(s.system.n_x(), |_, _| standard_normal(&mut rng)))
            .collect();
        let inputs: Vec<DVector<f64>> = (0..plant.intervals())
            .map(|_| DVector::from_fn(plant.n_u(), |_, _| standard_normal(&mut rng)))
            .collect();
        let sim = replay(
            plant,
            supply,
            weights,
            &x0,
            &inputs,
            settings.replay_substeps,
        )?;
        let ex = exact_values(plant, supply, weights, &x0, &inputs)?;
        let z2: f64 = x0.iter().map(|v| v.norm_squared()).sum::<f64>()
            + inputs.iter().map(|v| v.norm_squared()).sum::<f64>();
        let scale = (supply.scale() * z2 * (plant.times()[plant.intervals()] - plant.times()[0])
            + norm2(&pt) * z2)
            .max(f64::MIN_POSITIVE);
        for (s, e) in sim.iter().zip(&ex) {
            min_relative = min_relative.min(s / scale);
            max_dis = max_dis.max((s - e).abs() / scale);
        }
    }
    Ok(MonteCarloReport {
        trials,
        min_relative,
        max_disagreement: max_dis,
    })
}

/// Box–Muller on a seeded generator (rand's normal distribution lives in another crate).
mod rand_distr_free {
    use rand::Rng;
    pub fn standard_normal(rng: &mut impl Rng) -> f64 {
        let u1: f64 = rng.gen_range(f64::MIN_POSITIVE..1.0);
        let u2: f64 = rng.gen();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

#[cfg(test)]
#[path = "replay_tests.rs"]
mod replay_tests;

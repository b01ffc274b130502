//! The exact checker's values against an independent closed form: each subsystem solved in
//! its eigenbasis ($A_i = V\Lambda V^{-1}$ from LAPACK's `dgeev`, no matrix exponential) and
//! the supply integrated term by term, $\int_0^h e^{\mu t}dt = (e^{\mu h} - 1)/\mu$.

use crate::common::*;
use nalgebra::{Complex, DMatrix, DVector};
use proptest::prelude::*;
use proptest::test_runner::Config;
use qsr_sched::checker::*;
use qsr_sched::scheduling::Schedule;
use qsr_sched::theorems::ScheduledSubsystem;
use qsr_sched::tolerance::{CHECKER_REPLAY_RTOL, CHECKER_RTOL};
use qsr_sched::{StateSpace, SupplyRate};
use rand::Rng;

type C = Complex<f64>;

/// Eigen-decomposition of a real matrix: eigenvalues and right eigenvectors (columns).
fn eig(a: &DMatrix<f64>) -> (Vec<C>, Vec<Vec<C>>) {
    let n = a.nrows();
    let mut m: Vec<f64> = a.as_slice().to_vec();
    let (mut wr, mut wi) = (vec![0.0; n], vec![0.0; n]);
    let mut vl = vec![0.0; 1];
    let mut vr = vec![0.0; n * n];
    let lwork = (8 * n).max(1) as i32;
    let mut work = vec![0.0; lwork as usize];
    let mut info = 0;
    unsafe {
        lapack::dgeev(
            b'N', b'V', n as i32, &mut m, n as i32, &mut wr, &mut wi, &mut vl, 1, &mut vr,
            n as i32, &mut work, lwork, &mut info,
        );
    }
    assert_eq!(info, 0, "dgeev failed");
    let lam: Vec<C> = (0..n).map(|j| C::new(wr[j], wi[j])).collect();
    let col = |j: usize| -> Vec<f64> { vr[j * n..(j + 1) * n].to_vec() };
    let mut vecs = Vec::with_capacity(n);
    let mut j = 0;
    while j < n {
        if wi[j] == 0.0 {
            vecs.push(col(j).into_iter().map(|v| C::new(v, 0.0)).collect());
            j += 1;
        } else {
            let (re, im) = (col(j), col(j + 1));
            vecs.push((0..n).map(|i| C::new(re[i], im[i])).collect());
            vecs.push((0..n).map(|i| C::new(re[i], -im[i])).collect());
            j += 2;
        }
    }
    (lam, vecs)
}

/// $(e^{\mu h} - 1)/\mu$ without cancellation for small $|\mu h|$.
fn e_int(mu: C, h: f64) -> C {
    let z = mu * h;
    if z.norm() < 1e-3 {
        // h(1 + z/2 + z²/6 + z³/24 + z⁴/120): the next term is below 1e-17 relative.
        let mut s = C::new(1.0, 0.0);
        let mut t = C::new(1.0, 0.0);
        for k in 2..=6 {
            t = t * z / k as f64;
            s += t;
        }
        s * h
    } else {
        let (x, y) = (z.re, z.im);
        let em1 = C::new(
            x.exp_m1() * y.cos() - 2.0 * (y / 2.0).sin().powi(2),
            x.exp() * y.sin(),
        );
        em1 / mu
    }
}

fn cmat(m: &DMatrix<f64>) -> DMatrix<C> {
    m.map(|v| C::new(v, 0.0))
}

/// The reference $J_k(x_0, u)$, $k = 1..$`inputs.len()`, and a bound on its own rounding
/// (`κ(V)·u·(sum of the magnitudes of the terms)`, times a dimension factor).
struct Reference {
    values: Vec<f64>,
    rounding: Vec<f64>,
    /// Sum of the magnitudes of the terms of $J_k$ (the size its error is relative to).
    scale: Vec<f64>,
}

fn sampled(s: &Schedule) -> &qsr_sched::scheduling::SampledSchedule {
    match s {
        Schedule::Sampled(s) => s,
        _ => unreachable!("the instances are sampled by construction"),
    }
}

/// Eigenbases of the subsystems: $(\Lambda_i, V_i)$, $V_i^{-1}$, and $\max_i\kappa_F(V_i)$.
struct Bases {
    eigs: Vec<(Vec<C>, Vec<Vec<C>>)>,
    vinv: Vec<DMatrix<C>>,
    kappa: f64,
}

fn bases(plant: &ScheduledLti) -> Bases {
    let eigs: Vec<_> = plant
        .subsystems()
        .iter()
        .map(|p| eig(p.system.a()))
        .collect();
    let vmat = |v: &Vec<Vec<C>>| DMatrix::from_fn(v.len(), v.len(), |i, j| v[j][i]);
    let vinv: Vec<DMatrix<C>> = eigs
        .iter()
        .map(|(_, v)| vmat(v).try_inverse().expect("diagonalizable"))
        .collect();
    let kappa = eigs
        .iter()
        .zip(&vinv)
        .map(|((_, v), vi)| vmat(v).norm() * vi.norm())
        .fold(1.0, f64::max);
    Bases { eigs, vinv, kappa }
}

/// On interval $k$ (length $h$, input $u$, states $x$ at its start): the modes $(\lambda, g)$
/// and $y_{\rm eq}$ with $y(t) = \sum g\,e^{\lambda t} + y_{\rm eq}$, and the states at its end.
fn interval_modes(
    inst: &Instance,
    b: &Bases,
    x: &[DVector<f64>],
    u: &DVector<f64>,
    k: usize,
    h: f64,
) -> (Vec<(C, DVector<C>)>, DVector<C>, Vec<DVector<f64>>) {
    let plant = &inst.plant;
    let mut modes = vec![];
    let mut y_eq = DVector::<C>::zeros(plant.n_y());
    let mut next = vec![];
    for (i, sub) in plant.subsystems().iter().enumerate() {
        let ScheduledSubsystem { phi_u, phi_y, .. } = &inst.subs[i];
        let (pu, py) = (&sampled(phi_u).values()[k], &sampled(phi_y).values()[k]);
        let sys = &sub.system;
        let v = pu * u;
        let lu = sys.a().clone().lu();
        let x_eq = -lu.solve(&(sys.b() * &v)).expect("Hurwitz");
        let c0 = &b.vinv[i] * (&x[i] - &x_eq).map(|v| C::new(v, 0.0));
        let (lam, vecs) = &b.eigs[i];
        let pyc = cmat(&(py * sys.c()));
        let mut xe = x_eq.map(|v| C::new(v, 0.0));
        for (j, (l, vj)) in lam.iter().zip(vecs).enumerate() {
            let vj = DVector::from_column_slice(vj) * c0[j];
            modes.push((*l, &pyc * &vj));
            xe += vj * (*l * h).exp();
        }
        y_eq += (py * (sys.c() * &x_eq + sys.d() * &v)).map(|v| C::new(v, 0.0));
        next.push(xe.map(|z| z.re));
    }
    (modes, y_eq, next)
}

/// $\int_0^h w(u, y)\,dt$ for $y = \sum g\,e^{\lambda t} + y_{\rm eq}$, term by term, and the sum
/// of the magnitudes of the terms.
fn interval_supply(
    (modes, y_eq): (&[(C, DVector<C>)], &DVector<C>),
    supply: &SupplyRate,
    u: &DVector<f64>,
    h: f64,
) -> (f64, f64) {
    let (q, s) = (cmat(supply.q()), cmat(supply.s()));
    let uc = u.map(|v| C::new(v, 0.0));
    let (mut sup, mut mag) = (0.0, 0.0);
    let mut add = |z: C| {
        sup += z.re;
        mag += z.norm();
    };
    for (lm, gm) in modes {
        for (ll, gl) in modes {
            add((gm.transpose() * &q * gl)[0] * e_int(*lm + *ll, h));
        }
        add((gm.transpose() * &q * y_eq)[0] * e_int(*lm, h) * 2.0);
        add((gm.transpose() * &s * &uc)[0] * e_int(*lm, h) * 2.0);
    }
    add((y_eq.transpose() * &q * y_eq)[0] * h);
    add((y_eq.transpose() * &s * &uc)[0] * h * 2.0);
    add(C::new(u.dot(&(supply.r() * u)) * h, 0.0));
    (sup, mag)
}

/// $J_k$ along one trajectory in closed form (see the module doc).
fn modal_reference(
    inst: &Instance,
    supply: &SupplyRate,
    weights: &[f64],
    x0: &[DVector<f64>],
    inputs: &[DVector<f64>],
) -> Reference {
    let plant = &inst.plant;
    let times = plant.times();
    let b = bases(plant);
    let storage = |x: &[DVector<f64>]| -> f64 {
        plant
            .subsystems()
            .iter()
            .zip(weights)
            .zip(x)
            .map(|((p, w), x)| w * x.dot(&(&p.storage * x)))
            .sum()
    };
    let v0 = storage(x0);
    let mut x: Vec<DVector<f64>> = x0.to_vec();
    let (mut sup, mut mag) = (0.0, 0.0);
    let (mut values, mut rounding, mut scale) = (vec![], vec![], vec![]);
    let dims = (plant.n_x() + plant.n_y() + plant.n_u()) as f64;
    for (k, u) in inputs.iter().enumerate() {
        let h = times[k + 1] - times[k];
        let (modes, y_eq, next) = interval_modes(inst, &b, &x, u, k, h);
        let (s_k, m_k) = interval_supply((&modes, &y_eq), supply, u, h);
        sup += s_k;
        mag += m_k;
        x = next;
        let v1 = storage(&x);
        values.push(sup - (v1 - v0));
        let size = mag + v1.abs() + v0.abs();
        rounding.push(b.kappa * f64::EPSILON * dims * size);
        scale.push(size);
    }
    Reference {
        values,
        rounding,
        scale,
    }
}

fn cfg(cases: u32) -> Config {
    qsr_sched::generators::proptest_config(cases, "proptest-regressions/checker_reference.txt")
}

/// The same random plants as `tests/checker.rs` (N subsystems of 1..=`nx_max` states, Theorem
/// 2's conclusion and weights), keeping the schedules; `stiffness` multiplies every $A_i$
/// (Hurwitz, and $P_iA_i + A_i^\top P_i \prec 0$, stay true; only the exact values are compared
/// on such plants, the claim need not hold there).
fn random_instance(
    seed: u64,
    (n, nu, ny, k): (usize, usize, usize, usize),
    nx_max: usize,
    stiffness: f64,
) -> (Instance, SupplyRate, Vec<f64>) {
    let mut g = rng(seed);
    let t = grid(&mut g, k);
    let s = randn(&mut g, ny, nu);
    let parts: Vec<_> = (0..n)
        .map(|_| {
            let q = neg_semidef(&mut g, ny);
            let nx = g.gen_range(1..=nx_max);
            let (sys, p, sup) = dissipative(&mut g, nx, &q, &s, 0.0);
            let (u, y) = commuting_schedules(&mut g, &s, &t);
            (sys, p, sup, u, y)
        })
        .collect();
    let inst = instance(parts.clone());
    let th = qsr_sched::theorems::theorem2(&inst.subs, &Default::default()).unwrap();
    let inst = if stiffness == 1.0 {
        inst
    } else {
        instance(
            parts
                .into_iter()
                .map(|(sys, p, sup, u, y)| {
                    let a = sys.a() * stiffness;
                    let sys = StateSpace::new(a, sys.b().clone(), sys.c().clone(), sys.d().clone())
                        .unwrap();
                    (sys, p, sup, u, y)
                })
                .collect(),
        )
    };
    (inst, th.conclusion.unwrap(), th.storage_weights.unwrap())
}

/// $(x_0, u)$ with entries uniform in $[-1, 1]$, and $|z|^2 = |x_0|^2 + \sum_j|u_j|^2$.
fn random_trajectory(
    plant: &ScheduledLti,
    seed: u64,
) -> (Vec<DVector<f64>>, Vec<DVector<f64>>, f64) {
    let mut g = rng(seed ^ 0x55);
    let x0: Vec<DVector<f64>> = plant
        .subsystems()
        .iter()
        .map(|s| DVector::from_fn(s.system.n_x(), |_, _| g.gen_range(-1.0..1.0)))
        .collect();
    let u: Vec<DVector<f64>> = (0..plant.intervals())
        .map(|_| DVector::from_fn(plant.n_u(), |_, _| g.gen_range(-1.0..1.0)))
        .collect();
    let z2 = x0.iter().chain(&u).map(|v| v.norm_squared()).sum();
    (x0, u, z2)
}

// ---------------------------------------------------------------------------------------------
// A proven bound on the replay's error.

fn norm2(m: &DMatrix<f64>) -> f64 {
    if m.is_empty() {
        return 0.0;
    }
    m.clone().svd(false, false).singular_values.max()
}

/// $P^{1/2}$ and $P^{-1/2}$ of an SPD matrix.
fn sqrt_pair(p: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let e = p.clone().symmetric_eigen();
    assert!(
        e.eigenvalues.min() > 0.0,
        "storages are SPD by construction"
    );
    let f = |g: fn(f64) -> f64| {
        &e.eigenvectors * DMatrix::from_diagonal(&e.eigenvalues.map(g)) * e.eigenvectors.transpose()
    };
    (f(f64::sqrt), f(|v| 1.0 / v.sqrt()))
}

/// Per unit $|z|^2$: the replay's error at horizon $k$ is at most
/// `quad[k]`$/m^2$ + `jump[k]` + `rounding`$\cdot m$ (cumulative over intervals $j < k$).
///
/// *Proof.* $P = \operatorname{blkdiag}(P_i)$ (the construction's storages) has
/// $PA + A^\top P \prec 0$, so $e^{At}$ contracts $|v|_P = |P^{1/2}v|$. On interval $j$
/// ($u_j$ constant, $|u_j| \le |z|$): $|x(t)|_P \le X_j + h_j\|P^{1/2}B_j\|$ with
/// $X_{j+1} = X_j + h_j\|P^{1/2}B_j\|$, $X_0 = \|P^{1/2}\|$; $\dot x(t) = e^{A(t-t_j)}\dot x(t_j)$
/// gives $|y''| \le Y_2 = \|C_jAP^{-1/2}\|(\|P^{1/2}AP^{-1/2}\|X_j + \|P^{1/2}B_j\|)$ and
/// $|y| \le Y = \|C_jP^{-1/2}\|(X_j + h_j\|P^{1/2}B_j\|) + \|D_j\|$. The states are exact at the
/// samples; on a sub-step of length $\tau$ the linear interpolant $\ell$ of $y$ has
/// $|y - \ell| \le (t-a)(a+\tau-t)Y_2/2$ and $|w(u, y) - w(u, \ell)| \le |y - \ell|\,2(\|Q\|Y +
/// \|S\|)$, so $m$ sub-steps of $h_j/m$ cost at most $B_j(m) = h_j^3Y_2(\|Q\|Y + \|S\|)/(6m^2)$.
/// The jump sub-step costs at most $T_j = 2\varepsilon_jh_j(\|Q\|Y'^2 + 2\|S\|Y' + \|R\|)$,
/// $\varepsilon_j$ = [`REPLAY_JUMP_FRACTION`], $Y' = \max(Y_j, Y_{j+1})$. Richardson
/// $(4f - c)/3$ of the runs with $2m$ and $m$ sub-steps: $|{\rm error}| \le (4(B/4 + T) + B +
/// T)/3 = 2B(m)/3 + 5T/3$. Rounding (first order): $\epsilon\cdot\dim$ per sub-step of the
/// $3m$ per interval, relative to the unit scale.
struct ReplayBound {
    quad: Vec<f64>,
    jump: Vec<f64>,
    rounding: f64,
    /// $\sum_j h_j(\|Q\|Y_j^2 + 2\|S\|Y_j + \|R\|) + \|P̃\|X_K^2$: the size of $J_k$ per unit $|z|^2$.
    unit_scale: f64,
}

impl ReplayBound {
    fn new(inst: &Instance, supply: &SupplyRate, weights: &[f64]) -> Self {
        let plant = &inst.plant;
        let subs = plant.subsystems();
        let blk = |f: &dyn Fn(usize) -> DMatrix<f64>| -> DMatrix<f64> {
            let n = plant.n_x();
            let mut m = DMatrix::zeros(n, n);
            let mut off = 0;
            for i in 0..subs.len() {
                let b = f(i);
                m.view_mut((off, off), (b.nrows(), b.ncols())).copy_from(&b);
                off += b.nrows();
            }
            m
        };
        let p = blk(&|i| subs[i].storage.clone());
        let a = blk(&|i| subs[i].system.a().clone());
        let lyap = &p * &a + a.transpose() * &p;
        assert!(
            lyap.symmetric_eigen().eigenvalues.max() < 0.0,
            "P contracts A"
        );
        let wmax = weights.iter().copied().fold(0.0, f64::max);
        let (ph, pih) = sqrt_pair(&p);
        let a_p = norm2(&(&ph * &a * &pih));
        let (q, s, r) = (norm2(supply.q()), norm2(supply.s()), norm2(supply.r()));
        let times = plant.times();
        let kk = plant.intervals();
        let mut x = norm2(&ph);
        let (mut ys, mut y2s, mut bps) = (vec![], vec![], vec![]);
        for j in 0..kk {
            let (b, c, d) = stacked(inst, j);
            let h = times[j + 1] - times[j];
            let bp = norm2(&(&ph * &b));
            y2s.push(norm2(&(&c * &a * &pih)) * (a_p * x + bp));
            ys.push(norm2(&(&c * &pih)) * (x + h * bp) + norm2(&d));
            bps.push(bp);
            x += h * bp;
        }
        let (mut quad, mut jump, mut unit_scale) = (vec![], vec![], 0.0);
        let (mut qc, mut jc) = (0.0, 0.0);
        for j in 0..kk {
            let h = times[j + 1] - times[j];
            let yj = ys[j].max(*ys.get(j + 1).unwrap_or(&0.0));
            qc += h.powi(3) * y2s[j] * (q * ys[j] + s) / 6.0 * 2.0 / 3.0;
            jc += 2.0 * REPLAY_JUMP_FRACTION * h * (q * yj * yj + 2.0 * s * yj + r) * 5.0 / 3.0;
            unit_scale += h * (q * ys[j] * ys[j] + 2.0 * s * ys[j] + r);
            quad.push(qc);
            jump.push(jc);
        }
        // ‖P̃‖ ≤ max wᵢ‖Pᵢ‖ and |x|² ≤ ‖P^{-1}‖|x|_P².
        unit_scale += wmax * norm2(&p) * norm2(&(&pih * &pih)) * x * x;
        let dims = (plant.n_x() + plant.n_u() + plant.n_y()) as f64;
        let rounding = 3.0 * kk as f64 * dims * f64::EPSILON * unit_scale;
        Self {
            quad,
            jump,
            rounding,
            unit_scale,
        }
    }

    /// The bound at horizon $k$ (1-based) for $m$ sub-steps, per unit $|z|^2$.
    fn at(&self, k: usize, m: usize) -> f64 {
        let m = m as f64;
        self.quad[k - 1] / (m * m) + self.jump[k - 1] + self.rounding * (m + 2.0)
    }

    /// Fewest sub-steps $m \ge 16$ (at most [`MAX_SUBSTEPS`]) with the quadrature part of the
    /// bound below [`REPLAY_TARGET_RTOL`] of the unit scale at every horizon.
    fn substeps(&self) -> usize {
        let worst = self.quad.last().copied().unwrap_or(0.0);
        let m = (worst / (REPLAY_TARGET_RTOL * self.unit_scale))
            .sqrt()
            .ceil();
        (m as usize).clamp(16, MAX_SUBSTEPS)
    }
}

/// Accuracy, relative to the size of $J_k$, to which the tests drive the replay (by choosing
/// its number of sub-steps from [`ReplayBound`]): a tenth of the agreement
/// [`CHECKER_REPLAY_RTOL`] that the checker asks of a witness's replay.
const REPLAY_TARGET_RTOL: f64 = CHECKER_REPLAY_RTOL / 10.0;

/// Cap on the sub-steps per interval (the bound stays valid above the target when it binds).
const MAX_SUBSTEPS: usize = 1 << 14;

/// $(B_j, C_j, D_j)$ of the scheduled system on interval $j$ (the checker's own construction,
/// redone from the schedules).
fn stacked(inst: &Instance, j: usize) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let plant = &inst.plant;
    let (n, nu, ny) = (plant.n_x(), plant.n_u(), plant.n_y());
    let (mut b, mut c, mut d) = (
        DMatrix::zeros(n, nu),
        DMatrix::zeros(ny, n),
        DMatrix::zeros(ny, nu),
    );
    let mut off = 0;
    for (i, sub) in plant.subsystems().iter().enumerate() {
        let pu = &sampled(&inst.subs[i].phi_u).values()[j];
        let py = &sampled(&inst.subs[i].phi_y).values()[j];
        let sys = &sub.system;
        let ni = sys.n_x();
        b.view_mut((off, 0), (ni, nu)).copy_from(&(sys.b() * pu));
        c.view_mut((0, off), (ny, ni)).copy_from(&(py * sys.c()));
        d += py * sys.d() * pu;
        off += ni;
    }
    (b, c, d)
}

// ---------------------------------------------------------------------------------------------
// The tests.

/// Sizes up to N = 6 subsystems, n_x ≤ 12 in all, n_u, n_y ≤ 4, K ≤ 4 intervals.
fn sizes() -> impl Strategy<Value = (usize, usize, usize, usize)> {
    (1usize..=6, 1usize..=4, 1usize..=4, 1usize..=4)
}

fn nx_max(n: usize) -> usize {
    (12 / n).min(6)
}

/// The exact difference $|a - b|$ against the closed form: within the checker's own slack
/// [`CHECKER_RTOL`]$\cdot\dim z$ of the size of the terms, plus the closed form's rounding.
fn assert_matches_reference(ex: &[f64], rf: &Reference, dim_z: usize) -> Result<(), TestCaseError> {
    for (k, (a, b)) in ex.iter().zip(&rf.values).enumerate() {
        let tol = CHECKER_RTOL * dim_z as f64 * rf.scale[k] + rf.rounding[k];
        prop_assert!(
            (a - b).abs() <= tol,
            "k = {}: Van Loan {a:e}, closed form {b:e}, tolerance {tol:e}",
            k + 1
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(cfg(32))]

    /// The checker's exact $J_k(x_0, u)$ (Van Loan forms with halving and doubling) equals the
    /// closed-form modal solution $\int\!w$ of the interval ODEs, on plants made stiff by up to
    /// $10^3$ (poles to about $-5\cdot10^4$), to the checker's own slack.
    #[test]
    fn exact_values_match_the_modal_closed_form(seed in any::<u64>(), sizes in sizes(), log_stiff in 0.0..3.0f64) {
        let (inst, claim, w) = random_instance(seed, sizes, nx_max(sizes.0), 10f64.powf(log_stiff));
        let (x0, u, _) = random_trajectory(&inst.plant, seed);
        let ex = exact_values(&inst.plant, &claim, &w, &x0, &u).unwrap();
        let rf = modal_reference(&inst, &claim, &w, &x0, &u);
        assert_matches_reference(&ex, &rf, inst.plant.n_x() + u.len() * inst.plant.n_u())?;
    }

    /// Exact per-trajectory values agree with plain simulation within the simulation's proven
    /// error bound ([`ReplayBound`]: quadrature, jump sub-steps, rounding), its sub-steps chosen
    /// so that the bound is below [`REPLAY_TARGET_RTOL`] of the size of $J_k$.
    #[test]
    fn exact_values_agree_with_simulation(seed in any::<u64>(), sizes in sizes()) {
        let (inst, claim, w) = random_instance(seed, sizes, nx_max(sizes.0), 1.0);
        let plant = &inst.plant;
        let (x0, u, z2) = random_trajectory(plant, seed);
        let bound = ReplayBound::new(&inst, &claim, &w);
        let m = bound.substeps();
        let ex = exact_values(plant, &claim, &w, &x0, &u).unwrap();
        let sim = replay(plant, &claim, &w, &x0, &u, m).unwrap();
        for (k, (a, b)) in ex.iter().zip(&sim).enumerate() {
            let tol = bound.at(k + 1, m) * z2;
            prop_assert!((a - b).abs() <= tol, "k = {}, m = {m}: exact {a:e}, simulated {b:e}, bound {tol:e}", k + 1);
        }
    }

}

proptest! {
    #![proptest_config(cfg(8))]

    /// Monte Carlo never violates what the exact check certifies: with Theorem 2's conclusion
    /// proved ($J_k \succeq 0$), every simulated $J_k/\mathrm{scale}$ is $\ge -$(the proven replay
    /// bound) $-$ the check's accepted slack, and the disagreement is within the bound.
    #[test]
    fn monte_carlo_never_contradicts_exact_check(seed in any::<u64>(), sizes in sizes()) {
        let (inst, claim, w) = random_instance(seed, sizes, nx_max(sizes.0), 1.0);
        monte_carlo_within_bound(&inst, &claim, &w, seed)?;
    }
}

/// `monte_carlo` with the sub-steps from [`ReplayBound`]; its relative values are divided by
/// $\mathrm{scale} = (\max|Q, S, R|\,T + \|\tilde P\|_2)|z|^2$, so the bound per unit $|z|^2$
/// is divided by $\max|Q, S, R|\,T + \|\tilde P\|_2$.
fn monte_carlo_within_bound(
    inst: &Instance,
    claim: &SupplyRate,
    w: &[f64],
    seed: u64,
) -> Result<(), TestCaseError> {
    let plant = &inst.plant;
    let rep = check(plant, claim, w, &CheckerSettings::default()).unwrap();
    prop_assert!(rep.holds, "min relative λ_min {}", rep.min_relative);
    let bound = ReplayBound::new(inst, claim, w);
    let settings = CheckerSettings {
        replay_substeps: bound.substeps(),
        ..CheckerSettings::default()
    };
    let mc = monte_carlo(plant, claim, w, 8, seed, &settings).unwrap();
    let kk = plant.intervals();
    let horizon = plant.times()[kk] - plant.times()[0];
    let p_norm = plant
        .subsystems()
        .iter()
        .zip(w)
        .map(|(s, wi)| wi * norm2(&s.storage))
        .fold(0.0, f64::max);
    let rel = bound.at(kk, settings.replay_substeps) / (claim.scale() * horizon + p_norm);
    prop_assert!(
        mc.max_disagreement <= rel,
        "disagreement {:e} > bound {rel:e}",
        mc.max_disagreement
    );
    prop_assert!(
        mc.min_relative >= -rel - rep.tolerance,
        "{:e}",
        mc.min_relative
    );
    Ok(())
}

/// On the stiff instances where Monte Carlo once disagreed with the exact values by 1.5e-6
/// and more (the third: `PROPTEST_CASES=1000`) at 16 sub-steps (poles to −17 on intervals of 0.9: λτ ≈ 1 per sub-step): the exact side
/// matches the modal closed form to rounding, the disagreement was the replay's quadrature
/// error (within its proven bound at 16 sub-steps), and it vanishes with the sub-steps the
/// bound asks for.
#[test]
fn monte_carlo_agrees_on_a_stiff_instance() {
    let cases = [
        (15446619962657693985, (1, 3, 3, 1)),
        (16729392289155444283, (2, 2, 3, 1)),
        (16114182225185277029, (2, 1, 3, 2)),
    ];
    for (seed, sizes) in cases {
        let (inst, claim, w) = random_instance(seed, sizes, 6, 1.0);
        let (x0, u, z2) = random_trajectory(&inst.plant, seed);
        let ex = exact_values(&inst.plant, &claim, &w, &x0, &u).unwrap();
        let rf = modal_reference(&inst, &claim, &w, &x0, &u);
        let dim_z = inst.plant.n_x() + sizes.3 * sizes.1;
        assert_matches_reference(&ex, &rf, dim_z).unwrap();
        let bound = ReplayBound::new(&inst, &claim, &w);
        let sim16 = replay(&inst.plant, &claim, &w, &x0, &u, 16).unwrap();
        for (k, (s, e)) in sim16.iter().zip(&ex).enumerate() {
            assert!((s - e).abs() <= bound.at(k + 1, 16) * z2);
        }
        monte_carlo_within_bound(&inst, &claim, &w, seed).unwrap();
    }
}

//! Test-side references of `tests/kyp_families.rs` (independent of the library's level sets):
//! frequency responses by a complex LU solve, attained maxima, and a Hamiltonian bisection.
#![allow(dead_code)]

use nalgebra::{Complex, DMatrix};
use qsr_sched::generators::{self, families, instances::rng};
use qsr_sched::StateSpace;
use rand::Rng;

pub(crate) type C = Complex<f64>;

// ---------------------------------------------------------------------------------------------
// Test-side references.

/// $G(j\omega)$ by a complex LU solve written here (not the library's `freq_response`);
/// `None` when $j\omega I - A$ is numerically singular.
pub(crate) fn g_at(sys: &StateSpace, omega: f64) -> Option<DMatrix<C>> {
    let n = sys.n_x();
    let jw_minus_a = DMatrix::from_fn(n, n, |i, j| {
        C::new(-sys.a()[(i, j)], if i == j { omega } else { 0.0 })
    });
    let b = sys.b().map(|v| C::new(v, 0.0));
    let x = jw_minus_a.lu().solve(&b)?;
    let g = sys.c().map(|v| C::new(v, 0.0)) * x + sys.d().map(|v| C::new(v, 0.0));
    g.iter()
        .all(|z| z.re.is_finite() && z.im.is_finite())
        .then_some(g)
}

/// $\sigma_{\max}(G(j\omega))$ by nalgebra's complex SVD ($\omega = \infty$: $\sigma_{\max}(D)$).
pub(crate) fn sigma_max(sys: &StateSpace, omega: f64) -> f64 {
    if omega.is_infinite() {
        return sys.d().singular_values().max();
    }
    g_at(sys, omega).map_or(0.0, |g| g.singular_values().max())
}

/// $\lambda_{\min}(\operatorname{He} G(j\omega))$, $\operatorname{He} G = \tfrac12(G + G^*)$
/// ($\omega = \infty$: $\lambda_{\min}(\tfrac12(D + D^\top))$). `+∞` where $G$ cannot be evaluated.
pub(crate) fn he_min(sys: &StateSpace, omega: f64) -> f64 {
    let g = if omega.is_infinite() {
        Some(sys.d().map(|v| C::new(v, 0.0)))
    } else {
        g_at(sys, omega)
    };
    match g {
        Some(g) => {
            let h = (&g + g.adjoint()) * C::new(0.5, 0.0);
            h.symmetric_eigen()
                .eigenvalues
                .iter()
                .fold(f64::INFINITY, |a, v| a.min(*v))
        }
        None => f64::INFINITY,
    }
}

/// Eigenvalues of a real matrix by nalgebra's real Schur form (`None`: no convergence).
pub(crate) fn schur_eigenvalues(h: DMatrix<f64>) -> Option<Vec<C>> {
    let s = nalgebra::linalg::Schur::try_new(h, f64::EPSILON, 100_000)?;
    Some(s.complex_eigenvalues().iter().copied().collect())
}

/// Frequencies to probe around the poles of $A$: each damped frequency $\operatorname{Im} p$
/// with a golden-section bracket of a few times $|\operatorname{Re} p|$ (where a light
/// resonance sits).
pub(crate) fn pole_brackets(sys: &StateSpace) -> Vec<(f64, f64)> {
    let eig = schur_eigenvalues(sys.a().clone()).unwrap_or_default();
    let mut out = Vec::new();
    for p in eig.iter().filter(|p| p.im >= 0.0) {
        let centre = p.im.max(p.norm());
        let width = 10.0 * p.re.abs().max(1e-12 * centre);
        out.push(((p.im - width).max(0.0), p.im + width));
        // A real pole (or a heavily damped one): its corner frequency.
        out.push((0.5 * centre, 2.0 * centre));
    }
    out
}

/// Golden-section search of `f` on $[lo, hi]$ for its maximum; returns (argmax, max).
pub(crate) fn golden_max(
    f: &dyn Fn(f64) -> f64,
    mut lo: f64,
    mut hi: f64,
    iters: usize,
) -> (f64, f64) {
    let phi = 0.5 * (5f64.sqrt() - 1.0);
    let (mut x1, mut x2) = (hi - phi * (hi - lo), lo + phi * (hi - lo));
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..iters {
        if f1 < f2 {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + phi * (hi - lo);
            f2 = f(x2);
        } else {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - phi * (hi - lo);
            f1 = f(x1);
        }
    }
    if f1 > f2 {
        (x1, f1)
    } else {
        (x2, f2)
    }
}

/// The largest value of `f` (a function of ω evaluated exactly where it is reported) over
/// 0, ∞, a 1 500-point logarithmic grid over 14 decades, golden-section refinement around
/// every pole and around the best grid point. Returns (ω, value): the value is *attained*.
pub(crate) fn attained_max(sys: &StateSpace, f: &dyn Fn(f64) -> f64) -> (f64, f64) {
    let mut best = (0.0, f(0.0));
    let mut consider = |w: f64, v: f64| {
        if v > best.1 {
            best = (w, v);
        }
    };
    consider(f64::INFINITY, f(f64::INFINITY));
    let pts = 1500;
    let grid: Vec<f64> = (0..=pts)
        .map(|k| 10f64.powf(-6.0 + 14.0 * k as f64 / pts as f64))
        .collect();
    let mut kbest = 0;
    let mut vbest = f64::NEG_INFINITY;
    for (k, &w) in grid.iter().enumerate() {
        let v = f(w);
        if v > vbest {
            vbest = v;
            kbest = k;
        }
        consider(w, v);
    }
    let (lo, hi) = (grid[kbest.saturating_sub(1)], grid[(kbest + 1).min(pts)]);
    let (w, v) = golden_max(f, lo, hi, 120);
    consider(w, v);
    for (lo, hi) in pole_brackets(sys) {
        let (w, v) = golden_max(f, lo, hi, 160);
        consider(w, v);
    }
    best
}

/// Which index a reference is for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Kind {
    L2,
    Isp,
}

/// An index reference: `attained` is a value the index provably does not beat (a lower bound
/// of γ, an upper bound of δ*: evaluated at `omega`); `accurate` is the Hamiltonian
/// bisection's value (the infeasible end, to 1e-12 relative), `None` where the bisection was
/// not reliable (Schur failed, or the Hamiltonian is not defined).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Reference {
    pub(crate) attained: f64,
    pub(crate) omega: f64,
    pub(crate) accurate: Option<f64>,
    /// The bisection's feasible end (no crossing found): the reference's value on that side.
    pub(crate) feasible: Option<f64>,
}

/// The frequency-domain value of the index at ω: $\sigma_{\max}$ (L2, maximised over ω) or
/// $-\lambda_{\min}(\operatorname{He} G)$ (ISP, whose index is the minimum of $\lambda_{\min}$).
pub(crate) fn score(sys: &StateSpace, kind: Kind, omega: f64) -> f64 {
    match kind {
        Kind::L2 => sigma_max(sys, omega),
        Kind::Isp => -he_min(sys, omega),
    }
}

/// The Hamiltonian of the supply at level `t` (γ for L2, δ for ISP), whose imaginary
/// eigenvalues $j\omega$ are the frequencies where $\gamma^2 I - G^*G$ (resp.
/// $G + G^* - 2\delta I$) is singular. `None` when $\hat R$ is not invertible.
pub(crate) fn hamiltonian(sys: &StateSpace, kind: Kind, t: f64) -> Option<DMatrix<f64>> {
    let (a, b, c, d) = (sys.a(), sys.b(), sys.c(), sys.d());
    let n = a.nrows();
    let (f, g, h) = match kind {
        Kind::L2 => {
            // R = γ²I − DᵀD; H = [A + BR⁻¹DᵀC, BR⁻¹Bᵀ; −Cᵀ(I + DR⁻¹Dᵀ)C, −(A + BR⁻¹DᵀC)ᵀ].
            let r = DMatrix::identity(d.ncols(), d.ncols()) * (t * t) - d.transpose() * d;
            let ri = r.cholesky()?.inverse();
            let f = a + b * &ri * d.transpose() * c;
            let g = b * &ri * b.transpose();
            let h = -(c.transpose()
                * (DMatrix::identity(d.nrows(), d.nrows()) + d * &ri * d.transpose())
                * c);
            (f, g, h)
        }
        Kind::Isp => {
            // R = D + Dᵀ − 2δI; zeros of G(s) + G(−s)ᵀ − 2δI: [A − BR⁻¹C, BR⁻¹Bᵀ; −CᵀR⁻¹C, −(A − BR⁻¹C)ᵀ].
            let r = d + d.transpose() - DMatrix::identity(d.nrows(), d.nrows()) * (2.0 * t);
            let ri = r.cholesky()?.inverse();
            let f = a - b * &ri * c;
            let g = b * &ri * b.transpose();
            let h = -(c.transpose() * &ri * c);
            (f, g, h)
        }
    };
    let mut m = DMatrix::zeros(2 * n, 2 * n);
    m.view_mut((0, 0), (n, n)).copy_from(&f);
    m.view_mut((0, n), (n, n)).copy_from(&g);
    m.view_mut((n, 0), (n, n)).copy_from(&h);
    m.view_mut((n, n), (n, n)).copy_from(&(-f.transpose()));
    Some(m)
}

/// At level `t`: the largest score evaluated at the near-imaginary eigenvalues of the
/// Hamiltonian (with a short golden refinement), `Some(score)` if one reaches `t` (then `t` is
/// infeasible, and the score is attained), `None` if none does; `Err` if Schur failed.
pub(crate) fn crossing(sys: &StateSpace, kind: Kind, t: f64) -> Result<Option<(f64, f64)>, ()> {
    let level = |v: f64| match kind {
        Kind::L2 => v,
        Kind::Isp => -v,
    };
    let Some(h) = hamiltonian(sys, kind, t) else {
        return Err(());
    };
    let hn = h.norm().max(f64::MIN_POSITIVE);
    let eig = schur_eigenvalues(h).ok_or(())?;
    let mut best: Option<(f64, f64)> = None;
    for z in eig
        .iter()
        .filter(|z| z.im >= 0.0 && z.re.abs() <= 1e-6 * z.norm().max(1e-3 * hn))
    {
        let w = z.im;
        let f = |x: f64| score(sys, kind, x);
        let mut cand = (w, f(w));
        let width = 1e-6 * w.max(1e-12) + 4.0 * z.re.abs();
        let g = golden_max(&f, (w - width).max(0.0), w + width, 60);
        if g.1 > cand.1 {
            cand = g;
        }
        if best.map_or(true, |b| cand.1 > b.1) {
            best = Some(cand);
        }
    }
    Ok(best.filter(|&(_, s)| s >= level(t)))
}

/// The reference of an index: attained frequency scan, then Hamiltonian bisection to 1e-12.
pub(crate) fn reference(sys: &StateSpace, kind: Kind) -> Reference {
    let (mut omega, top) = attained_max(sys, &|w| score(sys, kind, w));
    // In "level" units (γ for L2, δ for ISP): `inf` is infeasible and attained.
    let to_level = |s: f64| match kind {
        Kind::L2 => s,
        Kind::Isp => -s,
    };
    let attained = to_level(top);
    let scale = sys.scale().max(1e-300);
    // Bisection in level units. L2: infeasible = lower end, feasible above. ISP: infeasible =
    // upper end, feasible below. `toward_feasible(x, s)` moves x by relative step s.
    let feas_dir = match kind {
        Kind::L2 => 1.0,
        Kind::Isp => -1.0,
    };
    let mut infeasible = attained;
    let mut step = 1e-3 * attained.abs().max(1e-3 * scale);
    let mut feasible = None;
    for _ in 0..60 {
        let t = infeasible + feas_dir * step;
        match crossing(sys, kind, t) {
            Err(()) => break,
            Ok(Some((w, s))) => {
                if to_level(s) * feas_dir > infeasible * feas_dir {
                    infeasible = to_level(s);
                    omega = w;
                }
                step *= 2.0;
            }
            Ok(None) => {
                feasible = Some(t);
                break;
            }
        }
    }
    let mut accurate = None;
    if let Some(mut fe) = feasible {
        let mut ok = true;
        for _ in 0..200 {
            if (fe - infeasible).abs() <= 1e-12 * infeasible.abs().max(1e-9 * scale) {
                break;
            }
            let mid = 0.5 * (fe + infeasible);
            match crossing(sys, kind, mid) {
                Err(()) => {
                    ok = false;
                    break;
                }
                Ok(Some((w, s))) => {
                    // The attained score is at least as infeasible as `mid`; it must stay on
                    // the infeasible side of `fe`, or `fe` was misjudged feasible.
                    let s = to_level(s);
                    let next = if s * feas_dir > mid * feas_dir {
                        s
                    } else {
                        mid
                    };
                    if next * feas_dir >= fe * feas_dir {
                        infeasible = next;
                        ok = false;
                        break;
                    }
                    infeasible = next;
                    omega = w;
                }
                Ok(None) => fe = mid,
            }
        }
        if ok {
            accurate = Some(infeasible);
            feasible = Some(fe);
        } else {
            feasible = None;
        }
    }
    Reference {
        attained: if kind == Kind::L2 {
            attained.max(infeasible)
        } else {
            attained.min(infeasible)
        },
        omega,
        accurate,
        feasible,
    }
}

// ---------------------------------------------------------------------------------------------
// The three families.

pub(crate) const FAMILIES: [&str; 3] = ["generic", "lightly_damped", "spread"];

/// System `i` of the evaluation: family `i mod 3`, everything else drawn from seed `i`.
/// n from 2 to 12, n_u, n_y from 1 to 3 (square for half the cases, so that ISP applies),
/// with D in half the cases.
pub(crate) fn system(i: u64) -> (usize, StateSpace) {
    let fam = (i % 3) as usize;
    let mut r = rng(0x8_0000 + i);
    let nu = r.gen_range(1..=3usize);
    let ny = if r.gen_bool(0.5) {
        nu
    } else {
        r.gen_range(1..=3usize)
    };
    let with_d = r.gen_bool(0.5);
    let sys = match fam {
        0 => {
            let n = r.gen_range(2..=12usize);
            let x = generators::instances::randn(&mut r, n, n);
            let y = generators::instances::randn(&mut r, n, n);
            let alpha = 10f64.powf(r.gen_range(-2.0..0.0));
            let a = -(&x * x.transpose() / n as f64 + DMatrix::identity(n, n) * alpha)
                + (&y - y.transpose());
            let b = generators::instances::randn(&mut r, n, nu);
            let c = generators::instances::randn(&mut r, ny, n);
            let d = if with_d {
                generators::instances::randn(&mut r, ny, nu) * 0.5
            } else {
                DMatrix::zeros(ny, nu)
            };
            StateSpace::new(a, b, c, d).unwrap()
        }
        1 => {
            let modes = r.gen_range(1..=6usize);
            families::lightly_damped(&mut r, modes, nu, ny, with_d)
        }
        _ => {
            let n = r.gen_range(2..=12usize);
            families::spread(&mut r, n, nu, ny, 5.0, with_d)
        }
    };
    (fam, sys)
}

//! One evaluation of `index` and `verify` against the references, and the tallies, for
//! `tests/kyp_families.rs`.
#![allow(dead_code)]

use nalgebra::DMatrix;
use qsr_sched::kyp::indices::{index, IndexAnswer, IndexKind};
use qsr_sched::kyp::{verify, KypSettings, Verdict, Witness};
use qsr_sched::{StateSpace, SupplyRate};

use super::kyp_reference::*;

// ---------------------------------------------------------------------------------------------
// One evaluation.

/// What the library answered for one index of one system.
#[derive(Debug, Clone, Default)]
pub(crate) struct IndexOutcome {
    pub(crate) evaluated: bool,
    pub(crate) error: Option<String>,
    pub(crate) no_finite: bool,
    pub(crate) within: bool,
    pub(crate) certified: bool,
    /// lower > upper on a returned bracket.
    pub(crate) inverted: bool,
    /// The certified side beyond the attained reference (γ below it, δ above it).
    pub(crate) false_certificate: bool,
    /// `Dissipative` just past the attained reference (the supply has a witness).
    pub(crate) false_dissipative: bool,
    /// verify at the reference·(1 ∓ 1e-3), on the infeasible side, not `NotDissipative`.
    pub(crate) miss_far: bool,
    /// verify at the attained reference·(1 ∓ 1e-6), on the infeasible side, not `NotDissipative`.
    pub(crate) miss_past: bool,
    /// The accurate reference outside the returned bracket (relative slack 1e-9): informative,
    /// one of the two is off.
    pub(crate) excludes_reference: bool,
    /// verify at the reference·(1 ± 1e-6), on the feasible side, not `Dissipative`.
    pub(crate) miss_near: bool,
    /// The verdicts past (1e-6), far past (1e-3) and before (1e-6) the reference.
    pub(crate) verdicts: [&'static str; 3],
    /// A `NotDissipative` witness on the feasible side that the test confirms: the reference
    /// was wrong there (counted, and the case is then judged against the witness).
    pub(crate) reference_refuted: bool,
    /// A frequency witness the test could not confirm (its ω does not violate the supply).
    pub(crate) unconfirmed_witness: bool,
    /// A `dissipative_within` certificate refuted at the reference frequency
    /// ([`within_consistent`]).
    pub(crate) false_within: bool,
    pub(crate) verify_errors: usize,
    /// The Hamiltonian bisection gave an accurate reference.
    pub(crate) accurate_reference: bool,
    pub(crate) detail: String,
}

/// The supply of the family at level `t`.
pub(crate) fn supply(sys: &StateSpace, kind: Kind, t: f64) -> SupplyRate {
    let (nu, ny) = (sys.n_u(), sys.n_y());
    match kind {
        Kind::L2 => SupplyRate::l2_gain(nu, ny, t).unwrap(),
        Kind::Isp => SupplyRate::new(
            DMatrix::zeros(ny, ny),
            DMatrix::identity(ny, nu) * 0.5,
            DMatrix::identity(nu, nu) * -t,
        )
        .unwrap(),
    }
}

/// Whether a frequency witness at level `t` is confirmed by the test's own evaluation.
pub(crate) fn witness_confirmed(sys: &StateSpace, kind: Kind, t: f64, w: &Witness) -> Option<bool> {
    match w {
        Witness::Frequency { omega, .. } => {
            let s = score(sys, kind, *omega);
            Some(match kind {
                Kind::L2 => s > t * (1.0 - 1e-10),
                Kind::Isp => -s < t + 1e-10 * t.abs().max(1e-12),
            })
        }
        _ => None,
    }
}

/// Whether a `dissipative_within` certificate with `eta` for level `t` is consistent at ω:
/// $M(P) \preceq \eta I$ gives, along the steady state $x = H(j\omega)u$,
/// $H = (j\omega I - A)^{-1}B$ (where the storage terms cancel),
/// $\Pi(\omega) + \eta(I + H^*H) \succeq 0$. `false` means the certificate is refuted (a
/// relative slack of 1e-9 on the size of the terms allows for the test's own rounding).
pub(crate) fn within_consistent(
    sys: &StateSpace,
    kind: Kind,
    t: f64,
    eta: f64,
    omega: f64,
) -> bool {
    let (n, m) = (sys.n_x(), sys.n_u());
    let jw_minus_a = DMatrix::from_fn(n, n, |i, j| {
        C::new(-sys.a()[(i, j)], if i == j { omega } else { 0.0 })
    });
    let (Some(h), Some(g)) = (
        jw_minus_a.lu().solve(&sys.b().map(|x| C::new(x, 0.0))),
        g_at(sys, omega),
    ) else {
        return true;
    };
    let pi = match kind {
        Kind::L2 => DMatrix::<C>::identity(m, m) * C::new(t * t, 0.0) - g.adjoint() * &g,
        Kind::Isp => {
            (&g + g.adjoint()) * C::new(0.5, 0.0) - DMatrix::<C>::identity(m, m) * C::new(t, 0.0)
        }
    };
    let hh = DMatrix::<C>::identity(m, m) + h.adjoint() * &h;
    let size = pi
        .iter()
        .chain(hh.iter())
        .fold(0.0_f64, |a, z| a.max(z.norm()))
        * (1.0 + eta)
        + t.abs() * t.abs().max(1.0);
    let pert = &pi + hh * C::new(eta, 0.0);
    let pert = (&pert + pert.adjoint()) * C::new(0.5, 0.0);
    pert.symmetric_eigen()
        .eigenvalues
        .iter()
        .fold(f64::INFINITY, |a, x| a.min(*x))
        >= -1e-9 * size
}

/// `index` for one kind, judged against the reference.
pub(crate) fn judge_index(sys: &StateSpace, kind: Kind, rf: &Reference, o: &mut IndexOutcome) {
    let settings = KypSettings::default();
    let mag = |v: f64| v.abs().max(1e-3 * sys.scale());
    let ik = match kind {
        Kind::L2 => IndexKind::L2Gain,
        Kind::Isp => IndexKind::Isp,
    };
    match index(sys, &ik, &settings) {
        Err(e) => o.error = Some(e.to_string()),
        Ok(IndexAnswer::NoFiniteIndex(r)) => {
            o.no_finite = true;
            o.detail += &format!("no_finite_index: {r}; ");
        }
        Ok(ans) => {
            let b = ans.bracket().unwrap();
            o.certified = matches!(ans, IndexAnswer::Certified(_));
            o.within = !o.certified;
            o.inverted = b.lower > b.upper;
            if o.certified {
                o.false_certificate = match kind {
                    // The certified γ must be ≥ every attained σ_max (slack: rounding of the test's own σ).
                    Kind::L2 => b.upper < rf.attained * (1.0 - 1e-10),
                    Kind::Isp => b.lower > rf.attained + 1e-10 * mag(rf.attained),
                };
            }
            if let Some(acc) = rf.accurate {
                let slack = 1e-9 * mag(acc);
                o.excludes_reference = acc < b.lower - slack || acc > b.upper + slack;
            }
            o.detail += &format!(
                "bracket [{:e}, {:e}] ({}); ",
                b.lower,
                b.upper,
                if o.certified { "certified" } else { "within" }
            );
        }
    }
}

/// `index` and `verify` for one index kind of one system, judged against `reference`.
pub(crate) fn evaluate(sys: &StateSpace, kind: Kind, rf: &Reference) -> IndexOutcome {
    let mut o = IndexOutcome {
        evaluated: true,
        accurate_reference: rf.accurate.is_some(),
        ..Default::default()
    };
    let scale = sys.scale();
    // Relative perturbations in "level" units; `past` = towards infeasible.
    let mag = |v: f64| v.abs().max(1e-3 * scale);
    let (past, before): (Box<dyn Fn(f64, f64) -> f64>, Box<dyn Fn(f64, f64) -> f64>) = match kind {
        Kind::L2 => (
            Box::new(move |v, e| v * (1.0 - e)),
            Box::new(move |v, e| v * (1.0 + e)),
        ),
        Kind::Isp => (
            Box::new(move |v, e| v + e * mag(v)),
            Box::new(move |v, e| v - e * mag(v)),
        ),
    };
    judge_index(sys, kind, rf, &mut o);
    judge_verdicts(sys, kind, rf, &mut o, &past, &before);
    o
}

/// The verdicts of `verify` just past, far past and just before the reference.
pub(crate) fn judge_verdicts(
    sys: &StateSpace,
    kind: Kind,
    rf: &Reference,
    o: &mut IndexOutcome,
    past: &dyn Fn(f64, f64) -> f64,
    before: &dyn Fn(f64, f64) -> f64,
) {
    let settings = KypSettings::default();
    let (val, feas_val) = (
        rf.accurate.unwrap_or(rf.attained),
        rf.feasible.unwrap_or(rf.attained),
    );
    let mut run = |t: f64| -> Option<Verdict> {
        if kind == Kind::L2 && t <= 0.0 {
            return None;
        }
        match verify(sys, &supply(sys, kind, t), &settings) {
            Ok(v) => Some(v),
            Err(e) => {
                o.verify_errors += 1;
                o.detail += &format!("verify({t:e}) error: {e}; ");
                None
            }
        }
    };
    // Just past the attained reference: a witness exists (at rf.omega), so never `dissipative`.
    let t1 = past(rf.attained, 1e-6);
    let v1 = run(t1);
    // Far past the accurate reference: should be refuted.
    let t2 = past(val, 1e-3);
    let v2 = run(t2);
    // Just before the accurate reference (its feasible end): should be proved.
    let t3 = before(feas_val, 1e-6);
    let v3 = run(t3);
    let name = |v: &Option<Verdict>| v.as_ref().map_or("error", |v| v.name());
    o.verdicts = [name(&v1), name(&v2), name(&v3)];
    o.false_dissipative =
        matches!(v1, Some(Verdict::Dissipative(_))) || matches!(v2, Some(Verdict::Dissipative(_)));
    o.miss_far = !matches!(v2, Some(Verdict::NotDissipative(_)));
    o.miss_past = !matches!(v1, Some(Verdict::NotDissipative(_)));
    for (t, v) in [(t1, &v1), (t2, &v2), (t3, &v3)] {
        if let Some(Verdict::DissipativeWithin(c)) = v {
            if !within_consistent(sys, kind, t, c.eta, rf.omega) {
                o.false_within = true;
                o.detail += &format!(
                    "dissipative_within at {t:e} with η = {:e} refuted at ω = {:e}; ",
                    c.eta, rf.omega
                );
            }
        }
        if let Some(Verdict::NotDissipative(w)) = v {
            match witness_confirmed(sys, kind, t, w) {
                Some(false) => {
                    o.unconfirmed_witness = true;
                    o.detail += &format!("unconfirmed witness at {t:e}: {w:?}; ");
                }
                Some(true) if t == t3 => o.reference_refuted = true,
                _ => {}
            }
        }
    }
    // A confirmed witness before the reference means the reference was wrong, not the library.
    o.miss_near = !matches!(v3, Some(Verdict::Dissipative(_))) && !o.reference_refuted;
    o.detail += &format!("ref attained {:e} at ω = {:e}, accurate {:?}, feasible {:?}; verify {t1:e}: {}, {t2:e}: {}, {t3:e}: {}", rf.attained, rf.omega, rf.accurate, rf.feasible, o.verdicts[0], o.verdicts[1], o.verdicts[2]);
}

/// Both indices of system `i` (ISP only for square systems).
pub(crate) fn evaluate_system(i: u64) -> (usize, StateSpace, IndexOutcome, IndexOutcome) {
    let (fam, sys) = system(i);
    let l2 = evaluate(&sys, Kind::L2, &reference(&sys, Kind::L2));
    let isp = if sys.n_u() == sys.n_y() {
        evaluate(&sys, Kind::Isp, &reference(&sys, Kind::Isp))
    } else {
        IndexOutcome::default()
    };
    (fam, sys, l2, isp)
}

// ---------------------------------------------------------------------------------------------
// Summary.

#[derive(Debug, Default, Clone)]
pub(crate) struct Tally {
    pub(crate) systems: usize,
    pub(crate) errors: usize,
    pub(crate) no_finite: usize,
    pub(crate) within: usize,
    pub(crate) certified: usize,
    pub(crate) inverted: usize,
    pub(crate) false_certificate: usize,
    pub(crate) false_dissipative: usize,
    pub(crate) miss_far: usize,
    pub(crate) miss_past: usize,
    pub(crate) miss_near: usize,
    pub(crate) excludes_reference: usize,
    pub(crate) verify_errors: usize,
    pub(crate) reference_refuted: usize,
    pub(crate) unconfirmed_witness: usize,
    pub(crate) false_within: usize,
    pub(crate) no_accurate_reference: usize,
}

impl Tally {
    fn add(&mut self, o: &IndexOutcome) {
        if !o.evaluated {
            return;
        }
        self.systems += 1;
        self.errors += o.error.is_some() as usize;
        self.no_finite += o.no_finite as usize;
        self.within += o.within as usize;
        self.certified += o.certified as usize;
        self.inverted += o.inverted as usize;
        self.false_certificate += o.false_certificate as usize;
        self.false_dissipative += o.false_dissipative as usize;
        self.miss_far += o.miss_far as usize;
        self.miss_past += o.miss_past as usize;
        self.excludes_reference += o.excludes_reference as usize;
        self.miss_near += o.miss_near as usize;
        self.verify_errors += o.verify_errors;
        self.reference_refuted += o.reference_refuted as usize;
        self.unconfirmed_witness += o.unconfirmed_witness as usize;
        self.false_within += o.false_within as usize;
        self.no_accurate_reference += (!o.accurate_reference) as usize;
    }
    fn row(&self, name: &str) -> String {
        format!(
            "| {name:<22} | {:>5} | {:>4} | {:>6} | {:>6} | {:>5} | {:>4} | {:>5} | {:>5} | {:>5} | {:>5} | {:>4} | {:>4} | {:>4} | {:>5} | {:>5} | {:>5} | {:>5} |",
            self.systems,
            self.errors,
            self.no_finite,
            self.within,
            self.certified,
            self.inverted,
            self.false_certificate,
            self.false_dissipative,
            self.miss_far,
            self.miss_past,
            self.miss_near,
            self.verify_errors,
            self.reference_refuted,
            self.unconfirmed_witness,
            self.false_within,
            self.no_accurate_reference,
            self.excludes_reference,
        )
    }
}

pub(crate) const HEADER: &str = "| family / index         |  sys  | err  | nofin  | within | cert  | inv  | fcert | fdiss | miss3 | miss6p | miss6 | verr | refd | uwit | fwith | noacc | excl |";

/// Runs systems `range`, prints the table, returns (per-family L2, per-family ISP, failing ids).
pub(crate) fn run_range(
    range: std::ops::Range<u64>,
) -> ([Tally; 3], [Tally; 3], Vec<(u64, String)>) {
    use rayon::prelude::*;
    let results: Vec<_> = range
        .clone()
        .into_par_iter()
        .map(|i| (i, evaluate_system(i)))
        .collect();
    let mut l2: [Tally; 3] = Default::default();
    let mut isp: [Tally; 3] = Default::default();
    let mut notes = Vec::new();
    for (i, (fam, sys, a, b)) in &results {
        l2[*fam].add(a);
        isp[*fam].add(b);
        for (k, o) in [("l2", a), ("isp", b)] {
            if !o.evaluated {
                continue;
            }
            let bad = o.error.is_some()
                || o.inverted
                || o.false_certificate
                || o.false_dissipative
                || o.miss_far
                || o.miss_past
                || o.miss_near
                || o.excludes_reference
                || o.verify_errors > 0
                || o.unconfirmed_witness
                || o.no_finite;
            if bad {
                notes.push((
                    *i,
                    format!(
                        "system {i} ({}, n = {}, n_u = {}, n_y = {}, D {}), {k}: err {:?}; {}",
                        FAMILIES[*fam],
                        sys.n_x(),
                        sys.n_u(),
                        sys.n_y(),
                        if sys.d().iter().any(|v| *v != 0.0) {
                            "≠ 0"
                        } else {
                            "= 0"
                        },
                        o.error,
                        o.detail
                    ),
                ));
            }
        }
    }
    eprintln!("{HEADER}");
    for f in 0..3 {
        eprintln!("{}", l2[f].row(&format!("{} l2", FAMILIES[f])));
    }
    for f in 0..3 {
        eprintln!("{}", isp[f].row(&format!("{} isp", FAMILIES[f])));
    }
    eprintln!("{}", sum(&l2).row("all l2"));
    eprintln!("{}", sum(&isp).row("all isp"));
    eprintln!("columns: err = index error (CLI exit 1); nofin = no_finite_index; inv = inverted bracket; fcert = certified side beyond the attained reference; fdiss = `dissipative` past the reference; miss3 = not `not_dissipative` at 1e-3 past the accurate reference; miss6p = not `not_dissipative` at 1e-6 past the attained reference; miss6 = not `dissipative` at 1e-6 before; verr = verify errors; refd = reference refuted by a confirmed witness; uwit = witness the test could not confirm; fwith = `dissipative_within` certificate refuted at the reference frequency; noacc = no accurate (Hamiltonian) reference; excl = bracket excludes the accurate reference (slack 1e-9)");
    for (_, n) in &notes {
        eprintln!("{n}");
    }
    (l2, isp, notes)
}

pub(crate) fn sum(t: &[Tally; 3]) -> Tally {
    let mut s = Tally::default();
    for x in t {
        s.systems += x.systems;
        s.errors += x.errors;
        s.no_finite += x.no_finite;
        s.within += x.within;
        s.certified += x.certified;
        s.inverted += x.inverted;
        s.false_certificate += x.false_certificate;
        s.false_dissipative += x.false_dissipative;
        s.miss_far += x.miss_far;
        s.miss_past += x.miss_past;
        s.excludes_reference += x.excludes_reference;
        s.no_accurate_reference += x.no_accurate_reference;
        s.miss_near += x.miss_near;
        s.verify_errors += x.verify_errors;
        s.reference_refuted += x.reference_refuted;
        s.unconfirmed_witness += x.unconfirmed_witness;
        s.false_within += x.false_within;
    }
    s
}

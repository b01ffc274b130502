//! Refuted claims of the paper keep their counterexamples: each shrunk counterexample of
//! `paper-checks/REPORT.md` (status `refuted`) is stored in `tests/data/refuted/<claim>.json` and
//! replayed here through the public API. A test fails when the refuted claim would now look
//! true on its counterexample (the library changed so that it no longer refutes it).
//!
//! Not replayed here: `VI.table-iii-certified` and `VI.matrix-beats-scalar`, whose
//! counterexamples are the robot's closed-loop runs (minutes; re-checked by `tests/robot.rs` and
//! `cargo run --release -- paper-checks`).

use approx::relative_eq;
use nalgebra::DMatrix;
use qsr_sched::scheduling::construction::{rank_case, RankCase};
use qsr_sched::scheduling::*;
use qsr_sched::theorems::{theorem1, NuReading, ScheduledSubsystem};
use qsr_sched::SupplyRate;
use serde_json::Value;

/// The stored counterexample of `claim`.
fn data(claim: &str) -> Value {
    let path = format!(
        "{}/tests/data/refuted/{claim}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let v: Value = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
    assert_eq!(v["claim"], claim, "{path} names another claim");
    v
}

/// A matrix from JSON rows.
fn matrix(v: &Value) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = serde_json::from_value(v.clone()).expect("rows of numbers");
    let (r, c) = (rows.len(), rows[0].len());
    DMatrix::from_fn(r, c, |i, j| rows[i][j])
}

fn floats(v: &Value) -> Vec<f64> {
    serde_json::from_value(v.clone()).expect("numbers")
}

/// §IV.A: "S full rank and n_u ≤ n_y ⇒ σ̄_u > 0". The stored S is full rank with n_u < n_y, the
/// stored pair pseudo-commutes with it, and σ̄_u = 0 while σ̄_y > 0.
#[test]
fn sigma_u_positive_for_full_rank_s_is_refuted() {
    let d = data("IV.sigma-u-positive");
    let (s, pu, py) = (matrix(&d["S"]), matrix(&d["phi_u"]), matrix(&d["phi_y"]));
    assert!(s.ncols() <= s.nrows(), "the hypothesis n_u ≤ n_y");
    let (rank, case) = rank_case(&s).unwrap();
    assert_eq!(rank, s.ncols().min(s.nrows()), "S is full rank");
    assert_eq!(case, RankCase::FullColumnRank);
    assert!(pseudo_commutes(&pu, &py, &s).unwrap().holds);
    let times = vec![0.0, 1.0];
    let su = Schedule::Sampled(SampledSchedule::constant(times.clone(), pu).unwrap());
    let sy = Schedule::Sampled(SampledSchedule::constant(times, py).unwrap());
    let set = BoundSettings::default();
    assert!(sigma_bar(&sy, &set).unwrap().value > 0.5, "σ̄_y > 0");
    assert_eq!(
        sigma_bar(&su, &set).unwrap().value,
        0.0,
        "σ̄_u = 0 refutes the claim"
    );
}

/// §IV.B Corollary 1 case 2.1: "strongly active at every t ≥ 0 ⇒ δ < 0". The stored
/// $\Phi_u(t) = e^{-t}I$ is full rank at every t, yet the certified lower bound of $\bar\nu_u$ on
/// $[0, T]$ is at most the true $e^{-2T}$, which no positive constant bounds from below.
#[test]
fn corollary1_case_2_1_on_the_half_line_is_refuted() {
    let d = data("IV.corollary1-case-2.1");
    let n = d["n"].as_u64().unwrap() as usize;
    let lip = d["lipschitz"].as_f64().unwrap();
    let set = BoundSettings {
        cells_per_piece: d["cells_per_piece"].as_u64().unwrap() as usize,
    };
    let mut last = f64::INFINITY;
    for t1 in floats(&d["horizons"]) {
        let sch = Schedule::closure(n, 0.0, t1, lip, move |t| {
            DMatrix::identity(n, n) * (-t).exp()
        })
        .unwrap();
        // Strongly active: σ_min(Φ_u(t)) > 0 (full rank) at every sampled t, the end point
        // included (exactly, not up to the numerical-rank tolerance: e^(−40) is below it).
        for i in 0..=64 {
            let m = sch.eval(t1 * i as f64 / 64.0).unwrap();
            assert!(
                m.svd(false, false).singular_values.min() > 0.0,
                "Φ_u is full rank"
            );
        }
        let nu = nu_bar_sum(&[&sch], &set).unwrap().value;
        assert!(
            nu <= (-2.0 * t1).exp() * (1.0 + 1e-12),
            "T = {t1}: ν̄ = {nu} > e^(−2T)"
        );
        assert!(nu <= last);
        last = nu;
    }
    assert!(
        last < 1e-30,
        "the infimum over t ≥ 0 is 0: δ = 0, not δ < 0"
    );
}

/// §V.C: "OSP via Theorem 1: R = 0 iff σ̄²_y,i/√ε_i is constant". On the stored ε and σ̄²_y the
/// ratio is constant, yet Theorem 1 (on OSP subsystems with those indices and constant
/// schedules $\Phi_{u,i} = \Phi_{y,i} = \bar\sigma_{y,i}$) gives $R \ne 0$, equal to the stored
/// value and to the closed form.
#[test]
fn osp_r_zero_iff_constant_ratio_is_refuted() {
    let d = data("V.osp-theorem1-r-zero-iff");
    let (eps, sig2) = (floats(&d["epsilons"]), floats(&d["sigma_bar_y_sq"]));
    let ratio: Vec<f64> = eps.iter().zip(&sig2).map(|(e, s)| s / e.sqrt()).collect();
    assert!(ratio
        .iter()
        .all(|r| relative_eq!(*r, ratio[0], max_relative = 1e-15)));
    let want = d["R"].as_f64().unwrap();
    let closed = qsr_sched::theorems::special_cases::osp_theorem1_r(&eps, &sig2);
    assert!(
        relative_eq!(closed, want, max_relative = 1e-12),
        "closed form R = {closed}"
    );
    let times = vec![0.0, 1.0];
    let subs: Vec<ScheduledSubsystem> = eps
        .iter()
        .zip(&sig2)
        .map(|(&e, &s2)| {
            let phi = DMatrix::from_element(1, 1, s2.sqrt());
            let sch = Schedule::Sampled(SampledSchedule::constant(times.clone(), phi).unwrap());
            ScheduledSubsystem {
                supply: SupplyRate::osp(1, e).unwrap(),
                phi_u: sch.clone(),
                phi_y: sch,
            }
        })
        .collect();
    let th = theorem1(&subs, NuReading::default(), &Default::default()).unwrap();
    assert!(th.applies, "{:?}", th.failed);
    let r = th.conclusion.unwrap().r()[(0, 0)];
    assert!(
        r > 0.1,
        "Theorem 1 gives R = {r}: the claim would look true"
    );
    assert!(
        relative_eq!(r, want, max_relative = 1e-9),
        "Theorem 1 R = {r}, stored {want}"
    );
}

/// §VI.C: "q̄_3 = θ_d(t_3)". With Table I's waypoints θ_d(t_3) = θ_d(t_2) (the stored value),
/// so q̄_3 would repeat q̄_2.
#[test]
fn linearization_points_as_printed_repeat() {
    let d = data("VI.linearization-points");
    let idx: Vec<usize> = serde_json::from_value(d["waypoints"].clone()).unwrap();
    let tr = qsr_sched::robot::trajectory::Trajectory::paper();
    let (a, b) = (
        tr.theta_d(tr.times()[idx[0]]),
        tr.theta_d(tr.times()[idx[1]]),
    );
    assert!(
        (a - b).norm() < 1e-12,
        "θ_d(t_2) = {a}, θ_d(t_3) = {b}: the claim would hold"
    );
    for (v, deg) in a.iter().zip(floats(&d["theta_d_t2_deg"])) {
        assert!(relative_eq!(v.to_degrees(), deg, epsilon = 1e-9));
    }
}

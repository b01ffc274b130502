//! Runner checks: each re-derives a claim on fresh seeded instances and returns what it found.

use nalgebra::DMatrix;
use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::{TestRng, TestRunner};
use serde_json::json;

use super::robot::{
    robot_dissipation_margins, robot_linearization_points, robot_matrix_beats_scalar,
    robot_published_code_not_certified, robot_stability, robot_subcontroller_certificates,
    robot_synthesis_qc, robot_table_matrix_paper, robot_table_matrix_published_code,
    robot_table_scalar, robot_table_unscheduled, robot_theorem2,
};
pub use super::robot::{robot_report, TABLE_III_RTOL};
use super::{PaperChecksError, Status};
use crate::checker::{check, monte_carlo, CheckerSettings, LtiSubsystem, ScheduledLti};
use crate::generators::{self, instances};
use crate::kyp::{check_certificate, popov};
use crate::scheduling::{
    construct, nu_bar_sum, pseudo_commutes, svd_factors, BoundSettings, FreeBlocks,
    SampledSchedule, Schedule,
};
use crate::supply::SupplyRate;
use crate::theorems::literature::{
    forbes_damaren_gamma, isp_delta_base_case, l2_gamma_base_case, l2_theorem1_r_base_case,
    ryan_isp_delta,
};
use crate::theorems::special_cases::osp_theorem1_r;
use crate::theorems::{lemma1, theorem1, theorem2, NuReading, TheoremSettings};
use crate::tolerance::{
    PAPER_CHECK_DENOMINATOR_FLOOR, PAPER_CHECK_MONTE_CARLO_RTOL, PAPER_CHECK_NONNEGATIVE_RTOL,
    PAPER_CHECK_OSP_R_ATOL, PAPER_CHECK_POPOV_RTOL, PAPER_CHECK_TIE_RTOL,
    PAPER_CHECK_VANISHING_ATOL,
};

use super::outcome::fail;
pub use super::outcome::{Context, Outcome};

type CheckFn = fn(&Context) -> Result<Outcome, PaperChecksError>;

/// Every runner check, by name.
pub const CHECKS: &[(&str, CheckFn)] = &[
    ("kyp-certificates-random", kyp_certificates_random),
    ("kyp-sufficiency-exact", kyp_sufficiency_exact),
    ("lemma1-exact-random", lemma1_exact_random),
    ("theorem1-exact-random", theorem1_exact_random),
    ("theorem2-exact-random", theorem2_exact_random),
    ("theorem2-hypotheses-matter", theorem2_hypotheses_matter),
    ("osp-theorem1-r-zero-iff", osp_theorem1_r_zero_iff),
    ("osp-theorem1-r-nonnegative", osp_theorem1_r_nonnegative),
    ("sigma-u-positive-full-rank", sigma_u_positive_full_rank),
    ("corollary1-case-2-1-infinite-horizon", corollary1_case_2_1),
    ("isp-ryan-vs-base-case", isp_ryan_vs_base_case),
    ("l2-gamma-vs-forbes-damaren", l2_gamma_vs_forbes_damaren),
    (
        "l2-forbes-damaren-vs-theorem1",
        l2_forbes_damaren_vs_theorem1,
    ),
    ("free-entry-count-robot", free_entry_count_robot),
    ("robot-synthesis-qc", robot_synthesis_qc),
    (
        "robot-subcontroller-certificates",
        robot_subcontroller_certificates,
    ),
    ("robot-theorem2", robot_theorem2),
    (
        "robot-published-code-not-certified",
        robot_published_code_not_certified,
    ),
    ("robot-stability", robot_stability),
    ("robot-table-iii-unscheduled", robot_table_unscheduled),
    ("robot-table-iii-scalar", robot_table_scalar),
    ("robot-table-iii-matrix-paper", robot_table_matrix_paper),
    (
        "robot-table-iii-matrix-published-code",
        robot_table_matrix_published_code,
    ),
    ("robot-matrix-beats-scalar", robot_matrix_beats_scalar),
    ("robot-dissipation-margins", robot_dissipation_margins),
    ("robot-linearization-points", robot_linearization_points),
];

pub fn exists(name: &str) -> bool {
    CHECKS.iter().any(|(n, _)| *n == name)
}

/// # Errors
/// [`PaperChecksError::Check`] for an unknown check or a check that fails to run.
pub fn run(name: &str, ctx: &Context) -> Result<Outcome, PaperChecksError> {
    let f = CHECKS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, f)| *f)
        .ok_or_else(|| PaperChecksError::Check {
            check: name.into(),
            reason: "unknown check".into(),
        })?;
    f(ctx)
}

fn seeded_runner(seed: u64) -> TestRunner {
    let bytes: Vec<u8> = (0..32)
        .map(|i| (seed.rotate_left(i as u32 * 7) & 0xff) as u8 ^ i as u8)
        .collect();
    TestRunner::new_with_rng(
        proptest::test_runner::Config::default(),
        TestRng::from_seed(proptest::test_runner::RngAlgorithm::ChaCha, &bytes),
    )
}

fn kyp_certificates_random(ctx: &Context) -> Result<Outcome, PaperChecksError> {
    let mut runner = seeded_runner(ctx.seed);
    let (mut worst_lmi, mut worst_popov) = (f64::NEG_INFINITY, f64::INFINITY);
    let mut all = true;
    for k in 0..ctx.cases {
        let (n, nu, ny) = (1 + k % 5, 1 + k % 3, 1 + (k / 3) % 3);
        let inst = generators::dissipative_instance(n, nu, ny)
            .new_tree(&mut runner)
            .map_err(|e| fail("kyp-certificates-random", e))?
            .current();
        let chk = check_certificate(&inst.system, &inst.supply, &inst.certificate.p)
            .map_err(|e| fail("kyp-certificates-random", e))?;
        all &= chk.accepted;
        worst_lmi = worst_lmi.max(chk.lmi_max_eig / chk.lmi_scale.max(f64::MIN_POSITIVE));
        for j in 0..40 {
            let w = 10f64.powf(-3.0 + 6.0 * j as f64 / 39.0);
            let pi = popov::popov_matrix(&inst.system, &inst.supply, w)
                .map_err(|e| fail("kyp-certificates-random", e))?;
            worst_popov =
                worst_popov.min(popov::hermitian_min_eigenvalue(&pi) / inst.supply.scale());
        }
    }
    let ok = all && worst_popov >= -PAPER_CHECK_POPOV_RTOL;
    Ok(Outcome {
        found: if ok { Status::Confirmed } else { Status::Refuted },
        summary: format!("{} random certified instances: every P passed the solver-free check (worst λ_max(M)/scale = {worst_lmi:.2e}); smallest Popov eigenvalue/scale on a 40-point grid = {worst_popov:.2e}", ctx.cases),
        data: json!({"cases": ctx.cases, "worst_lmi_relative": worst_lmi, "worst_popov_relative": worst_popov}),
    })
}

/// The KYP lemma's sufficiency on the dynamics: with $\Phi = I$ the exact checker must find
/// $J_k \succeq 0$ for the certificate's storage.
fn kyp_sufficiency_exact(ctx: &Context) -> Result<Outcome, PaperChecksError> {
    let mut runner = seeded_runner(ctx.seed ^ 0x5eed);
    let mut worst = f64::INFINITY;
    let n_cases = ctx.cases.min(40);
    for k in 0..n_cases {
        let (n, nu, ny) = (1 + k % 4, 1 + k % 2, 1 + (k / 2) % 2);
        let inst = generators::dissipative_instance(n, nu, ny)
            .new_tree(&mut runner)
            .map_err(|e| fail("kyp-sufficiency-exact", e))?
            .current();
        let times: Vec<f64> = (0..=6).map(|j| 0.4 * j as f64).collect();
        let pu = SampledSchedule::constant(times.clone(), DMatrix::identity(nu, nu))
            .map_err(|e| fail("kyp-sufficiency-exact", e))?;
        let py = SampledSchedule::constant(times.clone(), DMatrix::identity(ny, ny))
            .map_err(|e| fail("kyp-sufficiency-exact", e))?;
        let plant = ScheduledLti::new(
            vec![LtiSubsystem {
                system: inst.system.clone(),
                storage: inst.certificate.p.clone(),
            }],
            vec![pu],
            vec![py],
        )
        .map_err(|e| fail("kyp-sufficiency-exact", e))?;
        let rep = check(&plant, &inst.supply, &[1.0], &CheckerSettings::default())
            .map_err(|e| fail("kyp-sufficiency-exact", e))?;
        if !rep.holds {
            return Ok(Outcome {
                found: Status::Refuted,
                summary: format!(
                    "case {k}: J_k not PSD (λ_min/scale = {:e})",
                    rep.min_relative
                ),
                data: json!({"case": k}),
            });
        }
        worst = worst.min(rep.min_relative);
    }
    Ok(Outcome { found: Status::Confirmed, summary: format!("{n_cases} certified LTI systems: every J_k ⪰ 0 by the exact checker (smallest λ_min/scale = {worst:.2e})"), data: json!({"cases": n_cases, "worst": worst}) })
}

fn exact_random(name: &str, ctx: &Context, which: u8) -> Result<Outcome, PaperChecksError> {
    let st = TheoremSettings::default();
    let n_cases = ctx.cases.min(60);
    let (mut worst, mut worst_mc) = (f64::INFINITY, f64::INFINITY);
    for k in 0..n_cases {
        let seed = ctx
            .seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(k as u64 * 1442695040888963407 + which as u64);
        let (n, nu, ny, kk) = (1 + k % 3, 1 + k % 3, 1 + (k / 3) % 3, 1 + k % 4);
        let (inst, concl, w) = match exact_claim(name, which, k, seed, (n, nu, ny, kk), &st)? {
            Ok(claim) => claim,
            Err(refuted) => return Ok(refuted),
        };
        let rep = check(&inst.plant, &concl, &w, &CheckerSettings::default())
            .map_err(|e| fail(name, e))?;
        if !rep.holds {
            return Ok(Outcome {
                found: Status::Refuted,
                summary: format!(
                    "case {k} (seed {seed}): J_k has λ_min/scale = {:e} < 0",
                    rep.min_relative
                ),
                data: json!({"seed": seed}),
            });
        }
        worst = worst.min(rep.min_relative);
        let mc = monte_carlo(
            &inst.plant,
            &concl,
            &w,
            8,
            seed,
            &CheckerSettings::default(),
        )
        .map_err(|e| fail(name, e))?;
        worst_mc = worst_mc.min(mc.min_relative);
    }
    let ok = worst_mc >= -PAPER_CHECK_MONTE_CARLO_RTOL;
    Ok(Outcome {
        found: if ok { Status::Confirmed } else { Status::Refuted },
        summary: format!("{n_cases} random instances: conclusion holds by the exact checker (smallest λ_min(J_k)/scale = {worst:.2e}); Monte Carlo (8 trials each) smallest J/scale = {worst_mc:.2e}"),
        data: json!({"cases": n_cases, "worst_exact": worst, "worst_monte_carlo": worst_mc}),
    })
}

/// The instance of case `k` (dimensions `(n, nu, ny, kk)`) with the conclusion and storage
/// weights of Lemma 1 (`which = 0`), Theorem 1 (1) or Theorem 2 (2); `Err` carries the
/// refutation when the hypotheses fail on an instance valid by construction.
fn exact_claim(
    name: &str,
    which: u8,
    k: usize,
    seed: u64,
    (n, nu, ny, kk): (usize, usize, usize, usize),
    st: &TheoremSettings,
) -> Result<Result<(instances::Instance, SupplyRate, Vec<f64>), Outcome>, PaperChecksError> {
    Ok(Ok(match which {
        0 => {
            let inst = instances::theorem1_instance(seed, 1, nu, ny, kk);
            let l = lemma1(&inst.subs[0], 0, st).map_err(|e| fail(name, e))?;
            if !l.applies {
                return Ok(Err(Outcome {
                    found: Status::Refuted,
                    summary: format!(
                        "case {k}: hypotheses failed on a valid instance: {:?}",
                        l.failed
                    ),
                    data: json!({}),
                }));
            }
            (
                inst,
                l.conclusion.expect("applies"),
                l.storage_weights.expect("applies"),
            )
        }
        1 => {
            let inst = instances::theorem1_instance(seed, n, nu, ny, kk);
            let t = theorem1(&inst.subs, NuReading::InducedLowerBound, st)
                .map_err(|e| fail(name, e))?;
            if !t.applies {
                return Ok(Err(Outcome {
                    found: Status::Refuted,
                    summary: format!(
                        "case {k}: hypotheses failed on a valid instance: {:?}",
                        t.failed
                    ),
                    data: json!({}),
                }));
            }
            (
                inst,
                t.conclusion.expect("applies"),
                t.storage_weights.expect("applies"),
            )
        }
        _ => {
            let inst = instances::theorem2_instance(seed, n, nu, ny, kk, true, true);
            let t = theorem2(&inst.subs, st).map_err(|e| fail(name, e))?;
            if !t.applies {
                return Ok(Err(Outcome {
                    found: Status::Refuted,
                    summary: format!(
                        "case {k}: hypotheses failed on a valid instance: {:?}",
                        t.failed
                    ),
                    data: json!({}),
                }));
            }
            (
                inst,
                t.conclusion.expect("applies"),
                t.storage_weights.expect("applies"),
            )
        }
    }))
}

fn lemma1_exact_random(ctx: &Context) -> Result<Outcome, PaperChecksError> {
    exact_random("lemma1-exact-random", ctx, 0)
}
fn theorem1_exact_random(ctx: &Context) -> Result<Outcome, PaperChecksError> {
    exact_random("theorem1-exact-random", ctx, 1)
}
fn theorem2_exact_random(ctx: &Context) -> Result<Outcome, PaperChecksError> {
    exact_random("theorem2-exact-random", ctx, 2)
}

/// Theorem 2's formula applied without pseudo-commutation, and without a common $S$: the exact
/// checker finds a violation (so the hypotheses are needed, and the checker can see it).
fn theorem2_hypotheses_matter(ctx: &Context) -> Result<Outcome, PaperChecksError> {
    let st = TheoremSettings::default();
    let mut found = Vec::new();
    for (label, common, commuting) in [
        ("schedules do not pseudo-commute", true, false),
        ("S_i not common", false, true),
    ] {
        let mut hit = None;
        for k in 0..200u64 {
            let seed = ctx.seed.wrapping_add(k * 7919);
            let (n, nu, ny) = (
                2 + (k % 2) as usize,
                1 + (k % 3) as usize,
                1 + ((k / 3) % 3) as usize,
            );
            let inst = instances::theorem2_instance(seed, n, nu, ny, 3, common, commuting);
            let t = theorem2(&inst.subs, &st).map_err(|e| fail("theorem2-hypotheses-matter", e))?;
            if t.applies {
                continue;
            }
            let claim = crate::SupplyRate::new(
                DMatrix::identity(ny, ny) * -t.lemma2.epsilon,
                t.s.clone(),
                t.lemma3.r.clone(),
            )
            .map_err(|e| fail("theorem2-hypotheses-matter", e))?;
            let rep = check(
                &inst.plant,
                &claim,
                &vec![1.0; n],
                &CheckerSettings::default(),
            )
            .map_err(|e| fail("theorem2-hypotheses-matter", e))?;
            if let Some(w) = rep.witness.filter(|w| w.confirmed) {
                hit = Some(
                    json!({"seed": seed, "N": n, "n_u": nu, "n_y": ny, "horizon": w.horizon, "J": w.exact_value, "replay": w.replay_value}),
                );
                break;
            }
        }
        match hit {
            Some(h) => found.push((label, h)),
            None => {
                return Ok(Outcome {
                    found: Status::Refuted,
                    summary: format!("no counterexample found with {label} in 200 seeds"),
                    data: json!({}),
                })
            }
        }
    }
    Ok(Outcome {
        found: Status::Confirmed,
        summary: format!(
            "counterexamples replayed by plain simulation: {}",
            found
                .iter()
                .map(|(l, h)| format!(
                    "{l}: seed {} J = {:.3e}",
                    h["seed"],
                    h["J"].as_f64().unwrap_or(f64::NAN)
                ))
                .collect::<Vec<_>>()
                .join("; ")
        ),
        data: json!(found
            .iter()
            .map(|(l, h)| json!({"hypothesis_dropped": l, "witness": h}))
            .collect::<Vec<_>>()),
    })
}

/// Section V (OSP, Theorem 1 route): "R = 0 iff σ̄²_y,i/√ε_i = k for all i".
fn osp_theorem1_r_zero_iff(_: &Context) -> Result<Outcome, PaperChecksError> {
    let r = osp_theorem1_r(&[1.0, 4.0], &[1.0, 2.0]);
    let found = if r > PAPER_CHECK_OSP_R_ATOL {
        Status::Refuted
    } else {
        Status::Confirmed
    };
    Ok(Outcome {
        found,
        summary: format!("ε = (1, 4), σ̄²_y = (1, 2): σ̄²/√ε = (1, 1) is constant, yet R = {r} ≠ 0. R = 0 needs all ε_i equal as well (the second inequality of the AM-QM chain is tight only then)"),
        data: json!({"epsilons": [1.0, 4.0], "sigma_bar_y_sq": [1.0, 2.0], "R": r}),
    })
}

fn osp_theorem1_r_nonnegative(ctx: &Context) -> Result<Outcome, PaperChecksError> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(ctx.seed);
    let mut worst = f64::INFINITY;
    for _ in 0..ctx.cases * 10 {
        let n = rng.gen_range(1..=6);
        let eps: Vec<f64> = (0..n).map(|_| rng.gen_range(0.05..5.0)).collect();
        let sig: Vec<f64> = (0..n).map(|_| rng.gen_range(0.05..3.0)).collect();
        let r = osp_theorem1_r(&eps, &sig);
        let scale: f64 = sig.iter().zip(&eps).map(|(s, e)| s * s / e).sum::<f64>() * n as f64;
        worst = worst.min(r / scale);
    }
    Ok(Outcome {
        found: if worst >= -PAPER_CHECK_NONNEGATIVE_RTOL {
            Status::Confirmed
        } else {
            Status::Refuted
        },
        summary: format!(
            "{} random (ε_i, σ̄_y,i): smallest R/scale = {worst:.2e}",
            ctx.cases * 10
        ),
        data: json!({"worst_relative": worst}),
    })
}

/// After `eqn:QSR_delta_i`: "If S_i is full rank and n_u ≤ n_y, … σ̄_u,i > 0".
fn sigma_u_positive_full_rank(_: &Context) -> Result<Outcome, PaperChecksError> {
    let s = DMatrix::from_column_slice(2, 1, &[1.0, 0.0]);
    let f = svd_factors(&s).map_err(|e| fail("sigma-u-positive-full-rank", e))?;
    let mut b = FreeBlocks::zeros(1, 2, 1);
    b.w22[(0, 0)] = 1.0;
    let (pu, py) =
        construct(&s, &b, Some(&f)).map_err(|e| fail("sigma-u-positive-full-rank", e))?;
    let pc = pseudo_commutes(&pu, &py, &s).map_err(|e| fail("sigma-u-positive-full-rank", e))?;
    let refuted = pc.holds && crate::linalg::max_abs(&pu) == 0.0 && crate::linalg::norm2(&py) > 0.5;
    Ok(Outcome {
        found: if refuted { Status::Refuted } else { Status::Confirmed },
        summary: format!("S = [1; 0] (full rank, n_u = 1 < n_y = 2): Φ_u = 0 and Φ_y = diag(0, 1) pseudo-commute (residual {:.1e}), so σ̄_u = 0 while σ̄_y = 1. True for n_u = n_y only", pc.residual),
        data: json!({"S": [[1.0], [0.0]], "phi_u": [[0.0]], "phi_y": [[0.0, 0.0], [0.0, 1.0]]}),
    })
}

/// Corollary 1, case 2.1 on $t \in \mathbb{R}_{\ge0}$.
fn corollary1_case_2_1(_: &Context) -> Result<Outcome, PaperChecksError> {
    let b = BoundSettings {
        cells_per_piece: 256,
    };
    let mut vals = Vec::new();
    for &t1 in &[1.0, 5.0, 20.0, 40.0] {
        let sch = Schedule::closure(1, 0.0, t1, 1.0, |t| DMatrix::identity(1, 1) * (-t).exp())
            .map_err(|e| fail("corollary1-case-2-1-infinite-horizon", e))?;
        vals.push((
            t1,
            nu_bar_sum(&[&sch], &b)
                .map_err(|e| fail("corollary1-case-2-1-infinite-horizon", e))?
                .value,
        ));
    }
    let decreasing = vals.windows(2).all(|w| w[1].1 <= w[0].1)
        && vals.last().map(|v| v.1).unwrap_or(1.0) < PAPER_CHECK_VANISHING_ATOL;
    Ok(Outcome {
        found: if decreasing { Status::Refuted } else { Status::Confirmed },
        summary: format!("Φ_u(t) = e^(−t)·I is strongly active at every t, but the certified lower bounds of ν̄_u on [0, T] are {} (the true value is e^(−2T)): inf over t ≥ 0 is 0, so δ = 0, not δ < 0. The case holds on a compact horizon or on samples", vals.iter().map(|(t, v)| format!("{v:.2e} (T = {t})")).collect::<Vec<_>>().join(", ")),
        data: json!(vals),
    })
}

fn isp_ryan_vs_base_case(ctx: &Context) -> Result<Outcome, PaperChecksError> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(ctx.seed ^ 0x15b);
    let (mut base_wins, mut ryan_wins, mut ties) = (0, 0, 0);
    let total = ctx.cases * 20;
    for _ in 0..total {
        let n = rng.gen_range(2..=4);
        let k = rng.gen_range(1..=6);
        let d: Vec<f64> = (0..n).map(|_| rng.gen_range(0.1..5.0)).collect();
        let s: Vec<Vec<f64>> = (0..n)
            .map(|_| {
                (0..k)
                    .map(|_| {
                        if rng.gen_bool(0.3) {
                            0.0
                        } else {
                            rng.gen_range(0.0..1.0)
                        }
                    })
                    .collect()
            })
            .collect();
        let (a, b) = (
            isp_delta_base_case(&d, &s).map_err(|e| fail("isp", e))?,
            ryan_isp_delta(&d, &s).map_err(|e| fail("isp", e))?,
        );
        if (a - b).abs()
            <= PAPER_CHECK_TIE_RTOL * a.abs().max(b.abs()).max(PAPER_CHECK_DENOMINATOR_FLOOR)
        {
            ties += 1;
        } else if a > b {
            base_wins += 1;
        } else {
            ryan_wins += 1;
        }
    }
    let neither = base_wins > 0 && ryan_wins > 0;
    Ok(Outcome {
        found: if neither { Status::Confirmed } else { Status::Refuted },
        summary: format!("{total} random base-case instances: eq. QSR_delta_ISP_base_case larger (less conservative) in {base_wins}, eq. ryans_delta_ISP larger in {ryan_wins}, ties {ties}: neither dominates, as the paper says"),
        data: json!({"base_case_tighter": base_wins, "ryan_tighter": ryan_wins, "ties": ties}),
    })
}

fn l2_gamma_vs_forbes_damaren(ctx: &Context) -> Result<Outcome, PaperChecksError> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(ctx.seed ^ 0x12);
    let (mut ours, mut fd, mut ties) = (0, 0, 0);
    let total = ctx.cases * 20;
    for _ in 0..total {
        let n = rng.gen_range(2..=4);
        let k = rng.gen_range(1..=6);
        let g: Vec<f64> = (0..n).map(|_| rng.gen_range(0.1..5.0)).collect();
        let s: Vec<Vec<f64>> = (0..n)
            .map(|_| (0..k).map(|_| rng.gen_range(0.0..1.0)).collect())
            .collect();
        let (a, b) = (
            l2_gamma_base_case(&g, &s).map_err(|e| fail("l2", e))?,
            forbes_damaren_gamma(&g, &s).map_err(|e| fail("l2", e))?,
        );
        if (a - b).abs() <= PAPER_CHECK_TIE_RTOL * a.max(b) {
            ties += 1;
        } else if a < b {
            ours += 1;
        } else {
            fd += 1;
        }
    }
    Ok(Outcome {
        found: if ours > 0 && fd > 0 { Status::Confirmed } else { Status::Refuted },
        summary: format!("{total} random base-case instances: γ of eqn:QSR_finite_L2_scalar_scheduling_gamma smaller in {ours}, [Forbes–Damaren, Thm 5.2] γ smaller in {fd}, ties {ties}: neither dominates, as the paper says (\"unclear\")"),
        data: json!({"theorem_tighter": ours, "forbes_damaren_tighter": fd, "ties": ties}),
    })
}

fn l2_forbes_damaren_vs_theorem1(ctx: &Context) -> Result<Outcome, PaperChecksError> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(ctx.seed ^ 0xfd);
    let mut worst = f64::INFINITY;
    let total = ctx.cases * 20;
    for _ in 0..total {
        let n = rng.gen_range(1..=5);
        let k = rng.gen_range(1..=6);
        let g: Vec<f64> = (0..n).map(|_| rng.gen_range(0.1..5.0)).collect();
        let s: Vec<Vec<f64>> = (0..n)
            .map(|_| (0..k).map(|_| rng.gen_range(-1.0..1.0)).collect())
            .collect();
        let fdg = forbes_damaren_gamma(&g, &s).map_err(|e| fail("l2", e))?;
        let r1 = l2_theorem1_r_base_case(&g, &s).map_err(|e| fail("l2", e))?;
        worst = worst.min((r1 - fdg * fdg) / r1.max(PAPER_CHECK_DENOMINATOR_FLOOR));
    }
    Ok(Outcome {
        found: if worst >= -PAPER_CHECK_TIE_RTOL { Status::Confirmed } else { Status::Refuted },
        summary: format!("{total} random instances: Theorem 1's R = NΣγ_i²‖s_i‖⁴ ≥ (Σγ_i‖s_i‖²)² = γ_FD² always (smallest relative gap {worst:.2e})"),
        data: json!({"worst_relative_gap": worst}),
    })
}

/// Section VI: seven hyper-parameters per subcontroller (n_u = 3, n_y = 2, ϱ = 2).
fn free_entry_count_robot(_: &Context) -> Result<Outcome, PaperChecksError> {
    let s = DMatrix::from_row_slice(2, 3, &[0.0, 0.5, 0.0, 0.0, 0.0, 0.5]);
    let dim = crate::scheduling::solution_space_dimension(&s)
        .map_err(|e| fail("free-entry-count-robot", e))?;
    let formula = crate::scheduling::free_entry_count(3, 2, 2);
    Ok(Outcome {
        found: if dim == 7 && formula == 7 { Status::Confirmed } else { Status::Refuted },
        summary: format!("S_c = ½[0 I]: dimension of the solution space of Φ_yᵀS = SΦ_u is {dim}; n_u² + n_y² + ϱ² − ϱ(n_u + n_y) = {formula}; the paper says seven"),
        data: json!({"dimension": dim, "formula": formula}),
    })
}

//! The campaign: determinism across thread counts, every ratio on the correct side of 1, the
//! head-to-head bookkeeping, the implied-gain formula, and the CLI contract.

use std::process::Command;

use proptest::prelude::*;
use qsr_sched::campaign::{implied_gain, run_campaign, Side, BACKOFF_RTOL, SLOWEST_KEPT};
use serde_json::Value;

fn without_time(mut v: Value) -> Value {
    // Timing varies from run to run; everything else is a function of the seed.
    v.as_object_mut().unwrap().remove("wall_time_s");
    v.as_object_mut().unwrap().remove("slowest_cases");
    v
}

#[test]
fn same_seed_same_json_with_one_and_two_threads() {
    let one = run_campaign(48, 7, Some(1), None).unwrap();
    let two = run_campaign(48, 7, Some(2), None).unwrap();
    assert_eq!(one.threads, 1);
    assert_eq!(two.threads, 2);
    assert_eq!(without_time(one.to_json()), without_time(two.to_json()));
    // Another seed gives another campaign.
    let other = run_campaign(48, 8, Some(2), None).unwrap();
    assert_ne!(without_time(other.to_json()), without_time(two.to_json()));
}

/// The slowest cases are the `SLOWEST_KEPT` largest case times, slowest first: distinct cases
/// of the campaign, none longer than the campaign itself, and (on one thread, where the cases
/// run one after another) together no longer than it.
#[test]
fn slowest_cases_are_the_longest_distinct_cases() {
    let rep = run_campaign(12, 7, Some(1), None).unwrap();
    assert_eq!(rep.slowest_cases.len(), SLOWEST_KEPT);
    let mut seen = std::collections::BTreeSet::new();
    for w in rep.slowest_cases.windows(2) {
        assert!(w[0].seconds >= w[1].seconds, "{:?}", rep.slowest_cases);
    }
    for c in &rep.slowest_cases {
        assert!(
            c.case < 12 && seen.insert(c.case),
            "{:?}",
            rep.slowest_cases
        );
        assert!(c.seconds >= 0.0 && c.seconds <= rep.wall_time_s);
    }
    let total: f64 = rep.slowest_cases.iter().map(|c| c.seconds).sum();
    assert!(total <= rep.wall_time_s, "{total} > {}", rep.wall_time_s);
    let json = rep.to_json();
    let listed = json["slowest_cases"].as_array().unwrap();
    assert_eq!(listed.len(), SLOWEST_KEPT);
    assert_eq!(listed[0]["case"], rep.slowest_cases[0].case);
    assert!(rep
        .table()
        .contains(&format!("case {} ", rep.slowest_cases[0].case)));
    // Fewer cases than kept: all of them.
    let small = run_campaign(3, 7, Some(1), None).unwrap();
    assert_eq!(small.slowest_cases.len(), 3);
}

#[test]
fn every_ratio_on_the_correct_side_of_one() {
    let rep = run_campaign(160, 3, None, None).unwrap();
    // A finding is a certified bound claiming more than the truth (or a claim the exact checker
    // rejects): report every one in the failure message.
    assert!(rep.findings.is_empty(), "findings: {:#?}", rep.findings);
    let mut seen = 0;
    for m in &rep.metrics {
        assert_eq!(
            m.wrong_side, 0,
            "{}: {} ratios on the wrong side of 1; quantiles {:?}",
            m.name, m.wrong_side, m.quantiles
        );
        if m.count == 0 {
            continue;
        }
        seen += 1;
        match m.side {
            Side::AtMostOne => assert!(
                m.quantiles[6] <= 1.0 + BACKOFF_RTOL,
                "{}: max {}",
                m.name,
                m.quantiles[6]
            ),
            Side::AtLeastOne => assert!(
                m.quantiles[0] >= 1.0 - BACKOFF_RTOL,
                "{}: min {}",
                m.name,
                m.quantiles[0]
            ),
        }
        assert!(
            m.quantiles.windows(2).all(|w| w[0] <= w[1]),
            "{}: quantiles not sorted",
            m.name
        );
    }
    // ε, δ and γ of every family, frozen and time-varying, are all exercised.
    for name in [
        "frozen/general/eps_theorem2",
        "frozen/general/delta_lemma3",
        "frozen/general/gamma_theorem1",
        "frozen/osp/eps_osp_theorem2",
        "frozen/isp/delta_isp_theorem2",
        "frozen/l2/gamma_l2_theorem2",
        "time_varying/general/eps_theorem2",
        "time_varying/l2/gamma_l2_theorem2",
    ] {
        assert!(
            rep.metrics.iter().any(|m| m.name == name && m.count > 0),
            "no ratios for {name}"
        );
    }
    assert!(seen >= 10);
    assert_eq!(rep.corollary1_inconsistent, 0);
}

#[test]
fn head_to_head_counts_add_up() {
    let rep = run_campaign(120, 11, None, None).unwrap();
    for h in &rep.head_to_head {
        assert_eq!(
            h.first_tighter + h.second_tighter + h.ties,
            h.comparable,
            "{}",
            h.name
        );
    }
    let get = |n: &str| rep.head_to_head.iter().find(|h| h.name == n).unwrap();
    // Theorems 1 and 2 both apply on every evaluated case of the families with Q_i ≺ 0 and a
    // common S, except where an output schedule is identically zero (Lemma 1's hypothesis).
    let t12 = get("theorem1_vs_theorem2_gamma");
    assert!(t12.comparable > 0 && t12.comparable <= rep.theorem1_theorem2_candidates);
    // The literature bounds are comparable on exactly the evaluated base cases of their family.
    assert_eq!(
        get("ryan_vs_base_case_isp_delta").comparable,
        rep.base_cases_evaluated.get("isp").copied().unwrap_or(0)
    );
    assert_eq!(
        get("theorem2_vs_forbes_damaren_gamma").comparable,
        rep.base_cases_evaluated.get("l2").copied().unwrap_or(0)
    );
}

#[test]
fn zero_cases_and_zero_threads_are_errors() {
    assert!(run_campaign(0, 1, None, None).is_err());
    assert!(run_campaign(1, 1, Some(0), None).is_err());
}

#[test]
fn implied_gain_special_values() {
    // OSP (−ε, ½, 0): γ = 1/ε (Section V); finite gain (−1/σ², 0, γ²): γ = σγ.
    assert!((implied_gain(0.25, 0.5, 0.0).unwrap() - 4.0).abs() < 1e-12);
    assert!((implied_gain(0.5, 0.0, 2.0).unwrap() - 2.0).abs() < 1e-12);
    assert!(implied_gain(0.0, 1.0, 1.0).is_none());
}

proptest! {
    #![proptest_config(qsr_sched::generators::proptest_config(64, "proptest-regressions/campaign.txt"))]

    /// $-a|y|^2 + 2\sigma|y||u| + b|u|^2 \le k(\gamma^2|u|^2 - |y|^2)$ at $k = (a\gamma^2 + b)/(2\gamma^2)$.
    #[test]
    fn implied_gain_is_a_valid_gain(a in 0.05..5.0f64, sigma in 0.0..3.0f64, b in -1.0..5.0f64, y in -3.0..3.0f64, u in -3.0..3.0f64) {
        prop_assume!(sigma * sigma + a * b > 0.0);
        let g = implied_gain(a, sigma, b).unwrap();
        let k = (a * g * g + b) / (2.0 * g * g);
        prop_assert!(k > 0.0 && k < a + 1e-12);
        let w = -a * y * y + 2.0 * sigma * y.abs() * u.abs() + b * u * u;
        prop_assert!(w <= k * (g * g * u * u - y * y) + 1e-9 * (1.0 + y * y + u * u));
    }
}

fn cli(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_qsr-sched"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn cli_zero_and_malformed_cases_exit_2() {
    let (code, _, err) = cli(&["campaign", "--cases", "0"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--cases"), "{err}");
    for bad in [
        &["campaign", "--cases", "abc"][..],
        &["campaign"],
        &["campaign", "--cases", "-3"],
        &["campaign", "--cases", "5", "--seed", "x"],
    ] {
        let (code, _, err) = cli(bad);
        assert_eq!(code, 2, "{bad:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn cli_json_has_the_fields() {
    let (code, out, err) = cli(&["campaign", "--cases", "12", "--seed", "5", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    for f in [
        "cases",
        "seed",
        "wall_time_s",
        "metrics",
        "head_to_head",
        "findings",
        "checks",
        "quantile_levels",
        "families",
    ] {
        assert!(v.get(f).is_some(), "missing {f}");
    }
    assert_eq!(v["cases"], 12);
    assert_eq!(v["seed"], 5);
    assert_eq!(v["quantile_levels"].as_array().unwrap().len(), 7);
    let (_, m) = v["metrics"]
        .as_object()
        .unwrap()
        .iter()
        .next()
        .expect("some metric");
    for f in ["quantiles", "mean", "count", "expected_side", "wrong_side"] {
        assert!(m.get(f).is_some(), "metric misses {f}");
    }
    for (_, h) in v["head_to_head"].as_object().unwrap() {
        assert_eq!(
            h["first_tighter"].as_u64().unwrap()
                + h["second_tighter"].as_u64().unwrap()
                + h["ties"].as_u64().unwrap(),
            h["comparable"].as_u64().unwrap()
        );
    }
    // Human table.
    let (code, out, _) = cli(&["campaign", "--cases", "4"]);
    assert_eq!(code, 0);
    assert!(out.contains("head to head"));
}

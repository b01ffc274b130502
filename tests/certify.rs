//! The library's `certify`: the same numbers as `qsr-sched certify` on the example files, the
//! README's example, typed errors, and designs that cannot be built invalid.

use std::process::Command;

use nalgebra::DMatrix;
use qsr_sched::certify::{CertifyError, DesignSubsystem, Structure};
use qsr_sched::scheduling::schedule::LipschitzSchedule;
use qsr_sched::scheduling::{PolySchedule, SampledSchedule, Schedule, ScheduleError};
use qsr_sched::theorems::Hypothesis;
use qsr_sched::{certify, CertifySettings, Design, StateSpace, SupplyRate};
use serde_json::Value;

fn m(x: f64) -> DMatrix<f64> {
    DMatrix::from_element(1, 1, x)
}

fn lag(a: f64, b: f64, c: f64) -> StateSpace {
    StateSpace::new(m(a), m(b), m(c), m(0.0)).unwrap()
}

fn sampled(v: [f64; 3]) -> SampledSchedule {
    SampledSchedule::scalar(vec![0.0, 1.0, 2.0, 3.0], &v, 1).unwrap()
}

/// `examples/two_lags_scheduled.json` written in Rust.
fn two_lags_scheduled() -> Design {
    let osp = SupplyRate::osp(1, 1.0).unwrap();
    let (up, down) = (sampled([1.0, 0.5, 0.0]), sampled([0.0, 0.5, 1.0]));
    Design::new(vec![
        DesignSubsystem::new(lag(-1.0, 1.0, 1.0), osp.clone(), up.clone(), up),
        DesignSubsystem::new(lag(-2.0, 2.0, 1.0), osp, down.clone(), down),
    ])
}

/// `examples/two_lags_polynomial.json` written in Rust: OSP supplies found by the library.
fn two_lags_polynomial() -> Design {
    let ramp = |c0: f64, c1: f64| PolySchedule::scalar(vec![0.0, 2.0], &[vec![c0, c1]], 1).unwrap();
    Design::new(vec![
        DesignSubsystem::new(
            lag(-1.0, 1.0, 1.0),
            Structure::Osp,
            ramp(1.0, -0.5),
            ramp(1.0, -0.5),
        ),
        DesignSubsystem::new(
            lag(-3.0, 1.0, 2.0),
            Structure::Osp,
            ramp(0.0, 0.5),
            ramp(0.0, 0.5),
        ),
    ])
}

fn cli_json(args: &[&str]) -> Value {
    let out = Command::new(env!("CARGO_BIN_EXE_qsr-sched"))
        .args(args)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn example(name: &str) -> String {
    format!("{}/examples/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// The library report on the design written in Rust and `qsr-sched certify --check --json` on
/// the example file are the same JSON, number for number.
#[test]
fn library_and_cli_agree_on_the_sampled_example() {
    let settings = CertifySettings::default().with_check(true);
    let report = certify(&two_lags_scheduled(), &settings).unwrap();
    let lib = serde_json::to_value(&report).unwrap();
    let file = example("two_lags_scheduled.json");
    assert_eq!(lib, cli_json(&["certify", &file, "--check", "--json"]));
    assert!(report.theorem2.applies && report.theorem2.failed.is_empty());
    assert_eq!(report.theorem2.epsilon.to_bits(), 1.0f64.to_bits());
    assert!(report.check.theorem2.as_ref().is_some_and(|c| c.holds));
}

/// The same for the polynomial example, whose supplies the library finds from the systems; each
/// found supply is reported as it was certified.
#[test]
fn library_and_cli_agree_on_the_polynomial_example() {
    let report = certify(&two_lags_polynomial(), &CertifySettings::default()).unwrap();
    let lib = serde_json::to_value(&report).unwrap();
    assert_eq!(
        lib,
        cli_json(&["certify", &example("two_lags_polynomial.json"), "--json"])
    );
    assert_eq!(report.found_supplies.len(), 2);
    assert_eq!(report.found_supplies[1].structure, Structure::Osp);
    // Each found supply is the certified one, exactly: `verify` proves it for its system, and
    // its Q = −εI carries the reported index ε itself.
    let design = two_lags_polynomial();
    for f in &report.found_supplies {
        let sys = design.subsystems[f.subsystem].system.as_ref().unwrap();
        let v = qsr_sched::verify(sys, &f.supply, &Default::default()).unwrap();
        assert!(matches!(v, qsr_sched::Verdict::Dissipative(_)), "{v:?}");
        assert_eq!(f.supply.q()[(0, 0)].to_bits(), (-f.value).to_bits());
    }
}

/// The README's "Using the library" section shows `examples/certify_two_lags.rs` verbatim
/// (which `cargo build --examples` compiles and the crate doc runs as a doctest).
#[test]
fn readme_shows_the_compiled_example() {
    let readme =
        std::fs::read_to_string(format!("{}/README.md", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let code = std::fs::read_to_string(example("certify_two_lags.rs")).unwrap();
    let section = readme
        .split("## Using the library")
        .nth(1)
        .expect("the section");
    assert!(
        section.contains(&format!("```rust\n{code}```")),
        "README differs from the example"
    );
}

/// A schedule that does not pseudo-commute with $S$ makes Theorem 2 fail with the typed
/// hypothesis, its subsystem and its measured residual.
#[test]
fn failed_hypotheses_are_typed() {
    let mut d = two_lags_scheduled();
    d.subsystems[0].phi_u = sampled([1.0, 0.2, 0.0]).into();
    let r = certify(&d, &CertifySettings::default()).unwrap();
    assert!(!r.theorem2.applies && r.theorem2.conclusion.is_none());
    assert!(r.theorem2.failed.iter().any(|h| matches!(
        h,
        Hypothesis::PseudoCommute { subsystem: 0, residual, tolerance, .. } if residual > tolerance
    )));
}

/// Errors name the subsystem and what is missing.
#[test]
fn errors_are_typed_and_name_the_subsystem() {
    let mut d = two_lags_polynomial();
    d.subsystems[1].system = None;
    let e = certify(&d, &CertifySettings::default()).unwrap_err();
    assert!(
        matches!(e, CertifyError::NoSystemForStructure { subsystem: 1 }),
        "{e}"
    );
    assert!(e.to_string().contains("subsystems[1].supply.structure"));
    let e = certify(
        &two_lags_polynomial(),
        &CertifySettings::default().with_check(true),
    );
    assert!(matches!(e, Err(CertifyError::CheckNeedsSampled)));
    let mut s = CertifySettings::default();
    s.theorems.commute_resolution = 0;
    let e = certify(&two_lags_scheduled(), &s).unwrap_err();
    assert!(e.to_string().contains("theorems.commute_resolution"), "{e}");
}

/// A closure schedule cannot be built with $t_1 < t_0$ or a negative Lipschitz constant (the
/// error names the field), and `Schedule::Closure` exposes its checked values only.
#[test]
fn closure_schedules_are_validated() {
    let f = |t: f64| DMatrix::from_element(1, 1, t);
    let e = Schedule::closure(1, 1.0, 0.0, 1.0, f).unwrap_err();
    assert!(
        matches!(
            e,
            ScheduleError::Grid {
                name: "[t0, t1]",
                ..
            }
        ),
        "{e}"
    );
    let e = Schedule::closure(1, 0.0, 1.0, -1.0, f).unwrap_err();
    assert!(
        matches!(
            e,
            ScheduleError::Parameter {
                name: "lipschitz",
                ..
            }
        ),
        "{e}"
    );
    let c = Schedule::closure(1, 0.0, 2.0, 1.0, f).unwrap();
    let Schedule::Closure(c) = &c else {
        panic!("a closure")
    };
    let c: &LipschitzSchedule = c;
    let (t0, t1) = c.horizon();
    assert_eq!(
        (c.n(), t0.to_bits(), t1.to_bits(), c.lipschitz().to_bits()),
        (1, 0.0f64.to_bits(), 2.0f64.to_bits(), 1.0f64.to_bits())
    );
}

/// Deserialized schedules are validated like constructed ones: decreasing times are refused
/// naming `times`.
#[test]
fn deserialized_schedules_are_validated() {
    let ok: SampledSchedule =
        serde_json::from_value(serde_json::json!({"times": [0.0, 1.0], "values": [m(1.0)]}))
            .unwrap();
    assert_eq!(ok.intervals(), 1);
    let bad = serde_json::from_value::<SampledSchedule>(
        serde_json::json!({"times": [1.0, 0.0], "values": [m(1.0)]}),
    );
    let e = bad.unwrap_err().to_string();
    assert!(
        e.contains("times") && e.contains("strictly increasing"),
        "{e}"
    );
}

//! Nothing a user feeds the command line can crash it, hang it or fool it (issue 10): strict
//! schemas, finite arithmetic, resource limits, odd files, closed pipes and full devices,
//! a robust Hurwitz test (the mutation fuzz is `tests/robustness_fuzz.rs`, atomic output
//! `tests/atomic_output.rs`).

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use nalgebra::DMatrix;
use qsr_sched::lti::StateSpace;
use serde_json::{json, Value};

#[path = "common/cli.rs"]
mod cli_common;
use cli_common::*;

// ---------------------------------------------------------------- strict schemas

#[test]
fn a_lower_case_d_is_rejected_naming_the_valid_field() {
    // 1/(s+1) − 2 is not passive; with "d" silently dropped it read as passive.
    let with_d = json!({"system": {"A": [[-1.0]], "B": [[1.0]], "C": [[1.0]], "d": [[-2.0]]}, "supply": passive_supply()});
    let (code, out, err) = run_json(&["verify"], &with_d);
    assert_eq!(code, 2, "{out}{err}");
    assert!(err.contains("system.d") && err.contains("\"D\""), "{err}");
    let with_cap = json!({"system": {"A": [[-1.0]], "B": [[1.0]], "C": [[1.0]], "D": [[-2.0]]}, "supply": passive_supply()});
    let (code, out, _) = run_json(&["verify", "--json"], &with_cap);
    assert_eq!(code, 0);
    assert_eq!(
        serde_json::from_str::<Value>(&out).unwrap()["verdict"],
        "not_dissipative"
    );
}

#[test]
fn unknown_fields_are_named_in_every_input_format() {
    let cases = [
        (
            vec!["verify"],
            json!({"system": lag(), "supply": passive_supply(), "suply": 1}),
            "suply",
            "supply",
        ),
        (
            vec!["verify"],
            json!({"system": lag(), "supply": {"Q": [[0.0]], "S": [[0.5]], "R": [[0.0]], "r": [[1.0]]}}),
            "supply.r",
            "\"R\"",
        ),
        (
            vec!["index", "--kind", "l2"],
            json!({"sytem": lag()}),
            "sytem",
            "\"system\"",
        ),
        (
            vec!["certify"],
            json!({"times": [0.0, 1.0], "subsystems": [{"supply": passive_supply(), "phi_U": [[[1.0]]], "phi_u": [[[1.0]]], "phi_y": [[[1.0]]]}]}),
            "subsystems[0].phi_U",
            "\"phi_u\"",
        ),
        (
            vec!["certify"],
            json!({"subsystems": [{"system": lag(), "supply": {"structure": "osp", "centre": 1.0}, "phi_u": {"breaks": [0.0, 1.0], "pieces": [[[[1.0]]]]}, "phi_y": {"breaks": [0.0, 1.0], "pieces": [[[[1.0]]]]}}]}),
            "supply.centre",
            "\"center\"",
        ),
        (
            vec!["certify"],
            json!({"subsystems": [{"supply": passive_supply(), "phi_u": {"breaks": [0.0, 1.0], "pieces": [[[[1.0]]]], "break": []}, "phi_y": [[[1.0]]]}]}),
            "phi_u.break",
            "\"breaks\"",
        ),
    ];
    for (args, input, field, hint) in cases {
        let (code, _, err) = run_json(&args, &input);
        assert_eq!(code, 2, "{args:?} {input}: {err}");
        assert!(err.contains(field) && err.contains(hint), "{args:?}: {err}");
    }
}

#[test]
fn the_registry_rejects_unknown_fields() {
    let dir = temp_dir("reg");
    let reg = dir.join("claims.toml");
    std::fs::write(
        &reg,
        "[[claim]]\nid = \"x\"\nsection = \"I\"\nlabel = \"l\"\nstatement = \"s\"\ncheck = \"none\"\nstatus = \"not_checkable\"\nevidence = \"e\"\nstatsu = \"confirmed\"\n",
    )
    .unwrap();
    let (code, _, err) = run_bin(&[
        "paper-checks",
        "--registry",
        reg.to_str().unwrap(),
        "--out",
        dir.join("out").to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("statsu") && err.contains("status"), "{err}");
    assert!(!dir.join("out").join("REPORT.md").exists());
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn messages_never_have_an_empty_field_name() {
    let (code, _, err) = run_json(&["verify"], &json!([1, 2]));
    assert_eq!(code, 2);
    assert!(err.contains("top level") && !err.contains(":  "), "{err}");
    let (code, _, err) = run_json(&["certify"], &json!("x"));
    assert_eq!(code, 2);
    assert!(err.contains("top level"), "{err}");
}

// ---------------------------------------------------------------- finite arithmetic

#[test]
fn extreme_entries_are_refused_up_front_naming_the_users_field() {
    let cases = [
        (
            json!({"system": {"A": [[1e308]], "B": [[1.0]], "C": [[1.0]]}, "supply": passive_supply()}),
            "system.A[0][0]",
        ),
        (
            json!({"system": lag(), "supply": {"Q": [[0.0]], "S": [[1e308]], "R": [[0.0]]}}),
            "supply.S[0][0]",
        ),
        (
            json!({"system": lag(), "supply": {"Q": [[-1e101]], "S": [[0.5]], "R": [[0.0]]}}),
            "supply.Q[0][0]",
        ),
    ];
    for (input, field) in cases {
        let (code, _, err) = run_json(&["verify"], &input);
        assert_eq!(code, 2, "{input}: {err}");
        assert!(err.contains(field) && err.contains("limit"), "{err}");
        assert!(
            !err.contains("omega") && !err.contains("P:"),
            "internal name in {err}"
        );
    }
}

/// The robot controller with one schedule coefficient set to ±1e308 made nalgebra's SVD panic
/// ("Singular value was NaN") or loop forever.
#[test]
fn huge_schedule_coefficients_neither_panic_nor_hang() {
    for x in [1e308, -1e308, 1e150] {
        let mut v = example("robot_controller.json");
        v["subsystems"][0]["phi_u"]["pieces"][0][0][0][0] = json!(x);
        let (code, out, err) = run_json(&["certify"], &v);
        assert_eq!(code, 2, "{x}: {out}{err}");
        assert!(
            err.contains("subsystems[0].phi_u.pieces[0][0][0][0]") && err.contains("limit"),
            "{err}"
        );
    }
}

#[test]
fn certify_check_with_huge_times_never_reads_as_holds() {
    let mut v = example("two_lags_scheduled.json");
    let k = v["times"].as_array().unwrap().len();
    v["times"] = json!((0..k).map(|i| 1e300 * (1.0 + i as f64)).collect::<Vec<_>>());
    let (code, out, err) = run_json(&["certify", "--check"], &v);
    assert_ne!(code, 0, "{out}");
    assert!(
        !out.contains("holds = true") && !out.contains("NaN"),
        "{out}"
    );
    assert!(err.contains("times[0]") && err.contains("limit"), "{err}");
}

#[test]
fn verdicts_with_nan_are_internal_errors_not_answers() {
    // The guard of the printed output (the last line of defence): a dissipative verdict with a
    // NaN, or holds = true with lambda_min null, is refused.
    for (text, bad) in [
        ("dissipative: storage V(x) = xᵀPx with λ_min(P) = NaN", true),
        (
            r#"{"verdict":"dissipative","p_min_eig":null,"lmi_max_eig":-1.0}"#,
            true,
        ),
        (
            r#"{"check":{"theorem1":{"holds":true,"lambda_min":null}}}"#,
            true,
        ),
        (
            r#"{"verdict":"dissipative","p_min_eig":0.5,"lmi_max_eig":-1.0}"#,
            false,
        ),
        (
            "not dissipative: the Popov matrix at ω = 1 has the eigenvalue -1e0 < 0",
            false,
        ),
    ] {
        assert_eq!(qsr_sched::cli::refuses_nan_verdict(text), bad, "{text}");
    }
}

// ---------------------------------------------------------------- stability

fn sys(a: DMatrix<f64>) -> StateSpace {
    let n = a.nrows();
    StateSpace::new(
        a,
        DMatrix::from_element(n, 1, 1.0),
        DMatrix::from_element(1, n, 1.0),
        DMatrix::zeros(1, 1),
    )
    .unwrap()
}

#[test]
fn hurwitz_is_not_fooled_by_stiffness_or_jordan_blocks() {
    // Stiff: spectral abscissa −1e-8 beside a pole at −1e8 (‖A‖ = 1e8).
    let stiff = DMatrix::from_row_slice(2, 2, &[-1e-8, 1.0, 0.0, -1e8]);
    assert!(sys(stiff).is_hurwitz());
    // A Jordan block at −1 with a large coupling, and a 4×4 one.
    let jordan = DMatrix::from_row_slice(2, 2, &[-1.0, 1e9, 0.0, -1.0]);
    assert!(sys(jordan).is_hurwitz());
    let mut j4 = DMatrix::identity(4, 4) * -1.0;
    for i in 0..3 {
        j4[(i, i + 1)] = 1e3;
    }
    assert!(sys(j4.clone()).is_hurwitz());
    // A Jordan block (coupling 10) under a dense similarity.
    let mut j4_10 = DMatrix::identity(4, 4) * -1.0;
    for i in 0..3 {
        j4_10[(i, i + 1)] = 10.0;
    }
    let t = DMatrix::from_row_slice(
        4,
        4,
        &[
            1.0, 0.3, -0.2, 0.1, 0.0, 1.0, 0.5, -0.4, 0.2, 0.0, 1.0, 0.3, -0.1, 0.2, 0.0, 1.0,
        ],
    );
    let a = &t * j4_10 * t.clone().try_inverse().unwrap();
    assert!(sys(a).is_hurwitz());
    // A lightly damped oscillator far from the axis in relative terms.
    assert!(sys(DMatrix::from_row_slice(2, 2, &[-1e-6, 1e3, -1e3, -1e-6])).is_hurwitz());
}

#[test]
fn not_hurwitz_only_when_true() {
    let cases = [
        DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]), // lossless oscillator
        DMatrix::from_row_slice(1, 1, &[0.0]),                 // integrator
        DMatrix::from_row_slice(1, 1, &[1e-10]),               // slowly unstable
        DMatrix::from_row_slice(2, 2, &[-1e8, 1.0, 0.0, 1e-9]), // stiff, unstable
        DMatrix::from_row_slice(2, 2, &[1.0, 1e9, 0.0, 1.0]),  // Jordan block at +1
        DMatrix::from_row_slice(2, 2, &[-1.0, 1e9, 0.0, 0.0]), // a pole at 0 behind coupling
    ];
    for a in cases {
        assert!(!sys(a.clone()).is_hurwitz(), "{a}");
    }
}

#[test]
fn a_stiff_stable_system_is_never_reported_infinite() {
    // G(s) = 1/(s + 1e-8) beside a pole at −1e8: gain 1e8, once reported "not Hurwitz: the
    // index is infinite". Now either a finite bracket or (the SDP at this scale being beyond
    // Clarabel) a solver failure, exit 1: never the false "infinite".
    let a = json!({"system": {"A": [[-1e-8, 0.0], [0.0, -1e8]], "B": [[1.0], [1.0]], "C": [[1.0, 0.0]]}});
    let (code, out, err) = run_json(&["index", "--kind", "l2", "--json"], &a);
    assert!(code == 0 || code == 1, "{err}");
    assert!(
        !out.contains("no_finite_index")
            && !out.contains("\"upper_is_infinite\":true")
            && !err.contains("not Hurwitz"),
        "{out}{err}"
    );
    if code == 0 {
        let v: Value = serde_json::from_str(&out).unwrap();
        assert!(v["value"].as_f64().is_some_and(|g| g > 1e7), "{out}");
    }
}

// ---------------------------------------------------------------- limits and odd files

#[test]
fn odd_files_are_refused_without_blocking() {
    let t0 = Instant::now();
    for f in ["/dev/zero", "/tmp", "/nonexistent/x.json"] {
        let (code, _, err) = run_bin(&["verify", f]);
        assert_eq!(code, 2, "{f}: {err}");
        assert!(err.contains(f), "{err}");
    }
    let dir = temp_dir("fifo");
    let fifo = dir.join("fifo");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let (code, _, err) = run_bin(&["verify", fifo.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("not a regular file"), "{err}");
    let (code, _, err) = run_bin(&[
        "paper-checks",
        "--registry",
        fifo.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--registry"), "{err}");
    assert!(t0.elapsed() < TIME_LIMIT);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn oversized_files_and_dimensions_are_refused() {
    let dir = temp_dir("big");
    let f = dir.join("big.json");
    let file = std::fs::File::create(&f).unwrap();
    file.set_len(qsr_sched::cli::limits::MAX_INPUT_BYTES + 1)
        .unwrap();
    let (code, _, err) = run_bin(&["verify", f.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("limit"), "{err}");
    let _ = std::fs::remove_dir_all(dir);
    let n = qsr_sched::cli::limits::MAX_STATES + 1;
    let a = vec![vec![0.0; n]; n];
    let input = json!({"system": {"A": a, "B": vec![vec![1.0]; n], "C": [vec![1.0; n]]}, "supply": passive_supply()});
    let (code, _, err) = run_json(&["verify"], &input);
    assert_eq!(code, 2);
    assert!(err.contains("system.A") && err.contains("limit"), "{err}");
}

#[test]
fn case_counts_are_capped_without_aborting() {
    for n in ["18446744073709551615", "1000000000000"] {
        let (code, _, err) = run_bin(&["campaign", "--cases", n]);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains("--cases") && err.contains("limit"), "{err}");
    }
    assert!(matches!(
        qsr_sched::campaign::run_campaign(usize::MAX, 1, None, None),
        Err(qsr_sched::campaign::CampaignError::TooManyCases { .. })
    ));
    let dir = temp_dir("pc");
    let (code, _, err) = run_bin(&[
        "paper-checks",
        "--cases",
        "1000000",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn certify_check_at_large_k_is_refused_up_front() {
    let k = qsr_sched::cli::limits::MAX_CHECK_INTERVALS + 1;
    let times: Vec<f64> = (0..=k).map(|i| i as f64 * 0.01).collect();
    let sched = vec![vec![vec![1.0]]; k];
    let input = json!({"times": times, "subsystems": [{"system": lag(), "supply": passive_supply(), "phi_u": sched, "phi_y": sched}]});
    let t0 = Instant::now();
    let (code, _, err) = run_json(&["certify", "--check"], &input);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--check") && err.contains("limit"), "{err}");
    assert!(t0.elapsed() < Duration::from_secs(5));
}

// ---------------------------------------------------------------- output

#[test]
fn a_closed_pipe_ends_quietly_and_a_full_device_is_an_io_error() {
    let ex = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/lag_passive.json");
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let out = Command::new(BIN)
        .args(["verify", ex.to_str().unwrap()])
        .stdout(writer)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(out.status.code(), Some(141), "{err}");
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let out = Command::new(BIN)
        .args(["verify", ex.to_str().unwrap()])
        .stdout(full)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("cannot write") && !err.contains("panicked"),
        "{err}"
    );
}

#[test]
fn unusable_out_directories_are_refused_before_the_work() {
    let dir = temp_dir("out");
    let file = dir.join("plain");
    std::fs::write(&file, "x").unwrap();
    let under_file = file.join("figs");
    for args in [
        vec!["robot", "--out", under_file.to_str().unwrap()],
        vec!["robot", "--out", file.to_str().unwrap()],
        vec!["paper-checks", "--out", under_file.to_str().unwrap()],
    ] {
        let t0 = Instant::now();
        let (code, _, err) = run_bin(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains("--out"), "{err}");
        assert!(
            t0.elapsed() < Duration::from_millis(500),
            "{args:?} worked before refusing"
        );
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn schedule_errors_name_the_entry_the_user_wrote() {
    let mut v = example("two_lags_polynomial.json");
    v["subsystems"][1]["phi_y"]["pieces"][0][1] = json!([[0.5, 0.0]]);
    let (code, _, err) = run_json(&["certify"], &v);
    assert_eq!(code, 2);
    assert!(
        err.contains("subsystems[1].phi_y.pieces[0][1]") && !err.contains("[k]"),
        "{err}"
    );
    let mut v = example("two_lags_scheduled.json");
    v["subsystems"][0]["phi_u"]
        .as_array_mut()
        .unwrap()
        .push(json!([[1.0]]));
    let (code, _, err) = run_json(&["certify"], &v);
    assert_eq!(code, 2);
    assert!(
        err.contains("subsystems[0].phi_u has") && err.contains("intervals"),
        "{err}"
    );
}

#[test]
fn certify_check_beyond_its_work_limit_is_refused_before_any_kyp_solve() {
    // 20 subsystems of 30 states on 50 intervals: each KYP solve alone takes seconds.
    let n = 30;
    let a: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| if i == j { -1.0 } else { 0.0 }).collect())
        .collect();
    let system = json!({"A": a, "B": vec![vec![1.0]; n], "C": [vec![1.0; n]]});
    let k = 50;
    let times: Vec<f64> = (0..=k).map(|i| i as f64).collect();
    let sched = vec![vec![vec![1.0]]; k];
    let sub = json!({"system": system, "supply": passive_supply(), "phi_u": sched, "phi_y": sched});
    let input = json!({"times": times, "subsystems": vec![sub; 20]});
    let t0 = Instant::now();
    let (code, _, err) = run_json(&["certify", "--check"], &input);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--check would take") && err.contains("limit"),
        "{err}"
    );
    assert!(
        t0.elapsed() < Duration::from_secs(5),
        "the refusal came after the work"
    );
}

/// A user's 100-state model (lightly damped, ζ down to 1e-4) goes through `verify` within the
/// time limit, and an L2 supply 5 % above its certified gain is proved (`dissipative`).
#[test]
fn a_hundred_state_model_is_verified_through_the_command_line() {
    use qsr_sched::generators::{families, instances};
    let mut rng = instances::rng(8100);
    let sys = families::lightly_damped(&mut rng, 50, 1, 1, true);
    let g = qsr_sched::kyp::hinf::hinf_norm(&sys).unwrap().upper;
    let rows = |m: &DMatrix<f64>| -> Vec<Vec<f64>> {
        (0..m.nrows())
            .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
            .collect()
    };
    let gamma2 = (1.05 * g).powi(2);
    let input = json!({
        "system": {"A": rows(sys.a()), "B": rows(sys.b()), "C": rows(sys.c()), "D": rows(sys.d())},
        "supply": {"Q": [[-1.0]], "S": [[0.0]], "R": [[gamma2]]}
    });
    let (code, out, err) = run_json(&["verify", "--json"], &input);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["verdict"], "dissipative", "{out}");
}

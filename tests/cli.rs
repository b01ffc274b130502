//! The command line: the JSON contract of `verify` and `index`, exit statuses, and malformed
//! input that must end in exit status 2 with a message naming the field, never a panic.

use std::process::Command;

use proptest::prelude::*;
use qsr_sched::generators;
use serde_json::{json, Value};

fn run(args: &[&str], input: &Value) -> (i32, String, String) {
    let dir = std::env::temp_dir().join(format!(
        "qsr-sched-cli-{}-{}",
        std::process::id(),
        rand_suffix()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("in.json");
    std::fs::write(&file, input.to_string()).unwrap();
    let out = run_file(args, file.to_str().unwrap());
    let _ = std::fs::remove_dir_all(&dir);
    out
}

fn rand_suffix() -> u64 {
    use std::sync::atomic::{AtomicU64, Ordering};
    static N: AtomicU64 = AtomicU64::new(0);
    N.fetch_add(1, Ordering::Relaxed)
}

fn run_file(args: &[&str], file: &str) -> (i32, String, String) {
    let mut full: Vec<&str> = vec![args[0], file];
    full.extend_from_slice(&args[1..]);
    let out = Command::new(env!("CARGO_BIN_EXE_qsr-sched"))
        .args(&full)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn lag() -> Value {
    json!({"A": [[-1.0]], "B": [[1.0]], "C": [[1.0]], "D": [[0.0]]})
}

#[test]
fn verify_json_contract() {
    let (code, out, _) = run(
        &["verify", "--json"],
        &json!({"system": lag(), "supply": {"Q": [[0.0]], "S": [[0.5]], "R": [[0.0]]}}),
    );
    assert_eq!(code, 0);
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["verdict"], "dissipative");
    assert!(v["p_min_eig"].as_f64().unwrap() > 0.0);
    assert!(v["lmi_max_eig"].as_f64().is_some());
    assert!(v["P"].is_array());
    // G(s) = 1/(s+1)² is not passive: a witness, and still exit status 0.
    let sys = json!({"A": [[0.0, 1.0], [-1.0, -2.0]], "B": [[0.0], [1.0]], "C": [[1.0, 0.0]], "D": [[0.0]]});
    let (code, out, _) = run(
        &["verify", "--json"],
        &json!({"system": sys, "supply": {"Q": [[0.0]], "S": [[0.5]], "R": [[0.0]]}}),
    );
    assert_eq!(code, 0);
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["verdict"], "not_dissipative");
    assert!(v["witness"].is_object());
}

/// `index --json`: the bracket, `value` on its certified side, the certified `supply` (which
/// `verify` proves), the conic radius, and `--center` required for `conic`.
#[test]
fn index_json_contract() {
    let (code, out, err) = run(
        &["index", "--kind", "l2", "--json"],
        &json!({"system": lag()}),
    );
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["kind"], "l2");
    let (lo, up, val) = (
        v["lower"].as_f64().unwrap(),
        v["upper"].as_f64().unwrap(),
        v["value"].as_f64().unwrap(),
    );
    assert!(lo <= 1.0 + 1e-9 && up >= 1.0 - 1e-9 && up - lo < 1e-6 && val == up);
    // The certified supply is reported as checked (R = θ ≤ value²), and `verify` proves it.
    let r = v["supply"]["R"][0][0].as_f64().unwrap();
    let q = v["supply"]["Q"][0][0].as_f64().unwrap();
    assert!(val.mul_add(val, -r) >= 0.0, "{v}");
    assert!(approx::abs_diff_eq!(q, -1.0, epsilon = 0.0), "{v}");
    let (code, out, _) = run(
        &["verify", "--json"],
        &json!({"system": lag(), "supply": v["supply"]}),
    );
    assert_eq!(code, 0);
    let w: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(w["verdict"], "dissipative", "{w}");
    let (code, out, _) = run(
        &["index", "--kind", "conic", "--center", "0.5", "--json"],
        &json!({"system": lag()}),
    );
    assert_eq!(code, 0);
    let v: Value = serde_json::from_str(&out).unwrap();
    assert!((v["value"].as_f64().unwrap() - 0.5).abs() < 1e-6);
    let (code, _, err) = run(&["index", "--kind", "conic"], &json!({"system": lag()}));
    assert_eq!(code, 2);
    assert!(err.contains("--center"));
}

#[test]
fn malformed_files_name_the_field() {
    let cases = [
        (
            json!({"system": {"A": [[1.0, 2.0], [3.0]], "B": [[1.0]], "C": [[1.0]]}, "supply": {}}),
            "system.A",
        ),
        (
            json!({"system": lag(), "supply": {"Q": [[0.0, 1.0], [0.0, 0.0]], "S": [[0.5], [0.0]], "R": [[0.0]]}}),
            "supply",
        ),
        (json!({"system": lag()}), "supply"),
        (
            json!({"system": {"A": [], "B": [], "C": []}, "supply": {"Q": [[0.0]], "S": [[0.5]], "R": [[0.0]]}}),
            "system",
        ),
        (
            json!({"system": {"A": [["x"]], "B": [[1.0]], "C": [[1.0]]}, "supply": {}}),
            "system.A[0][0]",
        ),
        (
            json!({"system": lag(), "supply": {"Q": [[0.0, 0.0], [0.0, 0.0]], "S": [[0.5, 0.0], [0.0, 0.5]], "R": [[0.0, 0.0], [0.0, 0.0]]}}),
            "supply",
        ),
        (json!([1, 2, 3]), "must be a JSON object"),
    ];
    for (input, needle) in cases {
        let (code, _, err) = run(&["verify"], &input);
        assert_eq!(code, 2, "input {input}: {err}");
        assert!(
            err.contains(needle),
            "input {input}: message {err:?} should name {needle}"
        );
    }
    let dir = std::env::temp_dir().join(format!("qsr-sched-cli-notjson-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("x.json");
    std::fs::write(&f, "{ not json ").unwrap();
    let (code, _, err) = run_file(&["verify"], f.to_str().unwrap());
    assert_eq!(code, 2);
    assert!(err.contains("not valid JSON"));
    let _ = std::fs::remove_dir_all(&dir);
    let (code, _, err) = run_file(&["index", "--kind", "osp"], "/nonexistent/file.json");
    assert_eq!(code, 2);
    assert!(err.contains("cannot read"));
}

fn json_value() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        (-1e3..1e3f64).prop_map(|x| json!(x)),
        Just(json!(1e308)),
        "[a-z]{0,3}".prop_map(Value::String),
    ];
    leaf.prop_recursive(3, 24, 4, |inner| {
        prop_oneof![
            proptest::collection::vec(inner.clone(), 0..4).prop_map(Value::Array),
            proptest::collection::vec(
                proptest::collection::vec(inner.clone(), 0..3).prop_map(Value::Array),
                0..3
            )
            .prop_map(Value::Array),
        ]
    })
}

proptest! {
    #![proptest_config(generators::proptest_config(48, "proptest-regressions/cli.txt"))]

    /// Random, mostly malformed matrices in every field: the program answers (0) or rejects the
    /// input (2), never panics (101) or fails internally.
    #[test]
    fn malformed_input_never_panics(a in json_value(), b in json_value(), c in json_value(), d in json_value(), q in json_value(), s in json_value(), r in json_value()) {
        let input = json!({"system": {"A": a, "B": b, "C": c, "D": d}, "supply": {"Q": q, "S": s, "R": r}});
        let (code, _, err) = run(&["verify", "--json"], &input);
        prop_assert!(code == 0 || code == 2, "exit {code}: {err}");
        prop_assert!(!err.contains("panicked"));
        let (code, _, err) = run(&["index", "--kind", "isp", "--json"], &input);
        prop_assert!(code == 0 || code == 2, "exit {code}: {err}");
    }

    /// The same through the library: random shapes and values give typed errors, not panics.
    #[test]
    fn malformed_matrices_through_the_api(dims in proptest::collection::vec(0usize..4, 10), vals in proptest::collection::vec(prop_oneof![Just(f64::NAN), Just(f64::INFINITY), -2.0..2.0f64], 64)) {
        let m = |r: usize, c: usize, k: usize| nalgebra::DMatrix::from_fn(r, c, |i, j| vals[(k + i * 3 + j) % vals.len()]);
        let (a, b, c, d) = (m(dims[0], dims[1], 0), m(dims[2], dims[3], 7), m(dims[4], dims[5], 13), m(dims[6], dims[7], 19));
        let finite = |x: &nalgebra::DMatrix<f64>| x.iter().all(|v| v.is_finite());
        // An independent statement of what a valid realization is.
        let valid_sys = dims[0] >= 1 && dims[1] == dims[0] && dims[2] == dims[0] && dims[3] >= 1 && dims[5] == dims[0] && dims[4] >= 1
            && dims[6] == dims[4] && dims[7] == dims[3] && [&a, &b, &c, &d].iter().all(|x| finite(x));
        let sys = qsr_sched::StateSpace::new(a, b, c, d);
        prop_assert_eq!(sys.is_ok(), valid_sys, "{:?}", sys);
        let (q, s, r) = (m(dims[8], dims[8], 23), m(dims[8], dims[9], 29), m(dims[9], dims[9], 31));
        let all_finite = [&q, &s, &r].iter().all(|x| finite(x));
        let sup = qsr_sched::SupplyRate::new(q, s, r);
        if !all_finite || dims[8] == 0 || dims[9] == 0 {
            prop_assert!(sup.is_err());
        }
        if let (Ok(sys), Ok(sup)) = (sys, sup) {
            let res = qsr_sched::verify(&sys, &sup, &qsr_sched::kyp::KypSettings::default());
            let fits = sys.n_u() == sup.n_u() && sys.n_y() == sup.n_y();
            let dimension_error = matches!(res, Err(qsr_sched::kyp::KypError::Dimension { .. }));
            prop_assert!(fits || dimension_error, "{:?}", res);
        }
    }
}

#[test]
fn certify_json_contract_and_exact_check() {
    let input: Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/examples/two_lags_scheduled.json"
        ))
        .unwrap(),
    )
    .unwrap();
    let (code, out, err) = run(&["certify", "--check", "--json"], &input);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    for key in ["sigma_bar_y", "sigma_bar_u", "nu_bar_u", "sigma_bar_psi"] {
        assert!(!v["bounds"][key].is_null(), "bounds.{key}");
    }
    assert_eq!(v["lemma1"].as_array().unwrap().len(), 2);
    // Both subsystems are OSP with ε = 1 and S = ½: both theorems apply; Theorem 2 gives
    // ε = ε_min/σ̄_Ψ² = 1 (σ̄_Ψ = 1 since s₁² + s₂² ≤ 1 on every sample).
    assert_eq!(v["theorem2"]["applies"], true);
    assert!((v["theorem2"]["Q"][0][0].as_f64().unwrap() + 1.0).abs() < 1e-12);
    assert_eq!(v["theorem1"]["applies"], true);
    for t in ["theorem1", "theorem2"] {
        assert_eq!(v["check"][t]["holds"], true, "{t}: {}", v["check"][t]);
        assert!(v["check"][t]["lambda_min"].as_f64().is_some());
    }
    // A schedule that does not pseudo-commute with S is reported as a failed hypothesis.
    let mut bad = input.clone();
    bad["subsystems"][0]["phi_u"] = json!([[[1.0]], [[0.2]], [[0.0]]]);
    let (code, out, _) = run(&["certify", "--json"], &bad);
    assert_eq!(code, 0);
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["theorem2"]["applies"], false);
    assert!(v["theorem2"]["failed"]
        .as_array()
        .unwrap()
        .iter()
        .any(|f| f.as_str().unwrap().contains("pseudo-commute")));
    // Ragged schedule: exit 2 naming the field.
    let mut ragged = input.clone();
    ragged["subsystems"][1]["phi_y"] = json!([[[1.0]], [[0.5]]]);
    let (code, _, err) = run(&["certify"], &ragged);
    assert_eq!(code, 2);
    assert!(err.contains("subsystems[1].phi_y"), "{err}");
}

#[test]
fn certify_finds_supplies_and_takes_polynomial_schedules() {
    let input: Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/examples/two_lags_polynomial.json"
        ))
        .unwrap(),
    )
    .unwrap();
    let (code, out, err) = run(&["certify", "--json"], &input);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    // 1/(s+1) is OSP with ε = 1 and 2/(s+3) with ε = 3/2 (He G/|G|² is constant); the tool
    // certifies a value just below each.
    let found = v["found_supplies"].as_array().unwrap();
    assert_eq!(found.len(), 2);
    for (f, exact) in found.iter().zip([1.0, 1.5]) {
        let val = f["value"].as_f64().unwrap();
        assert!(val <= exact && val > exact * (1.0 - 1e-6), "{f}");
    }
    // Polynomial bounds are certified upper bounds: σ̄_y ≥ sup |s_i| = 1, not exact.
    assert_eq!(v["bounds"]["exact"], false);
    assert!(v["bounds"]["sigma_bar_y"][0].as_f64().unwrap() >= 1.0);
    assert_eq!(v["theorem2"]["applies"], true);
    // The exact checker needs sampled schedules: a clear error, not a wrong answer.
    let (code, _, err) = run(&["certify", "--check"], &input);
    assert_eq!(code, 2);
    assert!(err.contains("sampled"), "{err}");
    let mut bad = input.clone();
    bad["subsystems"][0]["supply"] = json!({"structure": "bogus"});
    let (code, _, err) = run(&["certify"], &bad);
    assert_eq!(code, 2);
    assert!(err.contains("subsystems[0].supply.structure"), "{err}");
}

/// The shipped example of the robot's scheduled controller certifies through `certify` with the
/// same Theorem 2 ε as the `robot` pipeline computes (two independent routes to one number:
/// exact quartic pieces in the file vs the pipeline's own schedules).
#[test]
fn robot_controller_example_matches_the_pipeline() {
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/robot_controller.json"
    );
    let out = Command::new(env!("CARGO_BIN_EXE_qsr-sched"))
        .args(["certify", file, "--json"])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["theorem2"]["applies"], true, "{}", v["theorem2"]);
    let eps_file = v["theorem2"]["epsilon"].as_f64().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_qsr-sched"))
        .args(["robot", "--json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let r: Value = serde_json::from_slice(&out.stdout).unwrap();
    let eps_pipeline = r["theorem2"]["matrix_paper"]["epsilon"].as_f64().unwrap();
    assert!(eps_file > 0.0);
    assert!(
        approx::relative_eq!(eps_file, eps_pipeline, epsilon = 1e-12, max_relative = 1e-6),
        "certify ε = {eps_file}, robot ε = {eps_pipeline}"
    );
}

/// paper-checks refuses malformed registries, unknown tests, `--cases 0` and unwritable output
/// directories with exit 2, and writes no report in those cases.
#[test]
fn paper_checks_bad_input_writes_no_report() {
    let root = env!("CARGO_MANIFEST_DIR");
    let reg = std::fs::read_to_string(format!("{root}/paper-checks/claims.toml")).unwrap();
    let dir = std::env::temp_dir().join(format!("qsr-sched-pc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cases = [
        (
            "missing-test.toml",
            reg.replace("coriolis_forces_do_no_work", "no_such_test_fn"),
            "do not exist",
        ),
        (
            "unknown-runner.toml",
            reg.replace("runner:robot-stability", "runner:no-such-check"),
            "unknown runner check",
        ),
        ("not-toml.toml", "[[claim]\nid =".to_string(), "registry"),
    ];
    for (name, text, needle) in cases {
        let f = dir.join(name);
        std::fs::write(&f, text).unwrap();
        let out_dir = dir.join(format!("out-{name}"));
        let out = Command::new(env!("CARGO_BIN_EXE_qsr-sched"))
            .current_dir(root)
            .args([
                "paper-checks",
                "--registry",
                f.to_str().unwrap(),
                "--out",
                out_dir.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(needle), "{name}: {err}");
        assert!(
            !out_dir.join("REPORT.md").exists(),
            "{name}: a report was written"
        );
    }
    let out = Command::new(env!("CARGO_BIN_EXE_qsr-sched"))
        .args(["paper-checks", "--cases", "0"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = Command::new(env!("CARGO_BIN_EXE_qsr-sched"))
        .args(["paper-checks", "--out", "/proc/qsr-sched-nope"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `certify` refuses schedules beyond the theorems' magnitude range with status 2 and a
/// message naming the quantity and saying what is accepted: the two-lag example with its
/// schedules times $10^{80}$ (entries the input accepts; until 2026-12-23 Theorem 2's $R$
/// came out halved on such data), while at $10^{20}$ it is certified.
#[test]
fn certify_refuses_schedules_beyond_the_theorems_range() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/two_lags_scheduled.json"
    ))
    .unwrap();
    let at = |c: f64| {
        let mut v: Value = serde_json::from_str(&text).unwrap();
        for sub in v["subsystems"].as_array_mut().unwrap() {
            for key in ["phi_u", "phi_y"] {
                for sample in sub[key].as_array_mut().unwrap() {
                    let x = sample[0][0].as_f64().unwrap();
                    sample[0][0] = json!(x * c);
                }
            }
        }
        run(&["certify"], &v)
    };
    let (code, _, err) = at(1e80);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("outside what the theorems compute") && err.contains("rescale"),
        "{err}"
    );
    let (code, _, err) = at(1e20);
    assert_eq!(code, 0, "{err}");
}

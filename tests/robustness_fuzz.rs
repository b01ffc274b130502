//! The bounded mutation fuzz of `examples/*.json` (issue 10): random edits of every example fed
//! to every subcommand that reads it; no panic, no hang past the time limit, no verdict with a
//! NaN. `PROPTEST_CASES` sets the number of mutated inputs (24 by default).

use std::sync::mpsc;

use clap::Parser as _;
use proptest::prelude::*;
use serde_json::{json, Value};

#[path = "common/cli.rs"]
mod cli_common;
use cli_common::*;

// ---------------------------------------------------------------- mutation fuzz

/// Run the command line in process on a thread with the time limit; `None` on a timeout.
/// A panic is re-raised as a test failure naming the arguments.
fn run_in_process(args: Vec<String>) -> Option<Result<String, (i32, String)>> {
    let (tx, rx) = mpsc::channel();
    let shown = args.clone();
    std::thread::spawn(move || {
        let r = std::panic::catch_unwind(|| {
            let cli = qsr_sched::cli::Cli::try_parse_from(&args).map_err(|e| (2, e.to_string()))?;
            qsr_sched::cli::run(cli).map_err(|e| (e.exit_code(), e.to_string()))
        });
        let _ = tx.send(r);
    });
    match rx.recv_timeout(TIME_LIMIT) {
        Ok(Ok(r)) => Some(r),
        Ok(Err(_)) => panic!("the command line panicked on {shown:?}"),
        Err(_) => None,
    }
}

#[derive(Debug, Clone)]
enum Edit {
    Delete,
    Duplicate,
    Rename(String),
    Number(f64),
    NanString,
    HugeArray(usize),
    Nest,
    Unnest,
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        Just(Edit::Delete),
        Just(Edit::Duplicate),
        prop_oneof![
            Just("d".to_string()),
            Just("a".to_string()),
            Just("".to_string()),
            "[a-zA-Z_]{1,8}"
        ]
        .prop_map(Edit::Rename),
        prop_oneof![
            Just(1e308),
            Just(-1e308),
            Just(0.0),
            Just(-0.0),
            Just(1e-308),
            Just(5e-324),
            Just(1e150),
            Just(-1e100),
            -10.0..10.0f64
        ]
        .prop_map(Edit::Number),
        Just(Edit::NanString),
        (100usize..3000).prop_map(Edit::HugeArray),
        Just(Edit::Nest),
        Just(Edit::Unnest),
    ]
}

/// Every node of `v` in a fixed order, as a path of keys / indices.
fn paths(v: &Value, prefix: &mut Vec<Value>, out: &mut Vec<Vec<Value>>) {
    out.push(prefix.clone());
    match v {
        Value::Object(o) => {
            for (k, c) in o {
                prefix.push(json!(k));
                paths(c, prefix, out);
                prefix.pop();
            }
        }
        Value::Array(a) => {
            for (i, c) in a.iter().enumerate() {
                prefix.push(json!(i));
                paths(c, prefix, out);
                prefix.pop();
            }
        }
        _ => {}
    }
}

fn node<'a>(v: &'a mut Value, path: &[Value]) -> &'a mut Value {
    path.iter().fold(v, |n, k| match k {
        Value::String(s) => &mut n[s.as_str()],
        other => &mut n[other.as_u64().unwrap() as usize],
    })
}

fn apply(v: &mut Value, at: usize, e: &Edit) {
    let mut all = Vec::new();
    paths(v, &mut Vec::new(), &mut all);
    let path = &all[at % all.len()];
    let (parent_path, last) = match path.split_last() {
        Some((l, p)) => (p.to_vec(), Some(l.clone())),
        None => (Vec::new(), None),
    };
    let target = node(v, path).clone();
    match e {
        Edit::Number(x) => *node(v, path) = json!(x),
        Edit::NanString => *node(v, path) = json!("NaN"),
        Edit::HugeArray(n) => *node(v, path) = Value::Array(vec![target; *n]),
        Edit::Nest => *node(v, path) = json!([target]),
        Edit::Unnest => {
            if let Some(first) = target.as_array().and_then(|a| a.first()).cloned() {
                *node(v, path) = first;
            }
        }
        Edit::Delete | Edit::Duplicate | Edit::Rename(_) => {
            let Some(last) = last else { return };
            let parent = node(v, &parent_path);
            match (parent, &last) {
                (Value::Object(o), Value::String(k)) => match e {
                    Edit::Delete => {
                        o.remove(k);
                    }
                    Edit::Duplicate => {
                        o.insert(format!("{k}{k}"), target);
                    }
                    Edit::Rename(new) => {
                        o.remove(k);
                        o.insert(new.clone(), target);
                    }
                    _ => unreachable!(),
                },
                (Value::Array(a), Value::Number(i)) => {
                    let i = i.as_u64().unwrap() as usize;
                    match e {
                        Edit::Delete => {
                            a.remove(i);
                        }
                        _ => a.insert(i, target),
                    }
                }
                _ => {}
            }
        }
    }
}

const EXAMPLES: [&str; 4] = [
    "lag_passive.json",
    "two_lags_scheduled.json",
    "two_lags_polynomial.json",
    "robot_controller.json",
];

/// The commands each example is fed to.
fn commands(name: &str) -> Vec<Vec<&'static str>> {
    match name {
        "lag_passive.json" => vec![
            vec!["verify"],
            vec!["verify", "--json"],
            vec!["index", "--kind", "l2", "--json"],
            vec!["index", "--kind", "osp"],
        ],
        "two_lags_scheduled.json" => vec![vec!["certify"], vec!["certify", "--check", "--json"]],
        _ => vec![vec!["certify"], vec!["certify", "--json"]],
    }
}

/// Whether an output that claims a verdict contains a NaN.
fn verdict_with_nan(out: &str) -> bool {
    qsr_sched::cli::refuses_nan_verdict(out) || out.contains("NaN")
}

proptest! {
    #![proptest_config({
        let cases = std::env::var("PROPTEST_CASES").ok().and_then(|c| c.parse().ok()).unwrap_or(24);
        let mut c = qsr_sched::generators::proptest_config(cases, "proptest-regressions/robustness.txt");
        c.max_shrink_iters = 64;
        c
    })]

    /// Random edits of the examples: no panic, each run within the time limit, and no printed
    /// verdict with a NaN; every refusal is a bad-input (2) or internal (1) status.
    #[test]
    fn mutated_examples_never_panic_hang_or_claim_nan(which in 0usize..EXAMPLES.len(), cmd in 0usize..4, edits in proptest::collection::vec((0usize..10_000, edit()), 1..4)) {
        let name = EXAMPLES[which];
        let mut v = example(name);
        for (at, e) in &edits {
            apply(&mut v, *at, e);
        }
        let cmds = commands(name);
        let args = &cmds[cmd % cmds.len()];
        let (dir, f) = write_input(&v);
        let mut full = vec!["qsr-sched".to_string(), args[0].to_string(), f.display().to_string()];
        full.extend(args[1..].iter().map(|s| s.to_string()));
        let r = run_in_process(full.clone());
        let _ = std::fs::remove_dir_all(dir);
        let r = r.ok_or_else(|| TestCaseError::fail(format!("{full:?} took longer than {TIME_LIMIT:?} on {v}")))?;
        match r {
            Ok(out) => prop_assert!(!verdict_with_nan(&out), "a verdict with NaN for {}: {}", v, out),
            Err((code, msg)) => prop_assert!(code == 1 || code == 2, "{} {}", code, msg),
        }
    }
}

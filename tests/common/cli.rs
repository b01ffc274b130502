//! Helpers of the command-line robustness tests (`tests/robustness*.rs`): temporary
//! directories, running the binary with a time limit, the example inputs.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

use serde_json::{json, Value};

pub const BIN: &str = env!("CARGO_BIN_EXE_qsr-sched");

/// Per-input time limit of the fuzz and of the hang regressions.
pub const TIME_LIMIT: Duration = Duration::from_secs(10);

pub fn temp_dir(tag: &str) -> PathBuf {
    use std::sync::atomic::{AtomicU64, Ordering};
    static N: AtomicU64 = AtomicU64::new(0);
    let d = std::env::temp_dir().join(format!(
        "qsr-robust-{tag}-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

pub fn write_input(v: &Value) -> (PathBuf, PathBuf) {
    let dir = temp_dir("in");
    let f = dir.join("in.json");
    std::fs::write(&f, v.to_string()).unwrap();
    (dir, f)
}

/// Run the binary with a time limit: (exit status, stdout, stderr).
pub fn run_bin(args: &[&str]) -> (i32, String, String) {
    let child = Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let id = child.id();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(child.wait_with_output());
    });
    match rx.recv_timeout(TIME_LIMIT) {
        Ok(out) => {
            let out = out.unwrap();
            (
                out.status.code().unwrap_or(-1),
                String::from_utf8_lossy(&out.stdout).into_owned(),
                String::from_utf8_lossy(&out.stderr).into_owned(),
            )
        }
        Err(_) => {
            let _ = Command::new("kill").arg("-9").arg(id.to_string()).status();
            panic!("qsr-sched {args:?} did not finish within {TIME_LIMIT:?}");
        }
    }
}

pub fn run_json(args: &[&str], v: &Value) -> (i32, String, String) {
    let (dir, f) = write_input(v);
    let mut full = vec![args[0], f.to_str().unwrap()];
    full.extend_from_slice(&args[1..]);
    let out = run_bin(&full);
    let _ = std::fs::remove_dir_all(dir);
    out
}

pub fn lag() -> Value {
    json!({"A": [[-1.0]], "B": [[1.0]], "C": [[1.0]]})
}

pub fn passive_supply() -> Value {
    json!({"Q": [[0.0]], "S": [[0.5]], "R": [[0.0]]})
}

pub fn example(name: &str) -> Value {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(name);
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

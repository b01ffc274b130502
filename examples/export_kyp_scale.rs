//! Rust side of `paper-checks/baselines/compare_linfnorm.sh`: the seeded lightly damped
//! systems of `benches/kyp_scale.rs` (`benches/support/kyp_scale.rs`), exported as JSON, and
//! the median time of `index --kind l2` (and of `verify` at 1.05·‖G‖∞) on each.
//!
//! `cargo run --release --example export_kyp_scale -- [--export FILE] [--repeats R] [--sizes 10,100]`
//!
//! Prints one JSON line: per size, the certified bracket of the L2 gain, the median times, and
//! a one-call breakdown (`hinf_norm`, `verify`, `index`).

use std::time::Instant;

use nalgebra::DMatrix;
use qsr_sched::kyp::hinf::hinf_norm;
use qsr_sched::kyp::indices::{index, IndexAnswer, IndexKind};
use qsr_sched::kyp::{verify, KypSettings};
use qsr_sched::{StateSpace, Verdict};
use serde_json::{json, Value};

#[path = "../benches/support/kyp_scale.rs"]
mod kyp_scale;

fn median_ms(repeats: usize, mut f: impl FnMut()) -> f64 {
    f(); // warm-up
    let mut v: Vec<f64> = (0..repeats.max(1))
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().copied().collect())
        .collect()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let repeats: usize = arg("--repeats").map_or(11, |s| s.parse().expect("--repeats R"));
    let sizes: Vec<usize> = arg("--sizes").map_or(vec![10, 100], |s| {
        s.split(',')
            .map(|x| x.parse().expect("--sizes n,n"))
            .collect()
    });
    let settings = KypSettings::default();

    let mut systems = Vec::new();
    let mut results = Vec::new();
    for &n in &sizes {
        let (sys, g, supply) = kyp_scale::instance(n);
        let t = Instant::now();
        let hinf = hinf_norm(&sys).expect("stable");
        let hinf_ms = t.elapsed().as_secs_f64() * 1e3;
        let t = Instant::now();
        let verdict = verify(&sys, &supply, &settings).expect("verify");
        let verify_once_ms = t.elapsed().as_secs_f64() * 1e3;
        assert!(
            matches!(verdict, Verdict::Dissipative(_)),
            "n = {n}: verify gave {}",
            verdict.name()
        );
        let t = Instant::now();
        let answer = index(&sys, &IndexKind::L2Gain, &settings).expect("index");
        let index_once_ms = t.elapsed().as_secs_f64() * 1e3;
        let bracket = match &answer {
            IndexAnswer::Certified(b) => b.clone(),
            other => panic!("n = {n}: index l2 not certified: {other:?}"),
        };
        // A system built anew in every repetition: nothing memoised on it (its Hurwitz test)
        // is carried from one timed call to the next.
        let fresh = || {
            StateSpace::new(
                sys.a().clone(),
                sys.b().clone(),
                sys.c().clone(),
                sys.d().clone(),
            )
            .expect("valid")
        };
        let index_ms = median_ms(repeats, || {
            std::hint::black_box(index(&fresh(), &IndexKind::L2Gain, &settings).expect("index"));
        });
        let verify_ms = median_ms(repeats, || {
            std::hint::black_box(verify(&fresh(), &supply, &settings).expect("verify"));
        });
        systems.push(json!({
            "n": n, "seed": kyp_scale::SEED_BASE + n as u64,
            "a": rows(sys.a()), "b": rows(sys.b()), "c": rows(sys.c()), "d": rows(sys.d()),
            "gamma": kyp_scale::GAIN_FACTOR * g,
        }));
        results.push(json!({
            "n": n, "l2_lower": bracket.lower, "l2_upper": bracket.upper, "l2_value": bracket.value,
            "hinf_upper": hinf.upper, "index_l2_median_ms": index_ms, "verify_median_ms": verify_ms,
            "once_ms": { "hinf_norm": hinf_ms, "verify": verify_once_ms, "index_l2": index_once_ms },
        }));
    }
    if let Some(path) = arg("--export") {
        let doc = json!({ "repeats": repeats, "systems": systems });
        std::fs::write(&path, serde_json::to_string(&doc).expect("json"))
            .expect("write the export");
    }
    let out: Value = json!({ "repeats": repeats, "results": results });
    println!("{out}");
}

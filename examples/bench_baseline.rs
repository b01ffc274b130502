//! Rust side of `paper-checks/baselines/compare.sh`: exports the seeded instances and times
//! the two computations the Python baseline also times (medians over repeats, release mode).
//!
//! `cargo run --release --example bench_baseline -- [--export DIR] [--repeats R]`
//!
//! * KYP: `qsr_sched::verify` on the seeded n = 6, n_u = 3, n_y = 2 instance of
//!   `benches/bounds.rs` (frequency scan, SDP, independent certificate check).
//! * Bounds: Theorems 1 and 2 on N = 3 subsystems, 3×3 schedules, K = 10⁵ samples
//!   (`benches/support/instances.rs`, seed 1).
//!
//! `--export DIR` writes `DIR/instances.json` (the KYP system and supply, the theorem supplies,
//! the sizes, and the Rust results for cross-checking) and `DIR/samples.f64` (little-endian f64,
//! shape (N, 2, K, n, n): Φ_u then Φ_y per subsystem, each matrix row-major).

use std::io::Write;
use std::time::Instant;

use nalgebra::DMatrix;
use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::TestRunner;
use qsr_sched::kyp::{verify, KypSettings};
use qsr_sched::theorems::{theorem1, theorem2, NuReading, TheoremSettings};
use qsr_sched::{generators, Verdict};

#[path = "../benches/support/instances.rs"]
mod instances;

fn median_ms(repeats: usize, mut f: impl FnMut()) -> f64 {
    f(); // warm-up
    let mut v: Vec<f64> = (0..repeats)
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
    let args: Vec<String> = std::env::args().collect();
    // `--mem K run|build`: build the Theorem 1/2 input for K samples and (with `run`) compute
    // both theorems once, then exit; compare peak RSS (`/usr/bin/time -v`) of `run` vs `build`
    // to see what the computation adds on top of its input.
    if let Some(i) = args.iter().position(|a| a == "--mem") {
        return memory_run(&args, i);
    }
    let export = args
        .iter()
        .position(|a| a == "--export")
        .map(|i| std::path::PathBuf::from(&args[i + 1]));
    let repeats: usize = args
        .iter()
        .position(|a| a == "--repeats")
        .map(|i| args[i + 1].parse().expect("--repeats N"))
        .unwrap_or(21);

    let inst = generators::dissipative_instance(6, 3, 2)
        .new_tree(&mut TestRunner::deterministic())
        .expect("strategy")
        .current();
    let (sys, supply) = (inst.system, inst.supply);
    let kyp = KypSettings::default();
    let margin = match verify(&sys, &supply, &kyp).expect("valid input") {
        Verdict::Dissipative(c) => c.lmi_upper_bound,
        other => panic!("the seeded instance must verify, got {other:?}"),
    };

    let (n_sub, n, k) = (3usize, 3usize, 100_000usize);
    let data = instances::theorem_data(n_sub, n, k, 1);
    if let Some(dir) = &export {
        write_samples(dir, &data, n_sub, n);
    }
    let subs = data.into_subsystems();
    let ts = TheoremSettings::default();
    let t1 = theorem1(&subs, NuReading::InducedLowerBound, &ts).expect("theorem 1");
    let t2 = theorem2(&subs, &ts).expect("theorem 2");

    if let Some(dir) = &export {
        let json = serde_json::json!({
            "kyp": {
                "a": rows(sys.a()), "b": rows(sys.b()), "c": rows(sys.c()), "d": rows(sys.d()),
                "q": rows(supply.q()), "s": rows(supply.s()), "r": rows(supply.r()),
                "rust_reduced_max_eig": margin,
            },
            "theorems": {
                "n_sub": n_sub, "n": n, "k": k, "samples_file": "samples.f64",
                "layout": "little-endian f64, shape (N, 2, K, n, n): [i][0] = Phi_u,i, [i][1] = Phi_y,i, row-major matrices",
                "q": subs.iter().map(|s| rows(s.supply.q())).collect::<Vec<_>>(),
                "s": rows(subs[0].supply.s()),
                "r": subs.iter().map(|s| rows(s.supply.r())).collect::<Vec<_>>(),
                "rust": {
                    "sigma_bar_y": t1.per_subsystem.iter().map(|l| l.sigma_bar_y.value).collect::<Vec<_>>(),
                    "sigma_bar_u": t1.per_subsystem.iter().map(|l| l.sigma_bar_u.value).collect::<Vec<_>>(),
                    "nu_bar_u": t1.per_subsystem.iter().map(|l| l.nu_bar_u.value).collect::<Vec<_>>(),
                    "theorem1_delta_hat": t1.delta_hat,
                    "sigma_bar_psi": t2.lemma2.sigma_bar_psi.value,
                    "theorem2_epsilon": t2.lemma2.epsilon,
                    "theorem2_delta": t2.lemma3.delta,
                },
            },
        });
        std::fs::write(
            dir.join("instances.json"),
            serde_json::to_string_pretty(&json).expect("json"),
        )
        .expect("instances.json");
    }

    let kyp_ms = median_ms(repeats, || {
        std::hint::black_box(verify(&sys, &supply, &kyp).unwrap());
    });
    let bounds_ms = median_ms(repeats, || {
        std::hint::black_box(theorem1(&subs, NuReading::InducedLowerBound, &ts).unwrap());
        std::hint::black_box(theorem2(&subs, &ts).unwrap());
    });
    println!(
        "{}",
        serde_json::json!({ "repeats": repeats, "kyp_verify_ms": kyp_ms, "theorems_1_2_ms": bounds_ms })
    );
}

/// `--mem K run|build`: build the Theorem 1/2 input for K samples and (with `run`) compute
/// both theorems once.
fn memory_run(args: &[String], i: usize) {
    let k: usize = args[i + 1].parse().expect("--mem K");
    let subs = instances::theorem_data(3, 3, k, 1).into_subsystems();
    if args.get(i + 2).map(String::as_str) == Some("run") {
        let ts = TheoremSettings::default();
        std::hint::black_box(theorem1(&subs, NuReading::InducedLowerBound, &ts).unwrap());
        std::hint::black_box(theorem2(&subs, &ts).unwrap());
    }
}

/// The raw samples of the theorem benchmark, for the reference implementation.
fn write_samples(dir: &std::path::Path, data: &instances::TheoremData, n_sub: usize, n: usize) {
    std::fs::create_dir_all(dir).expect("create export dir");
    let mut bin = std::io::BufWriter::new(
        std::fs::File::create(dir.join("samples.f64")).expect("samples.f64"),
    );
    for i in 0..n_sub {
        for set in [&data.phi_u[i], &data.phi_y[i]] {
            for m in set.iter() {
                for r in 0..n {
                    for c in 0..n {
                        bin.write_all(&m[(r, c)].to_le_bytes()).expect("write");
                    }
                }
            }
        }
    }
    bin.flush().expect("flush");
}

use std::io::Write as _;

use clap::Parser;

/// Exit status after a closed pipe, as if killed by SIGPIPE (128 + 13), which is what a shell
/// reports for a conventional Unix tool whose reader went away.
const EXIT_BROKEN_PIPE: i32 = 141;

/// OpenBLAS with one thread unless the user chose (`OPENBLAS_NUM_THREADS`, `OMP_NUM_THREADS`):
/// the LAPACK calls here are on matrices of at most a few hundred rows, where a second BLAS
/// thread spins in `sched_yield` beside the main one (about 45 % of the samples of an `index`
/// profile at n = 100 on 2 cores) and made `index --kind l2` slower, not faster; the campaign
/// parallelises over instances instead. A process-wide setting, so it lives in the binary,
/// never in the library.
#[cfg(not(target_os = "macos"))]
fn blas_threads() {
    extern "C" {
        fn openblas_set_num_threads(n: std::os::raw::c_int);
    }
    let chosen = ["OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"]
        .iter()
        .any(|v| std::env::var_os(v).is_some());
    if !chosen {
        // SAFETY: OpenBLAS's documented setter, called before any other thread exists.
        unsafe { openblas_set_num_threads(1) }
    }
}

#[cfg(target_os = "macos")]
fn blas_threads() {}

fn main() {
    blas_threads();
    qsr_sched::cli::quiet_caught_panics();
    let cli = qsr_sched::cli::Cli::parse();
    match qsr_sched::cli::run(cli) {
        Ok(out) => match qsr_sched::cli::print_stdout(&out) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
                std::process::exit(EXIT_BROKEN_PIPE)
            }
            Err(source) => {
                let e = qsr_sched::cli::CliError::Io {
                    what: "the output to stdout".into(),
                    source,
                };
                let _ = writeln!(std::io::stderr(), "qsr-sched: {e}");
                std::process::exit(e.exit_code());
            }
        },
        Err(e) => {
            // stderr itself may be closed: never panic on it.
            let _ = writeln!(std::io::stderr(), "qsr-sched: {e}");
            std::process::exit(e.exit_code());
        }
    }
}

//! The `qsr-sched` command line.
//!
//! Exit status: 0 whenever the question was answered (whatever the verdict), 2 for bad input
//! (the message names the field), 1 for an internal or solver failure.

mod campaign;
mod certify;
mod input;
pub mod limits;
mod output;
mod paper_checks;
mod robot;

use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};

pub use crate::atomic::{write_set_atomic, OutputSet};
pub use output::print_stdout;
use serde_json::{json, Value};

use crate::kyp::indices::{index, CertifiedSide, IndexAnswer, IndexKind};
use crate::kyp::{verify, KypError, KypSettings, Verdict, Witness};

/// Errors of the command line.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CliError {
    /// Bad input: exit status 2.
    #[error("bad input: {0}")]
    Input(String),
    /// Solver or internal failure: exit status 1.
    #[error("failure: {0}")]
    Internal(String),
    /// Writing an output failed (a full device, …; a closed pipe ends quietly instead, status
    /// 141, see `main.rs`): exit status 1.
    #[error("cannot write {what}: {source}")]
    Io {
        what: String,
        #[source]
        source: std::io::Error,
    },
}

impl CliError {
    /// The process exit status for this error.
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Input(_) => 2,
            CliError::Internal(_) | CliError::Io { .. } => 1,
        }
    }
}

fn kyp_error(e: KypError) -> CliError {
    match e {
        KypError::Lmi(_) | KypError::Numerical { .. } => CliError::Internal(e.to_string()),
        _ => CliError::Input(e.to_string()),
    }
}

/// Certificates for matrix-scheduled QSR-dissipative systems (Moalemi & Forbes).
#[derive(Debug, Parser)]
#[command(name = "qsr-sched", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum Kind {
    Osp,
    Isp,
    L2,
    Conic,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Decide QSR-dissipativity of an LTI system (KYP LMI, independently re-checked).
    /// FILE: {"system": {"A","B","C","D"}, "supply": {"Q","S","R"}}, matrices as arrays of rows.
    Verify {
        file: PathBuf,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Re-check every claim of the paper in the registry (paper-checks/claims.toml) and write
    /// DIR/REPORT.md and DIR/report.json. Exits non-zero if a claim does not come out as recorded.
    PaperChecks {
        /// Output directory.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Registry file (default: the one built into the binary).
        #[arg(long)]
        registry: Option<PathBuf>,
        /// Random instances per randomized check.
        #[arg(long, default_value_t = 40)]
        cases: usize,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(long)]
        json: bool,
    },
    /// Bounds, Lemma 1, Theorems 1 and 2 of a matrix-scheduled system; --check runs the exact
    /// dissipation checker. FILE: {"times": [t_0..t_K], "subsystems": [{"supply", "system"
    /// (optional), "phi_u": [K matrices], "phi_y": [K matrices]}]}.
    Certify {
        file: PathBuf,
        /// Run the exact dissipation checker (every subsystem needs a "system").
        #[arg(long)]
        check: bool,
        #[arg(long)]
        json: bool,
    },
    /// Measure the gap between the paper's bounds and the truth on random instances (KYP truth
    /// for frozen schedules, exact-checker bisection for time-varying ones, head-to-head counts).
    Campaign {
        /// Number of random instances (at least 1).
        #[arg(long)]
        cases: usize,
        /// Seed of the campaign (case i uses stream i of ChaCha8 seeded with it).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// A best QSR index of an LTI system as a certified bracket. FILE: {"system": {...}}.
    Index {
        file: PathBuf,
        #[arg(long, value_enum)]
        kind: Kind,
        /// Centre c of the cone (for --kind conic).
        #[arg(long)]
        center: Option<f64>,
        #[arg(long)]
        json: bool,
    },
    /// The robot example of Section VI: synthesis, certificates, Theorem 2, stability,
    /// simulations, Table III, dissipation margins; --out DIR writes the SVG figures.
    Robot {
        /// Directory for the figures.
        #[arg(long)]
        out: Option<PathBuf>,
        #[arg(long)]
        json: bool,
    },
}

/// Run the command line; returns the text to print on stdout.
/// Install, once, a panic hook that stays silent for panics the library catches and reports
/// as errors (raised inside Clarabel, or inside a campaign case) and defers to the previous
/// hook otherwise. Process-wide state, so it belongs to the binary, not the library.
pub fn quiet_caught_panics() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let in_solver = info
                .location()
                .is_some_and(|l| l.file().contains("clarabel"));
            if !in_solver && !crate::campaign::inside_case() {
                previous(info);
            }
        }));
    });
}

pub fn run(cli: Cli) -> Result<String, CliError> {
    match cli.command {
        Command::Verify { file, json } => {
            input::preflight(&file, VERIFY_FIELDS)?;
            run_verify(&file, json).and_then(no_nan_verdict)
        }
        Command::Index {
            file,
            kind,
            center,
            json,
        } => {
            input::preflight(&file, INDEX_FIELDS)?;
            run_index(&file, kind, center, json).and_then(no_nan_verdict)
        }
        Command::Certify { file, check, json } => {
            certify::run(&file, check, json).and_then(no_nan_verdict)
        }
        Command::PaperChecks {
            out,
            registry,
            cases,
            seed,
            json,
        } => paper_checks::run(out, registry, cases, seed, json),
        Command::Robot { out, json } => robot::run(out, json),
        Command::Campaign { cases, seed, json } => campaign::run(cases, seed, json),
    }
}

/// Top-level fields of a `verify` file.
const VERIFY_FIELDS: &[&str] = &["system", "supply"];
/// Top-level fields of an `index` file (a `verify` file is accepted; its supply is not used).
const INDEX_FIELDS: &[&str] = &["system", "supply"];

/// Whether printed output would be refused as a verdict carrying a NaN: the token `NaN` in text,
/// or in JSON a `null` where a verdict needs a number (`serde_json` writes NaN as `null`).
pub fn refuses_nan_verdict(out: &str) -> bool {
    output::mentions_nan(out)
}

/// A verdict printed with a NaN is an internal error (exit 1), never an answer.
pub(crate) fn no_nan_verdict(out: String) -> Result<String, CliError> {
    if output::mentions_nan(&out) {
        return Err(CliError::Internal(format!("the computation produced NaN in its conclusion, so no verdict is given (output withheld: {})", out.trim())));
    }
    Ok(out)
}

fn finite_or_null(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

pub(crate) fn matrix_json(m: &nalgebra::DMatrix<f64>) -> Value {
    Value::Array(
        (0..m.nrows())
            .map(|i| Value::Array((0..m.ncols()).map(|j| json!(m[(i, j)])).collect()))
            .collect(),
    )
}

fn witness_json(w: &Witness) -> Value {
    match w {
        Witness::Frequency {
            omega,
            eigenvalue,
            direction_re,
            direction_im,
            scale,
            value_bound,
        } => json!({
            "kind": "frequency", "omega": finite_or_null(*omega), "omega_is_infinite": omega.is_infinite(),
            "eigenvalue": eigenvalue, "direction_re": direction_re, "direction_im": direction_im, "scale": scale,
            "value_bound": value_bound,
        }),
        Witness::Dual {
            z,
            inner_product,
            z_min_eig,
            gradient_min_eig,
        } => json!({
            "kind": "dual", "Z": matrix_json(z), "inner_product": inner_product, "z_min_eig": z_min_eig, "gradient_min_eig": gradient_min_eig,
        }),
    }
}

fn run_verify(file: &std::path::Path, as_json: bool) -> Result<String, CliError> {
    let v = input::read_json(file)?;
    let sys = input::system(input::field(&v, "system", "")?, "system")?;
    let supply = input::supply(input::field(&v, "supply", "")?, "supply")?;
    let verdict = verify(&sys, &supply, &KypSettings::default()).map_err(kyp_error)?;
    let out = verdict_json(&verdict);
    if as_json {
        return Ok(out.to_string());
    }
    Ok(match &verdict {
        Verdict::Dissipative(c) => format!(
            "dissipative: storage V(x) = xᵀPx, proved in floating point without the solver: λ_min(P) ≥ {:.6e}, λ_max(M(P)) ≤ {:.3e}{}\n",
            c.p_lower_bound,
            c.lmi_upper_bound,
            if c.correction > 0.0 { format!(" (for P + Δ with ‖Δ‖₂ ≤ {:.1e}, which makes PB = Ŝ exact)", c.correction) } else { String::new() }
        ),
        Verdict::DissipativeWithin(c) => format!(
            "dissipative within η = {:.3e}: proved only dV/dt ≤ w(u, y) + η(|x|² + |u|²) (λ_min(P) ≥ {:.6e}, λ_max(M(P)) ≤ η); the supply alone is not proved\n",
            c.eta, c.p_lower_bound
        ),
        Verdict::NotDissipative(Witness::Frequency { omega, eigenvalue, .. }) => {
            format!("not dissipative: the Popov matrix at ω = {omega} has the eigenvalue {eigenvalue:.6e} < 0\n")
        }
        Verdict::NotDissipative(Witness::Dual { inner_product, .. }) => {
            format!("not dissipative: a dual (Farkas) certificate Z ⪰ 0 with ⟨Z, M₀⟩ = {inner_product:.6e} > 0 rules out every P ⪰ 0\n")
        }
        Verdict::Inconclusive { reason, .. } => format!("inconclusive: {reason}\n"),
    })
}

/// The JSON fields of a certificate (`verify` and `index`).
fn certificate_json(c: &crate::kyp::Certificate) -> Value {
    json!({
        "P": matrix_json(&c.p), "p_min_eig": c.p_min_eig, "lmi_max_eig": c.lmi_max_eig,
        "p_lower_bound": c.p_lower_bound, "lmi_upper_bound": c.lmi_upper_bound,
        "formation_error": c.formation_error, "correction": c.correction, "eta": c.eta,
    })
}

/// The JSON contract of `verify`.
fn verdict_json(verdict: &Verdict) -> Value {
    let mut out = match verdict {
        Verdict::Dissipative(c) | Verdict::DissipativeWithin(c) => certificate_json(c),
        Verdict::NotDissipative(w) => {
            json!({"p_min_eig": Value::Null, "lmi_max_eig": Value::Null, "witness": witness_json(w)})
        }
        Verdict::Inconclusive {
            reason,
            p_min_eig,
            lmi_max_eig,
        } => {
            json!({"reason": reason.to_string(), "reason_kind": reason, "p_min_eig": p_min_eig, "lmi_max_eig": lmi_max_eig})
        }
    };
    out["verdict"] = json!(verdict.name());
    out
}

fn run_index(
    file: &std::path::Path,
    kind: Kind,
    center: Option<f64>,
    as_json: bool,
) -> Result<String, CliError> {
    let v = input::read_json(file)?;
    let sys = input::system(input::field(&v, "system", "")?, "system")?;
    let kind = match (kind, center) {
        (Kind::Conic, Some(c)) if c.is_finite() => IndexKind::Conic { center: c },
        (Kind::Conic, Some(_)) => return Err(CliError::Input("--center must be finite".into())),
        (Kind::Conic, None) => return Err(CliError::Input("--kind conic needs --center c".into())),
        (_, Some(_)) => return Err(CliError::Input("--center is only for --kind conic".into())),
        (Kind::Osp, None) => IndexKind::Osp,
        (Kind::Isp, None) => IndexKind::Isp,
        (Kind::L2, None) => IndexKind::L2Gain,
    };
    let answer = index(&sys, &kind, &KypSettings::default()).map_err(kyp_error)?;
    let out = index_json(&kind, &answer);
    if as_json {
        return Ok(out.to_string());
    }
    Ok(match &answer {
        IndexAnswer::Certified(b) => format!(
            "{}: [{}, {}], certified value {} ({} side, proved in floating point without the solver)\n",
            kind.name(),
            b.lower,
            if b.upper.is_finite() { b.upper.to_string() } else { "∞".to_string() },
            b.value,
            if b.certified_side == CertifiedSide::Lower { "lower" } else { "upper" }
        ),
        IndexAnswer::Within(b) => format!(
            "{}: about {} (frequency side {}), NOT certified: the best storage found at that value is proved only within η = {:.3e}, i.e. dV/dt ≤ w + η(|x|² + |u|²) (no exact certificate was found: the Popov function may be singular at some frequency for every value, or the storage is too ill-conditioned)\n",
            kind.name(),
            b.value,
            if b.certified_side == CertifiedSide::Lower { b.upper } else { b.lower },
            b.certificate.eta
        ),
        IndexAnswer::NoFiniteIndex(r) => format!("{}: no finite index: {r}\n", kind.name()),
    })
}

/// The JSON contract of `index`.
fn index_json(kind: &IndexKind, answer: &IndexAnswer) -> Value {
    match answer {
        IndexAnswer::Certified(b) | IndexAnswer::Within(b) => json!({
            "answer": if matches!(answer, IndexAnswer::Certified(_)) { "certified" } else { "within" },
            "kind": b.kind, "lower": finite_or_null(b.lower), "upper": finite_or_null(b.upper), "upper_is_infinite": b.upper.is_infinite(),
            "value": b.value, "certified_side": b.certified_side, "omega": finite_or_null(b.omega),
            "certificate": certificate_json(&b.certificate),
            "supply": {"Q": matrix_json(b.supply.q()), "S": matrix_json(b.supply.s()), "R": matrix_json(b.supply.r())},
        }),
        IndexAnswer::NoFiniteIndex(r) => json!({
            "answer": "no_finite_index", "kind": kind.name(), "lower": Value::Null, "upper": Value::Null, "value": Value::Null,
            "reason": r.to_string(), "reason_kind": r,
        }),
    }
}

//! `qsr-sched certify`: parse a user's scheduled design into a [`Design`], certify it through
//! the library ([`crate::certify`]: the bounds, Lemma 1, Theorems 1 and 2, and with `--check`
//! the exact dissipation checker), and print the report.

use serde_json::{json, Value};

use super::input::{field, matrix, numbers, only_fields, read_json, supply, system, time};
use super::limits::{
    MAX_CHECK_INTERVALS, MAX_CHECK_WORK, MAX_INTERVALS, MAX_POLY_COEFFS, MAX_SUBSYSTEMS,
};
use super::CliError;
use crate::certify::{
    certify, CertifyError, CertifyReport, CertifySettings, Design, DesignSubsystem, Structure,
    SupplySpec,
};
use crate::scheduling::{PolySchedule, SampledSchedule, Schedule};

/// Top-level fields of a `certify` file.
const TOP_FIELDS: &[&str] = &["times", "subsystems"];
/// Fields of one subsystem.
const SUBSYSTEM_FIELDS: &[&str] = &["system", "supply", "phi_u", "phi_y"];
/// Fields of a polynomial schedule.
const SCHEDULE_FIELDS: &[&str] = &["breaks", "pieces"];
/// Fields of a supply given by its structure.
const STRUCTURE_FIELDS: &[&str] = &["structure", "center"];

/// A schedule: an array of K matrices (piecewise constant on `times`), or
/// `{"breaks": [t_0..t_K], "pieces": [[C_0, C_1, ...], ...]}` (piecewise polynomial in t − t_k).
fn schedule(v: &Value, times: Option<&[f64]>, path: &str) -> Result<Schedule, CliError> {
    if let Some(obj) = v.as_object() {
        return poly_schedule(v, obj, path);
    }
    let arr = v.as_array().ok_or_else(|| CliError::Input(format!("{path} must be an array of K matrices (one per interval of times) or {{\"breaks\", \"pieces\"}}")))?;
    if arr.len() > MAX_INTERVALS {
        return Err(CliError::Input(format!(
            "{path} has {} matrices, more than the limit of {MAX_INTERVALS}",
            arr.len()
        )));
    }
    let times = times.ok_or_else(|| {
        CliError::Input(format!("{path} is sampled, so the file needs \"times\""))
    })?;
    let mats = arr
        .iter()
        .enumerate()
        .map(|(k, m)| matrix(m, &format!("{path}[{k}]")))
        .collect::<Result<Vec<_>, _>>()?;
    let named: Vec<(String, &nalgebra::DMatrix<f64>)> = mats
        .iter()
        .enumerate()
        .map(|(k, m)| (format!("{path}[{k}]"), m))
        .collect();
    same_square_shape(&named)?;
    if mats.len() + 1 != times.len() {
        return Err(CliError::Input(format!(
            "{path} has {} matrices but times has {} intervals (one matrix per interval)",
            mats.len(),
            times.len().saturating_sub(1)
        )));
    }
    let ss = SampledSchedule::new(times.to_vec(), mats)
        .map_err(|e| CliError::Input(format!("{path}: {e}")))?;
    Ok(Schedule::Sampled(ss))
}

/// `{"breaks": [t_0..t_K], "pieces": [[C_0, C_1, ...], ...]}`: a piecewise-polynomial schedule.
fn poly_schedule(
    v: &Value,
    obj: &serde_json::Map<String, Value>,
    path: &str,
) -> Result<Schedule, CliError> {
    only_fields(v, SCHEDULE_FIELDS, path)?;
    let breaks = numbers(
        field(v, "breaks", path)?,
        &format!("{path}.breaks"),
        MAX_INTERVALS + 1,
        time,
    )?;
    let pieces_v = obj
        .get("pieces")
        .and_then(|p| p.as_array())
        .ok_or_else(|| {
            CliError::Input(format!(
                "{path}.pieces must be an array (one list of coefficient matrices per interval)"
            ))
        })?;
    if pieces_v.len() > MAX_INTERVALS {
        return Err(CliError::Input(format!(
            "{path}.pieces has {} intervals, more than the limit of {MAX_INTERVALS}",
            pieces_v.len()
        )));
    }
    let mut pieces = Vec::new();
    for (k, p) in pieces_v.iter().enumerate() {
        let cs = p.as_array().ok_or_else(|| {
            CliError::Input(format!(
                "{path}.pieces[{k}] must be an array of coefficient matrices"
            ))
        })?;
        if cs.len() > MAX_POLY_COEFFS {
            return Err(CliError::Input(format!("{path}.pieces[{k}] has {} coefficients, more than the limit of {MAX_POLY_COEFFS} (degree {})", cs.len(), MAX_POLY_COEFFS - 1)));
        }
        pieces.push(
            cs.iter()
                .enumerate()
                .map(|(j, c)| matrix(c, &format!("{path}.pieces[{k}][{j}]")))
                .collect::<Result<Vec<_>, _>>()?,
        );
    }
    let flat: Vec<(String, &nalgebra::DMatrix<f64>)> = pieces
        .iter()
        .enumerate()
        .flat_map(|(k, cs)| {
            cs.iter()
                .enumerate()
                .map(move |(j, c)| (format!("{path}.pieces[{k}][{j}]"), c))
        })
        .collect();
    same_square_shape(&flat)?;
    if breaks.len() != pieces.len() + 1 {
        return Err(CliError::Input(format!("{path}.pieces has {} intervals but {path}.breaks has {} (needs one more break than pieces)", pieces.len(), breaks.len())));
    }
    let ps =
        PolySchedule::new(breaks, pieces).map_err(|e| CliError::Input(format!("{path}: {e}")))?;
    Ok(Schedule::Polynomial(ps))
}

/// Refuse up front a `--check` the user would not wait for: the checker takes a symmetric
/// eigen-decomposition of $J_k$, of size $n_x + k\,n_u$, for every $k \le K$.
fn check_work(n_x: usize, k: usize, n_u: usize) -> Result<(), CliError> {
    if k > MAX_CHECK_INTERVALS {
        return Err(CliError::Input(format!("times has {k} intervals: --check (whose work grows like K⁴) is limited to {MAX_CHECK_INTERVALS}; run without --check, or resample")));
    }
    let work: f64 = (1..=k).map(|j| ((n_x + j * n_u) as f64).powi(3)).sum();
    if work > MAX_CHECK_WORK {
        return Err(CliError::Input(format!(
            "--check would take about {:.0e} operations (K = {k} intervals, {n_x} states in all, {n_u} inputs), more than the limit of {MAX_CHECK_WORK:.0e} (about 15 s); run without --check, or resample on fewer intervals",
            work
        )));
    }
    Ok(())
}

/// Every matrix of a schedule is square, at least 1×1, and of the first one's size; the error
/// names the offending entry as the user wrote it.
fn same_square_shape(mats: &[(String, &nalgebra::DMatrix<f64>)]) -> Result<(), CliError> {
    let Some((first_name, first)) = mats.first() else {
        return Ok(());
    };
    let n = first.nrows();
    if n == 0 {
        return Err(CliError::Input(format!(
            "{first_name} must be a square matrix of at least 1×1"
        )));
    }
    for (name, m) in mats {
        if m.nrows() != n || m.ncols() != n {
            return Err(CliError::Input(format!(
                "{name} must be {n}×{n} (square, the size of {first_name}), got {}×{}",
                m.nrows(),
                m.ncols()
            )));
        }
    }
    Ok(())
}

/// A supply: `{"Q","S","R"}`, or `{"structure": "osp" | "isp" | "l2" | "conic", "center": c}`,
/// whose best certified triple the library finds from the subsystem's `system`.
fn subsystem_supply(v: &Value, path: &str) -> Result<SupplySpec, CliError> {
    let Some(structure) = v.as_object().and_then(|o| o.get("structure")) else {
        return Ok(SupplySpec::Given(supply(v, path)?));
    };
    only_fields(v, STRUCTURE_FIELDS, path)?;
    let name = structure.as_str().ok_or_else(|| {
        CliError::Input(format!(
            "{path}.structure must be one of osp, isp, l2, conic"
        ))
    })?;
    let structure = match name {
        "osp" => Structure::Osp,
        "isp" => Structure::Isp,
        "l2" => Structure::L2Gain,
        "conic" => Structure::Conic {
            center: super::input::number(field(v, "center", path)?, &format!("{path}.center"))?,
        },
        other => {
            return Err(CliError::Input(format!(
                "{path}.structure: unknown structure '{other}' (osp, isp, l2, conic)"
            )))
        }
    };
    Ok(SupplySpec::Find(structure))
}

/// The `certify` file as a [`Design`], every error naming the field the user wrote.
fn parse(v: &Value) -> Result<Design, CliError> {
    only_fields(v, TOP_FIELDS, "")?;
    let times = match v.as_object().and_then(|o| o.get("times")) {
        Some(tv) => Some(numbers(tv, "times", MAX_INTERVALS + 1, time)?),
        None => None,
    };
    let subs_v = field(v, "subsystems", "")?
        .as_array()
        .ok_or_else(|| CliError::Input("subsystems must be an array".into()))?;
    if subs_v.is_empty() {
        return Err(CliError::Input("subsystems must not be empty".into()));
    }
    if subs_v.len() > MAX_SUBSYSTEMS {
        return Err(CliError::Input(format!(
            "subsystems has {} entries, more than the limit of {MAX_SUBSYSTEMS}",
            subs_v.len()
        )));
    }
    let mut subsystems = Vec::with_capacity(subs_v.len());
    for (i, s) in subs_v.iter().enumerate() {
        let path = format!("subsystems[{i}]");
        only_fields(s, SUBSYSTEM_FIELDS, &path)?;
        let system = match s.as_object().and_then(|o| o.get("system")) {
            Some(sv) => Some(system(sv, &format!("{path}.system"))?),
            None => None,
        };
        let supply = subsystem_supply(field(s, "supply", &path)?, &format!("{path}.supply"))?;
        let sched = |name: &str| {
            schedule(
                field(s, name, &path)?,
                times.as_deref(),
                &format!("{path}.{name}"),
            )
        };
        let (phi_u, phi_y) = (sched("phi_u")?, sched("phi_y")?);
        subsystems.push(DesignSubsystem {
            system,
            supply,
            phi_u,
            phi_y,
        });
    }
    Ok(Design::new(subsystems))
}

/// Refuse up front (before any KYP solve) a `--check` beyond the work limit, when the check
/// can run at all (every system given, every schedule sampled); otherwise the library says
/// what is missing.
fn check_limits(design: &Design) -> Result<(), CliError> {
    let mut n_x = 0;
    for d in &design.subsystems {
        match (&d.system, &d.phi_u) {
            (Some(sys), Schedule::Sampled(_)) => n_x += sys.n_x(),
            _ => return Ok(()),
        }
    }
    if let Some(Schedule::Sampled(pu)) = design.subsystems.first().map(|d| &d.phi_u) {
        check_work(n_x, pu.intervals(), pu.n())?;
    }
    Ok(())
}

/// Bad input (exit 2) unless the exact checker itself failed (exit 1).
fn certify_error(e: CertifyError) -> CliError {
    if e.is_input() {
        CliError::Input(e.to_string())
    } else {
        CliError::Internal(e.to_string())
    }
}

/// Run `certify`: parse the file into a [`Design`], certify it through the library, print the
/// report; `check_dynamics` adds the exact checker.
pub(crate) fn run(
    file: &std::path::Path,
    check_dynamics: bool,
    as_json: bool,
) -> Result<String, CliError> {
    let design = parse(&read_json(file)?)?;
    if check_dynamics {
        check_limits(&design)?;
    }
    let settings = CertifySettings {
        check: check_dynamics,
        ..CertifySettings::default()
    };
    let report = certify(&design, &settings).map_err(certify_error)?;
    if as_json {
        return serde_json::to_string(&report)
            .map_err(|e| CliError::Internal(format!("cannot serialize the report: {e}")));
    }
    Ok(text(&report))
}

/// A matrix as JSON rows (the text output prints matrices as in the JSON).
fn mat(m: &nalgebra::DMatrix<f64>) -> Value {
    super::matrix_json(m)
}

/// A list of numbers as in the JSON output.
fn list(v: &[f64]) -> Value {
    json!(v)
}

/// The text output of `certify`.
fn text(r: &CertifyReport) -> String {
    let mut s = String::new();
    for f in &r.found_supplies {
        s.push_str(&format!(
            "subsystem {}: certified {} index {} (bracket [{}, {}])\n",
            f.subsystem,
            f.structure.name(),
            f.value,
            f.lower,
            f.upper
        ));
    }
    let b = &r.bounds;
    s.push_str(&format!(
        "bounds: σ̄_y,i = {}, σ̄_u,i = {}, ν̄_u,i = {}, σ̄_Ψ = {:.6}\n",
        list(&b.sigma_bar_y),
        list(&b.sigma_bar_u),
        list(&b.nu_bar_u),
        b.sigma_bar_psi
    ));
    for (name, applies, failed, concl) in [
        (
            "Theorem 1",
            r.theorem1.applies,
            &r.theorem1.failed,
            &r.theorem1.conclusion,
        ),
        (
            "Theorem 2",
            r.theorem2.applies,
            &r.theorem2.failed,
            &r.theorem2.conclusion,
        ),
    ] {
        match concl {
            Some(c) if applies => s.push_str(&format!(
                "{name}: applies; Q = {}, S = {}, R = {}\n",
                mat(c.q()),
                mat(c.s()),
                mat(c.r())
            )),
            _ => s.push_str(&format!(
                "{name}: does not apply; failed hypotheses: {}\n",
                failed
                    .iter()
                    .map(ToString::to_string)
                    .collect::<Vec<_>>()
                    .join("; ")
            )),
        }
    }
    for (k, c) in [
        ("theorem1", &r.check.theorem1),
        ("theorem2", &r.check.theorem2),
    ] {
        if let Some(c) = c {
            s.push_str(&format!(
                "exact check of {k}: λ_min(J)/scale = {:.3e}, holds = {}\n",
                c.lambda_min, c.holds
            ));
        }
    }
    s
}

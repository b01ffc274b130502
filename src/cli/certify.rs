//! `qsr-sched certify`: the bounds, Lemma 1, Theorems 1 and 2 for a user's scheduled design, and
//! (with `--check`) the exact dissipation checker on the LTI subsystems.

use serde_json::{json, Value};

use super::input::{field, matrix, read_json, supply, system};
use super::CliError;
use crate::checker::{check, CheckerSettings, LtiSubsystem, ScheduledLti};
use crate::kyp::{verify, KypSettings, Verdict};
use crate::scheduling::{SampledSchedule, Schedule};
use crate::theorems::{lemma1, theorem1, theorem2, NuReading, ScheduledSubsystem, TheoremSettings};

struct Parsed {
    subs: Vec<ScheduledSubsystem>,
    systems: Vec<Option<crate::lti::StateSpace>>,
    phi_u: Vec<SampledSchedule>,
    phi_y: Vec<SampledSchedule>,
}

fn schedule(v: &Value, times: &[f64], path: &str) -> Result<SampledSchedule, CliError> {
    let arr = v.as_array().ok_or_else(|| CliError::Input(format!("{path} must be an array of K matrices, one per interval")))?;
    let mats = arr.iter().enumerate().map(|(k, m)| matrix(m, &format!("{path}[{k}]"))).collect::<Result<Vec<_>, _>>()?;
    SampledSchedule::new(times.to_vec(), mats).map_err(|e| CliError::Input(format!("{path}: {e}")))
}

fn parse(v: &Value) -> Result<Parsed, CliError> {
    let times_v = field(v, "times", "")?.as_array().ok_or_else(|| CliError::Input("times must be an array of numbers".into()))?;
    let times = times_v.iter().enumerate().map(|(k, t)| super::input::number(t, &format!("times[{k}]"))).collect::<Result<Vec<_>, _>>()?;
    let subs_v = field(v, "subsystems", "")?.as_array().ok_or_else(|| CliError::Input("subsystems must be an array".into()))?;
    if subs_v.is_empty() {
        return Err(CliError::Input("subsystems must not be empty".into()));
    }
    let mut p = Parsed { subs: Vec::new(), systems: Vec::new(), phi_u: Vec::new(), phi_y: Vec::new() };
    for (i, s) in subs_v.iter().enumerate() {
        let path = format!("subsystems[{i}]");
        let sup = supply(field(s, "supply", &path)?, &format!("{path}.supply"))?;
        let sys = match s.as_object().and_then(|o| o.get("system")) {
            Some(sv) => Some(system(sv, &format!("{path}.system"))?),
            None => None,
        };
        let pu = schedule(field(s, "phi_u", &path)?, &times, &format!("{path}.phi_u"))?;
        let py = schedule(field(s, "phi_y", &path)?, &times, &format!("{path}.phi_y"))?;
        p.subs.push(ScheduledSubsystem { supply: sup, phi_u: Schedule::Sampled(pu.clone()), phi_y: Schedule::Sampled(py.clone()) });
        p.systems.push(sys);
        p.phi_u.push(pu);
        p.phi_y.push(py);
    }
    Ok(p)
}

fn mat(m: &nalgebra::DMatrix<f64>) -> Value {
    super::matrix_json(m)
}

fn supply_json(s: &Option<crate::supply::SupplyRate>) -> Value {
    match s {
        Some(s) => json!({"Q": mat(s.q()), "S": mat(s.s()), "R": mat(s.r())}),
        None => Value::Null,
    }
}

/// Run `certify`; `check_dynamics` adds the exact checker.
pub(crate) fn run(file: &std::path::Path, check_dynamics: bool, as_json: bool) -> Result<String, CliError> {
    let v = read_json(file)?;
    let p = parse(&v)?;
    let st = TheoremSettings::default();
    let terr = |e: crate::theorems::TheoremError| CliError::Input(e.to_string());
    let l1: Vec<_> = p.subs.iter().enumerate().map(|(i, s)| lemma1(s, i, &st)).collect::<Result<_, _>>().map_err(terr)?;
    let t1 = theorem1(&p.subs, NuReading::InducedLowerBound, &st).map_err(terr)?;
    let t2 = theorem2(&p.subs, &st).map_err(terr)?;

    let mut checks = json!({});
    if check_dynamics {
        if p.systems.iter().any(|s| s.is_none()) {
            return Err(CliError::Input("--check needs a \"system\" for every subsystem".into()));
        }
        let mut lti = Vec::new();
        for (i, (sys, sub)) in p.systems.iter().zip(&p.subs).enumerate() {
            let sys = sys.as_ref().expect("checked above");
            match verify(sys, &sub.supply, &KypSettings::default()).map_err(|e| CliError::Input(format!("subsystems[{i}]: {e}")))? {
                Verdict::Dissipative(c) => lti.push(LtiSubsystem { system: sys.clone(), storage: c.p }),
                other => return Err(CliError::Input(format!("subsystems[{i}].system is not certified dissipative with its supply ({}): the theorems' hypotheses fail", other.name()))),
            }
        }
        let plant = ScheduledLti::new(lti, p.phi_u.clone(), p.phi_y.clone()).map_err(|e| CliError::Input(e.to_string()))?;
        for (name, concl, w) in [("theorem1", &t1.conclusion, &t1.storage_weights), ("theorem2", &t2.conclusion, &t2.storage_weights)] {
            if let (Some(c), Some(w)) = (concl, w) {
                let rep = check(&plant, c, w, &CheckerSettings::default()).map_err(|e| CliError::Internal(e.to_string()))?;
                checks[name] = json!({"lambda_min": rep.min_relative, "holds": rep.holds, "worst_horizon": rep.worst_horizon, "tolerance": rep.tolerance, "witness": rep.witness.as_ref().map(|w| json!({"horizon": w.horizon, "exact_value": w.exact_value, "replay_value": w.replay_value, "confirmed": w.confirmed}))});
            }
        }
    }
    let out = json!({
        "bounds": {
            "sigma_bar_y": l1.iter().map(|l| l.sigma_bar_y.value).collect::<Vec<_>>(),
            "sigma_bar_u": l1.iter().map(|l| l.sigma_bar_u.value).collect::<Vec<_>>(),
            "nu_bar_u": l1.iter().map(|l| l.nu_bar_u.value).collect::<Vec<_>>(),
            "sigma_bar_psi": t2.lemma2.sigma_bar_psi.value,
            "sigma_bar_u_sum": t2.lemma3.sigma_bar_u.value,
            "nu_bar_u_sum": t2.lemma3.nu_bar_u.value,
            "exact": l1.iter().all(|l| l.sigma_bar_y.exact && l.sigma_bar_u.exact && l.nu_bar_u.exact),
        },
        "lemma1": l1.iter().map(|l| json!({"applies": l.applies, "failed": l.failed, "epsilon": l.epsilon, "delta": l.delta, "storage_weights": l.storage_weights, "conclusion": supply_json(&l.conclusion)})).collect::<Vec<_>>(),
        "theorem1": {"applies": t1.applies, "failed": t1.failed, "Q": t1.conclusion.as_ref().map(|c| mat(c.q())), "S": t1.conclusion.as_ref().map(|c| mat(c.s())), "R": t1.conclusion.as_ref().map(|c| mat(c.r())),
                     "storage_weights": t1.storage_weights, "epsilon_min": t1.epsilon_min, "delta_bar": t1.delta_bar, "delta_hat": t1.delta_hat, "nu_s_bar": t1.nu_s_bar},
        "theorem2": {"applies": t2.applies, "failed": t2.failed, "Q": t2.conclusion.as_ref().map(|c| mat(c.q())), "S": t2.conclusion.as_ref().map(|c| mat(c.s())), "R": t2.conclusion.as_ref().map(|c| mat(c.r())),
                     "storage_weights": t2.storage_weights, "epsilon": t2.lemma2.epsilon, "delta": t2.lemma3.delta},
        "check": checks,
    });
    if as_json {
        return Ok(out.to_string());
    }
    let mut s = String::new();
    s.push_str(&format!("bounds: σ̄_y,i = {}, σ̄_u,i = {}, ν̄_u,i = {}, σ̄_Ψ = {:.6}\n", out["bounds"]["sigma_bar_y"], out["bounds"]["sigma_bar_u"], out["bounds"]["nu_bar_u"], t2.lemma2.sigma_bar_psi.value));
    for (name, applies, failed, concl) in [("Theorem 1", t1.applies, &t1.failed, &t1.conclusion), ("Theorem 2", t2.applies, &t2.failed, &t2.conclusion)] {
        if applies {
            let c = concl.as_ref().expect("applies");
            s.push_str(&format!("{name}: applies; Q = {}, S = {}, R = {}\n", mat(c.q()), mat(c.s()), mat(c.r())));
        } else {
            s.push_str(&format!("{name}: does not apply; failed hypotheses: {}\n", failed.join("; ")));
        }
    }
    if let Some(obj) = out["check"].as_object() {
        for (k, v) in obj {
            s.push_str(&format!("exact check of {k}: λ_min(J)/scale = {:.3e}, holds = {}\n", v["lambda_min"].as_f64().unwrap_or(f64::NAN), v["holds"]));
        }
    }
    Ok(s)
}

//! The whole robot example of Section VI (`sec:simulation`) as one function:
//! synthesis (`eqn:SDP_with_R_eq_0`) → subcontroller certificates (`eqn:QSR_LMI_Lemma`) →
//! scheduling matrices (`eqn:scheduling_matrices_after_svd`, `eqn:matrix_scheduling_signals`)
//! → Theorem 2 (`theorem:2`) and the stability condition (`eqn:QSR_Stability_Theorem`) →
//! closed-loop simulations → Table III (`tab:RMS_error`) → the dissipation inequality checked
//! along each simulated run → figures.
//!
//! **Configurations.** The four of [`Configuration`]. A configuration whose simulation fails is
//! reported with the error (naming the configuration and the time), never as a table row.
//!
//! **Dissipation along a run.** The scheduled controller has input $v = \dot\theta_d - \dot q$
//! and output $\bar u = \sum_i\Phi_{y,i}K_ix_i$. Theorem 2 claims
//! $\tilde V(t) - \tilde V(0) \le \int_0^t \bar u^\top Q\bar u + 2\bar u^\top Sv + v^\top Rv\,d\tau$
//! with $\tilde V = \sum_i x_i^\top P_ix_i$ (the unscheduled controller: its own
//! $(Q_{c,3}, S_c, 0)$ and $x_3^\top P_3x_3$). The supply integral is computed by
//! [`SupplyRate::supply_integral`] with piecewise-linear interpolation of the 1 ms samples,
//! the storage exactly at the samples; the report gives
//! $\min_t[W(t) - (\tilde V(t) - \tilde V(0))]$ divided by
//! $\max_t\tilde V(t) + \max_t|W(t)|$. Quadrature and integrator errors make tiny negative
//! values possible even for a true inequality: [`DISSIPATION_RTOL`] bounds them.
//!
//! **Frozen final point.** For $t > 9$ every schedule is constant; the loop linearized about
//! $q = \theta_d(t_4)$, $\dot q = 0$, $x_i = 0$ (true parameters, $f_{\rm non}$ has zero Jacobian
//! at $\dot q = 0$) is reported by its spectral abscissa: a positive value explains a run that
//! diverges after $t = 9$.

mod report;
mod runs;

pub use report::{
    FinalPointLinearization, MarginEntry, RmsEntry, RmsRow, RobotReport, RunStats, SynthesisEntry,
    TableRow, PUBLISHED_TABLE_III,
};
pub use runs::dissipation_margin;

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use nalgebra::DMatrix;

use super::certificates::{
    self, CommutationReport, LinearSchedule, ScheduledConfiguration, StabilityReport,
    Theorem2Report,
};
use super::closed_loop::{ScheduledSubcontroller, SimulationConfig};
use super::configuration::{Configuration, UNSCHEDULED_SUBCONTROLLER};
use super::linearization::paper_designs;
use super::synthesis::{synthesize_all, QcBound, SynthesizedSubcontroller};
use super::RobotError;
use crate::kyp::KypSettings;
use crate::lmi::LmiSettings;
use crate::supply::SupplyRate;
use crate::theorems::TheoremSettings;
use report::{published_for, published_rows};
use runs::{final_point_abscissa, scheduled, simulate_all, trapezoid_abs, write_figures, Run};

pub use crate::tolerance::ROBOT_DISSIPATION_RTOL as DISSIPATION_RTOL;

/// The four simulated configurations, in report order.
pub const CONFIGURATIONS: [Configuration; 4] = Configuration::ALL;

/// Options of [`run`].
#[derive(Debug, Clone)]
pub struct PipelineOptions {
    /// Bound on $Q_{c,i}$ in the synthesis SDP.
    pub qc_bound: QcBound,
    /// Solver settings of the synthesis SDP.
    pub lmi: LmiSettings,
    /// Settings of the independent KYP verification.
    pub kyp: KypSettings,
    /// Settings of Theorem 2.
    pub theorem: TheoremSettings,
    /// Simulation set-up.
    pub simulation: SimulationConfig,
    /// Directory for the SVG figures (none: no figures).
    pub figures_dir: Option<PathBuf>,
    /// Run the four simulations on separate threads.
    pub parallel: bool,
}

impl Default for PipelineOptions {
    fn default() -> Self {
        Self {
            qc_bound: QcBound::Published,
            lmi: LmiSettings::default(),
            kyp: KypSettings::default(),
            theorem: TheoremSettings::default(),
            simulation: SimulationConfig::paper(),
            figures_dir: None,
            parallel: true,
        }
    }
}

/// What the certificates say about each configuration, and the schedules the simulations use.
struct Certified {
    /// Unit-signal matrices per scheduled configuration.
    lins: BTreeMap<ScheduledConfiguration, Vec<LinearSchedule>>,
    pseudo: BTreeMap<Configuration, CommutationReport>,
    theorem2: BTreeMap<Configuration, Theorem2Report>,
    stability: Vec<StabilityReport>,
    /// The unscheduled subcontroller's own triple $(Q_{c,3}, S_c, 0)$.
    own: SupplyRate,
    /// `own` is certified by the subcontroller's KYP check.
    own_certified: bool,
}

/// The Table III row, dissipation margin and integrator work of the runs.
#[derive(Default)]
struct Measured {
    rms: BTreeMap<Configuration, RmsEntry>,
    table_iii: Vec<TableRow>,
    margins: BTreeMap<Configuration, MarginEntry>,
    stats: Vec<RunStats>,
}

/// Run the pipeline.
///
/// # Errors
/// [`RobotError`] from the synthesis SDP, the certificate and theorem layers, the dissipation
/// margin of a completed run, or the figures; a failed simulation is not an error (it is
/// reported in its configuration's entries).
pub fn run(options: &PipelineOptions) -> Result<RobotReport, RobotError> {
    let start = Instant::now();
    let designs = paper_designs()?;
    let synth = synthesize_all(&designs, options.qc_bound, &options.lmi)?;
    let synthesis = synthesis_entries(&synth, &options.kyp)?;
    let certified = certify_configurations(&synth, &synthesis, &options.theorem)?;
    let sim = &options.simulation;
    let sets = controller_sets(&synth, &certified.lins)?;
    let runs = simulate_all(&sets, sim, options.parallel);
    let measured = measure_runs(&runs, &synth, &certified)?;
    let final_point_linearization = final_points(sim, &synth, &certified.lins);
    let figures = write_figures(options, &runs, sim)?;
    Ok(RobotReport {
        rms: measured.rms,
        table_iii: measured.table_iii,
        pseudo_commutation_residual: certified.pseudo,
        theorem2: certified.theorem2,
        stability: certified.stability,
        dissipation_margin: measured.margins,
        published: published_rows(),
        synthesis,
        final_point_linearization,
        runs: measured.stats,
        figures,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// The synthesis results and certificate checks of each subcontroller.
fn synthesis_entries(
    synth: &[SynthesizedSubcontroller],
    kyp: &KypSettings,
) -> Result<Vec<SynthesisEntry>, RobotError> {
    synth
        .iter()
        .map(|s| {
            let certificate = certificates::certify_subcontroller(s, kyp)?;
            Ok(SynthesisEntry {
                index: s.index,
                qc_bound: s.qc_bound,
                qc_eigenvalues: s.qc_eigenvalues.clone(),
                qc_negative_definite: s.qc_negative_definite,
                p_min_eig: s.p_min_eig,
                p_max_eig: crate::linalg::lambda_max(&s.p),
                synthesis_lmi_max_eig: s.lmi_max_eig,
                status: s.status,
                iterations: s.iterations,
                certificate,
            })
        })
        .collect()
}

/// Pseudo-commutation, Theorem 2 and the stability condition of every configuration.
fn certify_configurations(
    synth: &[SynthesizedSubcontroller],
    synthesis: &[SynthesisEntry],
    theorem: &TheoremSettings,
) -> Result<Certified, RobotError> {
    let g3 = &synth[UNSCHEDULED_SUBCONTROLLER];
    // Unscheduled: the subcontroller's own triple (Q_c3, S_c, 0), certified by its KYP check.
    let own = SupplyRate::new(g3.qc.clone(), g3.sc.clone(), DMatrix::zeros(3, 3)).map_err(|e| {
        RobotError::Pipeline {
            step: "supply of subcontroller 3".into(),
            reason: e.to_string(),
        }
    })?;
    let own_certified = synthesis[UNSCHEDULED_SUBCONTROLLER]
        .certificate
        .synthesis_p_accepted;
    let mut c = Certified {
        lins: BTreeMap::new(),
        pseudo: BTreeMap::new(),
        theorem2: BTreeMap::new(),
        stability: vec![certificates::stability_report(
            Configuration::Unscheduled,
            &own,
            own_certified,
        )],
        own,
        own_certified,
    };
    for config in ScheduledConfiguration::ALL {
        let lin = certificates::linear_schedules(config)?;
        let key = Configuration::from(config);
        c.pseudo
            .insert(key, certificates::commutation_report(config, &lin)?);
        let t2 = certificates::theorem2_report(config, synth, &lin, theorem)?;
        c.stability.push(certificates::stability_report(
            key,
            &t2.supply()?,
            t2.applies,
        ));
        c.theorem2.insert(key, t2);
        c.lins.insert(config, lin);
    }
    Ok(c)
}

/// The subcontrollers each configuration simulates, in report order.
fn controller_sets(
    synth: &[SynthesizedSubcontroller],
    lins: &BTreeMap<ScheduledConfiguration, Vec<LinearSchedule>>,
) -> Result<Vec<(Configuration, Vec<ScheduledSubcontroller<'static>>)>, RobotError> {
    Configuration::ALL
        .iter()
        .map(|&c| {
            let controllers = match c.scheduled() {
                None => vec![ScheduledSubcontroller::unscheduled(
                    synth[UNSCHEDULED_SUBCONTROLLER].subcontroller()?,
                )],
                Some(sc) => scheduled(synth, &lins[&sc])?,
            };
            Ok((c, controllers))
        })
        .collect()
}

/// Table III rows, dissipation margins and integrator work of every run.
fn measure_runs(
    runs: &[Run],
    synth: &[SynthesizedSubcontroller],
    certified: &Certified,
) -> Result<Measured, RobotError> {
    let mut m = Measured::default();
    for r in runs {
        let (certified_supply, supply, ps): (bool, SupplyRate, Vec<&DMatrix<f64>>) =
            match r.name.scheduled() {
                None => (
                    certified.own_certified,
                    certified.own.clone(),
                    vec![&synth[UNSCHEDULED_SUBCONTROLLER].p],
                ),
                Some(_) => {
                    let t2 = &certified.theorem2[&r.name];
                    (
                        t2.applies,
                        t2.supply()?,
                        synth.iter().map(|s| &s.p).collect(),
                    )
                }
            };
        match &r.result {
            Ok(res) => {
                let margin = dissipation_margin(res, &supply, &ps)?;
                m.add_completed(r, res, certified_supply, margin);
            }
            Err(e) => m.add_failed(r.name, certified_supply, e),
        }
    }
    Ok(m)
}

impl Measured {
    /// A completed run: its RMS row beside the published one, torque integrals, its
    /// dissipation margin `(worst, time, scale, final)` and its integrator work.
    fn add_completed(
        &mut self,
        r: &Run,
        res: &super::closed_loop::ClosedLoopResult,
        certified: bool,
        (worst, t, scale, last): (f64, f64, f64, f64),
    ) {
        let published = published_for(r.name);
        self.stats.push(RunStats {
            configuration: r.name,
            nfev: res.stats.nfev,
            accepted: res.stats.n_accepted,
            rejected: res.stats.n_rejected,
            seconds: r.seconds,
        });
        let row = RmsRow::from_array(res.rms.table_row());
        self.rms.insert(r.name, RmsEntry::Ok(row));
        let rel = RmsRow::from_array(std::array::from_fn(|j| {
            (row.to_array()[j] - published.to_array()[j]) / published.to_array()[j]
        }));
        let tau = [
            trapezoid_abs(&res.t, |k| res.tau[k][1]),
            trapezoid_abs(&res.t, |k| res.tau[k][2]),
        ];
        self.table_iii.push(TableRow {
            configuration: r.name,
            recomputed: Some(row),
            published: Some(published),
            relative_difference: Some(rel),
            torque_integrals: Some(tau),
        });
        let relm = worst / scale;
        self.margins.insert(
            r.name,
            MarginEntry {
                configuration: r.name,
                certified,
                worst_margin: Some(worst),
                worst_time: Some(t),
                scale: Some(scale),
                relative_margin: Some(relm),
                holds: Some(relm >= -DISSIPATION_RTOL),
                final_relative_margin: Some(last / scale),
                error: None,
            },
        );
    }

    /// A failed run: the error in place of its row and margin.
    fn add_failed(&mut self, name: Configuration, certified: bool, e: &RobotError) {
        self.rms.insert(
            name,
            RmsEntry::Failed {
                error: e.to_string(),
            },
        );
        self.table_iii.push(TableRow {
            configuration: name,
            recomputed: None,
            published: Some(published_for(name)),
            relative_difference: None,
            torque_integrals: None,
        });
        self.margins.insert(
            name,
            MarginEntry {
                configuration: name,
                certified,
                worst_margin: None,
                worst_time: None,
                scale: None,
                relative_margin: None,
                holds: None,
                final_relative_margin: None,
                error: Some(e.to_string()),
            },
        );
    }
}

/// The frozen final-point linearization of every configuration.
fn final_points(
    sim: &SimulationConfig,
    synth: &[SynthesizedSubcontroller],
    lins: &BTreeMap<ScheduledConfiguration, Vec<LinearSchedule>>,
) -> Vec<FinalPointLinearization> {
    let refs: Vec<&SynthesizedSubcontroller> = synth.iter().collect();
    Configuration::ALL
        .iter()
        .map(|&c| FinalPointLinearization {
            configuration: c,
            spectral_abscissa: match c.scheduled() {
                None => final_point_abscissa(sim, &[&synth[UNSCHEDULED_SUBCONTROLLER]], None),
                Some(sc) => final_point_abscissa(sim, &refs, Some(&lins[&sc])),
            },
        })
        .collect()
}

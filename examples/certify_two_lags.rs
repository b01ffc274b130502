// The README's two-lag design (examples/two_lags_scheduled.json) certified through the library,
// with Theorem 2 and the exact check: the numbers `qsr-sched certify --check` prints.
use nalgebra::DMatrix;
use qsr_sched::certify::DesignSubsystem;
use qsr_sched::scheduling::SampledSchedule;
use qsr_sched::{certify, CertifySettings, Design, StateSpace, SupplyRate};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let m = |x: f64| DMatrix::from_element(1, 1, x);
    let lag = |a, b| StateSpace::new(m(a), m(b), m(1.0), m(0.0)); // b/(s - a)
    let s = |v: [f64; 3]| SampledSchedule::scalar(vec![0.0, 1.0, 2.0, 3.0], &v, 1);
    let (up, down) = (s([1.0, 0.5, 0.0])?, s([0.0, 0.5, 1.0])?);
    let osp = SupplyRate::osp(1, 1.0)?; // Q = -1, S = 1/2, R = 0
    let design = Design::new(vec![
        DesignSubsystem::new(lag(-1.0, 1.0)?, osp.clone(), up.clone(), up),
        DesignSubsystem::new(lag(-2.0, 2.0)?, osp, down.clone(), down),
    ]);
    let report = certify(&design, &CertifySettings::default().with_check(true))?;
    let t2 = &report.theorem2;
    println!("Theorem 2 applies: {}, ε = {}", t2.applies, t2.epsilon);
    println!("exact check of Theorem 2: {:?}", report.check.theorem2);
    Ok(())
}

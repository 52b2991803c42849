//! `OptimizerOptions::cancel` in 3D: a raised flag stops either method between
//! iterations with `SpatialOptimizeError::Cancelled`; a flag never raised changes nothing.

use bilevel_opt::spatial::{
    SpatialGrasp, SpatialOptimizeError, SpatialProblem, SpatialReach, SpatialTask, optimize_spatial,
};
use bilevel_opt::{CancelFlag, Method, OptimizerOptions};
use muscle_energy::spatial::{Preset, SpatialEnergy};
use rod_kinematics::spatial::SpatialArm;
use std::time::{Duration, Instant};

fn problem() -> SpatialProblem {
    let arm = SpatialArm { elements: 30, ..SpatialArm::coomm() };
    let energy = SpatialEnergy::preset_on(Preset::Coomm, arm).unwrap();
    SpatialProblem::new(energy, SpatialReach::paper([0.05, 0.1, -0.06]).unwrap()).unwrap()
}

#[test]
fn a_flag_never_raised_leaves_the_3d_optimum_unchanged() {
    let p = problem();
    let plain = optimize_spatial(&p, &OptimizerOptions::default()).unwrap();
    let options = OptimizerOptions { cancel: Some(CancelFlag::default()), ..Default::default() };
    let flagged = optimize_spatial(&p, &options).unwrap();
    assert_eq!(plain.activations.as_slice(), flagged.activations.as_slice());
    assert_eq!(plain.report.iterations, flagged.report.iterations);
}

#[test]
fn a_flag_raised_during_the_3d_optimisation_stops_either_method_with_cancelled() {
    // COOMM's grasp at N = 100 takes Newton ~0.5 s (186 iterations); the reach at N = 30
    // with the paper's step would take forward–backward hours.
    let grasp = SpatialProblem::new(
        SpatialEnergy::preset(Preset::Coomm),
        SpatialGrasp::new(SpatialGrasp::coomm_cylinder()).unwrap(),
    )
    .unwrap();
    stops_with_cancelled(&grasp, Method::ProjectedNewton);
    stops_with_cancelled(&problem(), Method::ForwardBackward);
    // Raised before it starts: no iteration is taken.
    let p = problem();
    let flag = CancelFlag::default();
    flag.cancel();
    for method in [Method::ProjectedNewton, Method::ForwardBackward] {
        let options =
            OptimizerOptions { cancel: Some(flag.clone()), ..OptimizerOptions::new(method) };
        let result = optimize_spatial(&p, &options);
        assert!(matches!(result, Err(SpatialOptimizeError::Cancelled)), "{method}: {result:?}");
    }
}

/// Raises the flag 20 ms into `method` on `p`: it must stop with `Cancelled` within
/// 200 ms of the flag.
fn stops_with_cancelled<T: SpatialTask>(p: &SpatialProblem<T>, method: Method) {
    {
        let flag = CancelFlag::default();
        let options = OptimizerOptions {
            cancel: Some(flag.clone()),
            max_iterations: 100_000_000,
            tolerance: 1e-14,
            ..OptimizerOptions::new(method)
        };
        let raiser = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(20));
            flag.cancel();
            Instant::now()
        });
        let result = optimize_spatial(p, &options);
        let stopped = Instant::now();
        let raised = raiser.join().unwrap();
        assert!(matches!(result, Err(SpatialOptimizeError::Cancelled)), "{method}: {result:?}");
        let late = stopped.saturating_duration_since(raised);
        assert!(late < Duration::from_millis(200), "{method}: stopped {late:?} after the flag");
    }
}

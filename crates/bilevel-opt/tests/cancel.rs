//! `OptimizerOptions::cancel`: a raised flag stops either method between iterations with
//! `OptimizeError::Cancelled`; a flag never raised changes nothing.

use bilevel_opt::{CancelFlag, Method, OptimizeError, OptimizerOptions, Problem, Reach, optimize};
use std::time::{Duration, Instant};
use test_support::energy;

fn problem() -> Problem {
    Problem::new(energy(20), Reach::new([0.12, 0.14], 1e3).unwrap()).unwrap()
}

#[test]
fn a_flag_never_raised_leaves_the_optimum_unchanged() {
    let p = problem();
    let plain = optimize(&p, &OptimizerOptions::default()).unwrap();
    let options = OptimizerOptions { cancel: Some(CancelFlag::default()), ..Default::default() };
    let flagged = optimize(&p, &options).unwrap();
    assert_eq!(plain.activations.as_slice(), flagged.activations.as_slice());
    assert_eq!(plain.report.iterations, flagged.report.iterations);
}

#[test]
fn a_flag_raised_during_the_optimisation_stops_either_method_with_cancelled() {
    let p = problem();
    for method in [Method::ProjectedNewton, Method::ForwardBackward] {
        // Forward–backward at the paper's step would run its 10^8 iterations for hours.
        let flag = CancelFlag::default();
        let options = OptimizerOptions {
            cancel: Some(flag.clone()),
            max_iterations: 100_000_000,
            tolerance: 1e-14,
            ..OptimizerOptions::new(method)
        };
        let raiser = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(100));
            flag.cancel();
            Instant::now()
        });
        let result = optimize(&p, &options);
        let stopped = Instant::now();
        let raised = raiser.join().unwrap();
        match result {
            Err(OptimizeError::Cancelled) => {}
            Err(e) => panic!("{method}: {e}"),
            // Newton may converge as far as it can before the flag is raised.
            Ok(s) => assert!(method == Method::ProjectedNewton, "{method}: {:?}", s.report),
        }
        if method == Method::ForwardBackward {
            let late = stopped.saturating_duration_since(raised);
            assert!(late < Duration::from_millis(200), "stopped {late:?} after the flag");
        }
    }
    // Raised before it starts: no iteration is taken.
    let flag = CancelFlag::default();
    flag.cancel();
    for method in [Method::ProjectedNewton, Method::ForwardBackward] {
        let options =
            OptimizerOptions { cancel: Some(flag.clone()), ..OptimizerOptions::new(method) };
        assert!(matches!(optimize(&p, &options), Err(OptimizeError::Cancelled)), "{method}");
    }
}

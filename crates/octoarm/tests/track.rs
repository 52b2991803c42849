//! Feedback beyond the paper: re-planning the reach at 20 Hz while the arm moves tracks a
//! target going round a circle, holds a still target exactly, and never lets `H` rise
//! between two re-plans (Proposition 2 per constant interval).

use octoarm::Scenario;
use octoarm::run::{RunOptions, Silent, TrackReport, track};

/// The default track scenario on a coarser arm (N = 50, Δt = 1e-4 s) with `lead` (s).
fn run(lead: f64) -> TrackReport {
    let text = format!(
        "[arm]\nelements = 50\n[task]\nkind = \"track\"\nlead = {lead}\n[simulation]\ndt = 1e-4\nfinal_time = 8.0\nrecord_fps = 200.0\n"
    );
    let scenario = Scenario::parse(&text, "track-test.toml".as_ref()).unwrap();
    track(&scenario, &RunOptions::default(), &mut Silent).unwrap()
}

/// Observed (N = 50): 9.08 mm mean, 17.0 mm worst while the target moves at 31 mm/s
/// (13.6 mm mean without the lead); 1.1e-6 m worst once it holds still.
#[test]
fn replanning_at_20_hz_tracks_the_moving_target_and_holds_a_still_one() {
    let report = run(0.35);
    let lagging = run(0.0);
    let (moving, sim) = (&report.summary.tracking, &report.summary.simulation);
    let still = report.summary.held_still.as_ref().unwrap();
    println!("moving {moving:?}\nwithout the lead {:?}\nstill {still:?}", lagging.summary.tracking);
    assert_eq!(report.summary.status, "complete");
    assert_eq!((moving.failed_replans, moving.replans), (0, 160));
    assert!(moving.mean_error < 0.010 && moving.worst_error < 0.020, "{moving:?}");
    assert!(moving.mean_error < 0.8 * lagging.summary.tracking.mean_error);
    assert!(still.worst_error < 3e-6, "{still:?}");
    assert_eq!(sim.intervals, 160);
    assert_eq!(sim.energy_monotone_intervals, sim.intervals, "{sim:?}");
    // The recorded tip, re-derived: the summary's mean is the samples' mean distance.
    let path = report.summary.path;
    let errors: Vec<f64> = report
        .recording
        .samples
        .iter()
        .filter(|x| x.time >= path.period)
        .map(|x| {
            let q = path.at(x.time);
            (x.tip.x - q[0]).hypot(x.tip.y - q[1])
        })
        .collect();
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    assert!((mean - moving.mean_error).abs() <= 1e-15, "{mean} vs {}", moving.mean_error);
}

#[test]
fn a_track_recording_above_the_limit_is_refused_before_any_work() {
    let text = "[arm]\nelements = 20\n[task]\nkind = \"track\"\n[simulation]\ndt = 1e-4\nfinal_time = 8.0\n";
    let scenario = Scenario::parse(text, "track-big.toml".as_ref()).unwrap();
    let bytes = 2 * octoarm::run::recording_bytes(&scenario);
    let tight = RunOptions { max_recording_bytes: bytes - 1, ..RunOptions::default() };
    let err = track(&scenario, &tight, &mut Silent).unwrap_err();
    assert!(matches!(err, octoarm::Error::RecordingTooLarge { .. }), "{err}");
    let enough = RunOptions { max_recording_bytes: bytes, ..RunOptions::default() };
    assert_eq!(track(&scenario, &enough, &mut Silent).unwrap().summary.status, "complete");
}

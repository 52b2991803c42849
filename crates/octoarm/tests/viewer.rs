//! `viewer.html` and `motion.gif` of a reach: what the page and the animation hold is the
//! motion that was simulated, decimated as documented, and the page needs no network.

mod common;

use octoarm::Scenario;
use octoarm::io::viewer::{FRAME_RATE, MAX_DRAWN_NODES, POSITION_RESOLUTION};
use std::path::Path;

const REACH: &str = r#"
[arm]
elements = 60
[task]
kind = "reach"
targets = [[0.12, 0.14], [0.16, 0.06]]
switch_times = [0.0, 1.5]
[simulation]
dt = 1.0e-4
final_time = 3.0
record_fps = 100.0
"#;

/// The scene JSON inlined in `html`.
fn inlined_scene(html: &str) -> serde_json::Value {
    let open = r#"<script type="application/json" id="octoarm-scene">"#;
    let start = html.find(open).expect("the scene's script element") + open.len();
    let end = start + html[start..].find("</script>").expect("its end");
    serde_json::from_str(&html[start..end]).expect("the inlined scene is JSON")
}

fn xy(v: &serde_json::Value) -> [f64; 2] {
    [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()]
}

#[test]
fn viewer_page_holds_the_simulated_motion_decimated_and_needs_no_network() {
    let scenario = Scenario::parse(REACH, Path::new("viewer-reach.toml")).unwrap();
    let out = common::fresh_dir("viewer-reach");
    let (report, files) = common::run_and_write("reach", &scenario, &out).unwrap();
    assert!(files.contains(&out.join("viewer.html")));
    let html = std::fs::read_to_string(out.join("viewer.html")).unwrap();
    for outside in ["http:", "https:", " src=", "<link", "import ", "@import", "url("] {
        assert!(!html.contains(outside), "viewer.html refers outside itself: {outside:?}");
    }
    let scene = inlined_scene(&html);
    assert_eq!(scene["format"], "octoarm-viewer/1");
    assert_eq!(scene["task"], "reach");

    let rec = report.recording.as_ref().unwrap();
    let times = rec.times();
    let frames = scene["frames"].as_array().unwrap();
    let drawn_s: Vec<f64> =
        scene["arm"]["nodes_s_m"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let radii = scene["arm"]["radii_m"].as_array().unwrap();
    assert!(drawn_s.len() <= MAX_DRAWN_NODES && drawn_s.len() == radii.len());
    let ell = report.energy.arm().element_length();
    assert!((drawn_s.last().unwrap() - report.energy.arm().length).abs() < 1e-12, "tip drawn");

    // 25 frames per simulated second over 3 s, both ends kept.
    let span = times.last().unwrap() - times[0];
    assert_eq!(frames.len(), (span * FRAME_RATE).round() as usize + 1);
    let mut previous = f64::NEG_INFINITY;
    for frame in frames {
        let t = frame["t_s"].as_f64().unwrap();
        assert!(t > previous);
        previous = t;
        // The recorded sample at this time, found again from the recording's own times.
        let k = times.iter().position(|&x| (x - t).abs() < 1e-6).expect("a frame is a sample");
        let shape = rec.shape(k);
        let centreline = frame["arms"][0]["centerline_m"].as_array().unwrap();
        assert_eq!(centreline.len(), drawn_s.len());
        for (p, s) in centreline.iter().zip(&drawn_s) {
            let node = &shape[(s / ell).round() as usize];
            let [x, y] = xy(p);
            assert!(
                (x - node.x).abs() <= POSITION_RESOLUTION
                    && (y - node.y).abs() <= POSITION_RESOLUTION,
                "t = {t}: drawn ({x}, {y}) vs simulated ({}, {})",
                node.x,
                node.y
            );
        }
        let tip = shape.last().unwrap();
        let [x, y] = xy(&frame["arms"][0]["tip_m"]);
        assert!(
            (x - tip.x).abs() <= POSITION_RESOLUTION && (y - tip.y).abs() <= POSITION_RESOLUTION
        );
    }
    assert!((frames.last().unwrap()["t_s"].as_f64().unwrap() - times.last().unwrap()).abs() < 1e-6);

    // The schedule: each target's optimal activations from its switch time.
    let schedule = scene["schedule"].as_array().unwrap();
    assert_eq!(schedule.len(), 2);
    for (piece, (sol, at)) in schedule.iter().zip(report.solutions.iter().zip([0.0, 1.5])) {
        assert_eq!(piece["start_s"].as_f64().unwrap(), at);
        for m in 0..3 {
            let row = piece["activations"][m].as_array().unwrap();
            for (a, b) in row.iter().zip(sol.activations.profile(m)) {
                assert!((a.as_f64().unwrap() - b).abs() <= 5e-5);
            }
        }
    }

    // The tip-error curve: the tip against the target of the piece in force.
    let curves = &scene["curves"];
    let t_s = curves["t_s"].as_array().unwrap();
    assert_eq!(t_s.len(), times.len());
    for (k, e) in curves["tip_error_m"].as_array().unwrap().iter().enumerate() {
        let target = if times[k] < 1.5 { [0.12, 0.14] } else { [0.16, 0.06] };
        let tip = rec.samples[k].tip;
        let expected = (tip.x - target[0]).hypot(tip.y - target[1]);
        assert!((e.as_f64().unwrap() - expected).abs() <= 1e-3 * expected, "{k}");
    }
    let h = curves["energy_J"].as_array().unwrap();
    for (k, e) in h.iter().enumerate() {
        let expected = rec.samples[k].energy.total();
        assert!((e.as_f64().unwrap() - expected).abs() <= 1e-3 * expected.abs(), "{k}");
    }
}

#[test]
fn statics_only_viewer_shows_each_static_arm_at_its_switch_time() {
    let scenario = Scenario::parse(REACH, Path::new("viewer-statics.toml")).unwrap();
    let out = common::fresh_dir("viewer-statics");
    let options = octoarm::run::RunOptions { statics_only: true, ..Default::default() };
    let mut report =
        octoarm::run::task("reach", &scenario, &options, &mut octoarm::run::Silent).unwrap();
    octoarm::io::write_task(&out, &mut report).unwrap();
    let scene = inlined_scene(&std::fs::read_to_string(out.join("viewer.html")).unwrap());
    let frames = scene["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 2);
    for (frame, sol) in frames.iter().zip(&report.solutions) {
        let tip = sol.static_tip();
        let [x, y] = xy(&frame["arms"][0]["tip_m"]);
        assert!(
            (x - tip.x).abs() <= POSITION_RESOLUTION && (y - tip.y).abs() <= POSITION_RESOLUTION
        );
    }
    assert_eq!(frames[1]["t_s"].as_f64().unwrap(), 1.5);
}

#[test]
fn motion_gif_plays_the_viewer_frames_in_real_time_and_the_arm_moves() {
    let scenario = Scenario::parse(REACH, Path::new("gif-reach.toml")).unwrap();
    let out = common::fresh_dir("viewer-gif");
    let (report, files) = common::run_and_write("reach", &scenario, &out).unwrap();
    assert!(files.contains(&out.join("motion.gif")));
    let scene_times: Vec<f64> = {
        let html = std::fs::read_to_string(out.join("viewer.html")).unwrap();
        let scene = inlined_scene(&html);
        scene["frames"].as_array().unwrap().iter().map(|f| f["t_s"].as_f64().unwrap()).collect()
    };
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::Indexed);
    let mut decoder =
        options.read_info(std::fs::File::open(out.join("motion.gif")).unwrap()).unwrap();
    let (w, h) = (decoder.width() as usize, decoder.height() as usize);
    assert_eq!((w as u32, h as u32), octoarm::figures::motion::SIZE);
    let mut canvas = vec![0u8; w * h];
    let mut composed: Vec<Vec<u8>> = Vec::new();
    let mut delays = Vec::new();
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        delays.push(f64::from(frame.delay) / 100.0);
        for y in 0..frame.height as usize {
            for x in 0..frame.width as usize {
                let v = frame.buffer[y * frame.width as usize + x];
                if Some(v) != frame.transparent {
                    canvas[(y + frame.top as usize) * w + x + frame.left as usize] = v;
                }
            }
        }
        composed.push(canvas.clone());
    }
    // 12.5 frames per simulated second over 3 s, the last held for a second.
    let span = scene_times.last().unwrap() - scene_times[0];
    let rate = octoarm::figures::motion::FRAME_RATE;
    assert_eq!(delays.len(), (span * rate).round() as usize + 1);
    let played: f64 = delays.iter().sum();
    assert!((played - (span + 1.0)).abs() <= 0.01 * delays.len() as f64, "{played} s");
    // Every frame for 1 / rate, but the one before the last (the recording's end) for less.
    let n = delays.len();
    assert!(delays[..n - 2].iter().all(|&d| (d - 1.0 / rate).abs() < 0.011), "{delays:?}");
    assert!(delays[n - 2] <= 1.0 / rate + 0.005);
    // The arm moves: the picture changes between the first frame and each target's end.
    let differ = |a: &[u8], b: &[u8]| a.iter().zip(b).filter(|(x, y)| x != y).count();
    let half = composed.len() / 2;
    assert!(differ(&composed[0], &composed[half]) > 500);
    assert!(differ(&composed[half], composed.last().unwrap()) > 500);
    drop(report);
}

const SIMULATE_3D: &str = r#"
[arm]
dimension = 3
elements = 20
[task]
kind = "simulate"
[simulation]
dt = 2e-5
final_time = 0.4
record_fps = 100
[activations]
lm2 = 0.4
om_right = 0.3
tm = 0.2
[[switch]]
at = 0.2
ramp = 0.05
lm1 = 0.5
"#;

fn xyz(v: &serde_json::Value) -> [f64; 3] {
    [v[0].as_f64().unwrap(), v[1].as_f64().unwrap(), v[2].as_f64().unwrap()]
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt()
}

/// The 3D simulation of [`SIMULATE_3D`], run.
fn simulated_3d() -> octoarm::run::SpatialSimulationReport {
    let scenario =
        match octoarm::scenario::StaticsScenario::parse(SIMULATE_3D, Path::new("viewer-3d.toml"))
            .unwrap()
        {
            octoarm::scenario::StaticsScenario::Spatial(s) => s,
            octoarm::scenario::StaticsScenario::Planar(_) => panic!("read as planar"),
        };
    let options = octoarm::run::RunOptions::default();
    octoarm::run::simulate3d(&scenario, &options, &mut octoarm::run::Silent).unwrap()
}

#[test]
fn viewer_page_of_a_3d_run_holds_its_positions_director_frames_fibres_and_schedule() {
    use nalgebra::{Quaternion, UnitQuaternion, Vector3};
    let report = simulated_3d();
    let out = common::fresh_dir("viewer-3d");
    let files =
        octoarm::io::write_simulation3d_files(&report, report.energy.arm().clone(), &out).unwrap();
    assert!(files.contains(&out.join("viewer.html")) && files.contains(&out.join("motion.gif")));
    let html = std::fs::read_to_string(out.join("viewer.html")).unwrap();
    for outside in ["http:", "https:", " src=", "<link", "import ", "@import", "url("] {
        assert!(!html.contains(outside), "viewer.html refers outside itself: {outside:?}");
    }
    let scene = inlined_scene(&html);
    assert_eq!((scene["dimension"].as_u64(), scene["task"].as_str()), (Some(3), Some("simulate")));
    // The seven groups: TM on the centreline, LM1–LM4 one fibre each, OM right and left four.
    let arm = &scene["arm"];
    let groups: Vec<&str> =
        arm["muscles"].as_array().unwrap().iter().map(|g| g.as_str().unwrap()).collect();
    assert_eq!(groups, ["tm", "lm1", "lm2", "lm3", "lm4", "om_right", "om_left"]);
    assert_eq!(arm["transverse"], 0);
    assert_eq!(arm["fibres"].as_array().unwrap().len(), 4 + 2 * 4);

    let rec = &report.recording;
    let times: Vec<f64> = rec.samples.iter().map(|s| s.time).collect();
    let frames = scene["frames"].as_array().unwrap();
    let span = times.last().unwrap() - times[0];
    assert_eq!(frames.len(), (span * FRAME_RATE).round() as usize + 1);
    let drawn_s: Vec<f64> =
        arm["nodes_s_m"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let ell = report.energy.arm().element_length();
    for frame in frames {
        let t = frame["t_s"].as_f64().unwrap();
        let k = times.iter().position(|&x| (x - t).abs() < 1e-6).expect("a frame is a sample");
        let poses = rec.shape(k).unwrap();
        let drawn = &frame["arms"][0];
        let (points, frames_q) = (
            drawn["centerline_m"].as_array().unwrap(),
            drawn["orientations_wxyz"].as_array().unwrap(),
        );
        assert_eq!((points.len(), frames_q.len()), (drawn_s.len(), drawn_s.len()));
        for ((p, q), s) in points.iter().zip(frames_q).zip(&drawn_s) {
            let pose = &poses[(s / ell).round() as usize];
            let r = xyz(p);
            for c in 0..3 {
                assert!((r[c] - pose.position[c]).abs() <= POSITION_RESOLUTION, "t = {t}");
            }
            // The page's directors d1, d2 from the quaternion, against the simulator's.
            let q = q.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect::<Vec<_>>();
            let q = UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]));
            for d in 1..=2 {
                let drawn_d = q * Vector3::ith(d - 1, 1.0);
                assert!((drawn_d - pose.director(d)).norm() <= 3e-3, "t = {t}, d{d}");
            }
        }
        let tip = poses.last().unwrap().position;
        let drawn_tip = xyz(&drawn["tip_m"]);
        assert!(distance(drawn_tip, tip.into()) <= 2.0 * POSITION_RESOLUTION);
    }

    // The schedule: the activations held from 0, then the switch's, ramped.
    let schedule = scene["schedule"].as_array().unwrap();
    let pieces = report.schedule.pieces();
    assert_eq!(schedule.len(), 2);
    for (drawn, piece) in schedule.iter().zip(pieces) {
        assert_eq!(drawn["start_s"].as_f64().unwrap(), piece.start);
        assert_eq!(drawn["ramp_s"].as_f64().unwrap(), piece.ramp);
        for g in 0..7 {
            let row = drawn["activations"][g].as_array().unwrap();
            for (a, b) in row.iter().zip(piece.activations.profile(g)) {
                assert!((a.as_f64().unwrap() - b).abs() <= 5e-5);
            }
        }
    }
    assert_eq!(schedule[1]["activations"][1][0].as_f64(), Some(0.5), "lm1 after the switch");

    // The tip curve: the recorded tip against the statics of the interval in force.
    let statics: Vec<[f64; 3]> = report.summary.static_tip.iter().map(|t| t.unwrap()).collect();
    let curve = scene["curves"]["tip_error_m"].as_array().unwrap();
    assert_eq!(curve.len(), times.len());
    for (k, e) in curve.iter().enumerate() {
        let aim = if times[k] < 0.2 - 1e-9 { statics[0] } else { statics[1] };
        let expected = distance(rec.samples[k].tip.position.into(), aim);
        assert!((e.as_f64().unwrap() - expected).abs() <= 1e-3 * expected, "{k}");
    }
    let intervals = scene["intervals"].as_array().unwrap();
    for (iv, tip) in intervals.iter().zip(&statics) {
        assert!(distance(xyz(&iv["static_tip_m"]), *tip) <= POSITION_RESOLUTION);
    }
}

#[test]
fn viewer_of_a_3d_reach_marks_its_targets_and_measures_the_tip_against_them() {
    let report = simulated_3d();
    let targets = [[0.15, 0.02, -0.05], [0.16, -0.01, 0.02]];
    let solutions: Vec<octoarm::run::SpatialSolutionSummary> = targets
        .iter()
        .zip(&report.summary.static_tip)
        .map(|(&target, tip)| {
            let tip = tip.unwrap();
            octoarm::run::SpatialSolutionSummary {
                target,
                activations: Default::default(),
                static_tip: tip,
                static_tip_error: distance(tip, target),
                static_tip_directors: [[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]],
                static_tip_orientation_error: None,
                cost: octoarm::run::CostSummary { total: 1e-3, activation: 5e-4, task: 5e-4 },
                optimizer: octoarm::run::OptimizerSummary {
                    method: "projected-newton",
                    iterations: 7,
                    evaluations: 9,
                    starts: 1,
                    converged: true,
                    kkt_residual: 1e-9,
                    seconds: 2e-3,
                },
                indefinite_elements: Vec::new(),
            }
        })
        .collect();
    let out = common::fresh_dir("viewer-3d-reach");
    octoarm::io::viewer::spatial::write_spatial_viewer(&out, &report, &solutions).unwrap();
    let scene = inlined_scene(&std::fs::read_to_string(out.join("viewer.html")).unwrap());
    assert_eq!(scene["task"], "reach");
    let drawn: Vec<[f64; 3]> = scene["targets_m"].as_array().unwrap().iter().map(xyz).collect();
    assert_eq!(drawn, targets);
    assert_eq!(scene["solutions"][1]["iterations"], 7);
    let times: Vec<f64> = report.recording.samples.iter().map(|s| s.time).collect();
    for (k, e) in scene["curves"]["tip_error_m"].as_array().unwrap().iter().enumerate() {
        let aim = if times[k] < 0.2 - 1e-9 { targets[0] } else { targets[1] };
        let expected = distance(report.recording.samples[k].tip.position.into(), aim);
        assert!((e.as_f64().unwrap() - expected).abs() <= 1e-3 * expected, "{k}");
    }
}

#[test]
fn motion_gif_of_a_3d_run_plays_its_frames_in_real_time_and_the_arm_moves() {
    let report = simulated_3d();
    let out = common::fresh_dir("viewer-3d-gif");
    octoarm::io::viewer::spatial::write_spatial_viewer(&out, &report, &[]).unwrap();
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::Indexed);
    let mut decoder =
        options.read_info(std::fs::File::open(out.join("motion.gif")).unwrap()).unwrap();
    let (w, h) = (decoder.width() as usize, decoder.height() as usize);
    assert_eq!((w as u32, h as u32), octoarm::figures::motion::spatial::SPATIAL_SIZE);
    let mut canvas = vec![0u8; w * h];
    let mut composed: Vec<Vec<u8>> = Vec::new();
    let mut delays = Vec::new();
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        delays.push(f64::from(frame.delay) / 100.0);
        for y in 0..frame.height as usize {
            for x in 0..frame.width as usize {
                let v = frame.buffer[y * frame.width as usize + x];
                if Some(v) != frame.transparent {
                    canvas[(y + frame.top as usize) * w + x + frame.left as usize] = v;
                }
            }
        }
        composed.push(canvas.clone());
    }
    let rate = octoarm::figures::motion::FRAME_RATE;
    assert_eq!(delays.len(), (0.4 * rate).round() as usize + 1);
    let played: f64 = delays.iter().sum();
    assert!((played - 1.4).abs() <= 0.01 * delays.len() as f64, "{played} s");
    let differ = |a: &[u8], b: &[u8]| a.iter().zip(b).filter(|(x, y)| x != y).count();
    assert!(differ(&composed[0], composed.last().unwrap()) > 500, "the arm does not move");
}

#[test]
fn viewer_page_of_a_tracking_run_moves_the_target_with_the_recorded_arm() {
    let text = "[arm]\nelements = 30\n[task]\nkind = \"track\"\nperiod = 1.0\n[simulation]\ndt = 1e-4\nfinal_time = 1.5\nrecord_fps = 100.0\n";
    let scenario = Scenario::parse(text, Path::new("viewer-track.toml")).unwrap();
    let options = octoarm::run::RunOptions::default();
    let mut report = octoarm::run::track(&scenario, &options, &mut octoarm::run::Silent).unwrap();
    let out = common::fresh_dir("viewer-track");
    let files = octoarm::io::write_track(&out, &mut report).unwrap();
    assert!(files.contains(&out.join("viewer.html")));
    let scene = inlined_scene(&std::fs::read_to_string(out.join("viewer.html")).unwrap());
    assert_eq!(scene["task"], "track");
    let (rec, path) = (&report.recording, report.summary.path);
    let times = rec.times();
    let frames = scene["frames"].as_array().unwrap();
    let span = times.last().unwrap() - times[0];
    assert_eq!(frames.len(), (span * FRAME_RATE).round() as usize + 1);
    for frame in frames {
        let t = frame["t_s"].as_f64().unwrap();
        let k = times.iter().position(|&x| (x - t).abs() < 1e-6).expect("a frame is a sample");
        let [x, y] = xy(&frame["target_m"]);
        let q = path.at(t);
        assert!((x - q[0]).abs() <= POSITION_RESOLUTION && (y - q[1]).abs() <= POSITION_RESOLUTION);
        let tip = rec.shape(k).last().unwrap();
        let [x, y] = xy(&frame["arms"][0]["tip_m"]);
        assert!(
            (x - tip.x).abs() <= POSITION_RESOLUTION && (y - tip.y).abs() <= POSITION_RESOLUTION
        );
    }
    for (k, e) in scene["curves"]["tip_error_m"].as_array().unwrap().iter().enumerate() {
        let (tip, q) = (rec.samples[k].tip, path.at(times[k]));
        let expected = (tip.x - q[0]).hypot(tip.y - q[1]);
        assert!((e.as_f64().unwrap() - expected).abs() <= 1e-3 * expected, "{k}");
    }
}

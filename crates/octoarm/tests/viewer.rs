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

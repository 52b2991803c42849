//! The server's protocol without a browser, on loopback: refusals name their field, a
//! newer plan cancels the streaming one and starts where the arm was, the limits hold,
//! the streamed arm settles on the static optimum, and a bounded load test.

use octoarm::Scenario;
use octoarm_serve::{Config, Limits, Server, presets};
use serde_json::Value;
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::Path;
use std::time::{Duration, Instant};

/// The default arm, coarser (N = 40) and at Δt = 5e-5 s, so that the tests run fast.
const SCENARIO: &str = r#"
[arm]
elements = 40
[task]
kind = "reach"
targets = [[0.12, 0.14], [0.16, 0.06]]
[simulation]
dt = 5.0e-5
"#;

fn server(limits: Limits) -> Server {
    server_of(SCENARIO, limits)
}

fn server_of(scenario: &str, limits: Limits) -> Server {
    let scenario = Scenario::parse(scenario, Path::new("serve-test.toml")).unwrap();
    let config = Config { presets: presets(&scenario), scenario, limits, map: None };
    Server::start("127.0.0.1:0", config).unwrap()
}

/// An HTTP/1.1 exchange on a fresh connection: status and body (chunks joined).
fn exchange(addr: SocketAddr, method: &str, path: &str, body: &[u8]) -> (u16, String) {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    write!(
        s,
        "{method} {path} HTTP/1.1\r\nHost: test\r\nConnection: close\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n",
        body.len()
    )
    .unwrap();
    let _ = s.write_all(body);
    let mut raw = Vec::new();
    let _ = s.read_to_end(&mut raw);
    let text = String::from_utf8_lossy(&raw).to_string();
    let (head, rest) = text.split_once("\r\n\r\n").unwrap_or((&text, ""));
    let status = head.split(' ').nth(1).and_then(|c| c.parse().ok()).unwrap_or(0);
    let body = if head.to_ascii_lowercase().contains("transfer-encoding: chunked") {
        unchunk(rest)
    } else {
        rest.to_string()
    };
    (status, body)
}

fn unchunk(mut rest: &str) -> String {
    let mut out = String::new();
    while let Some((size, tail)) = rest.split_once("\r\n") {
        let n = usize::from_str_radix(size.trim(), 16).unwrap_or(0);
        if n == 0 || tail.len() < n {
            break;
        }
        out.push_str(&tail[..n]);
        rest = &tail[n..].trim_start_matches("\r\n");
    }
    out
}

/// The Server-Sent Events of a stream body: (event, data).
fn events(body: &str) -> Vec<(String, Value)> {
    body.split("\n\n")
        .filter_map(|block| {
            let name = block.lines().find_map(|l| l.strip_prefix("event: "))?;
            let data = block.lines().find_map(|l| l.strip_prefix("data: "))?;
            Some((name.to_string(), serde_json::from_str(data).unwrap()))
        })
        .collect()
}

fn plan(addr: SocketAddr, body: Value) -> (u16, Vec<(String, Value)>) {
    let (status, text) = exchange(addr, "POST", "/api/plan", body.to_string().as_bytes());
    (
        status,
        if status == 200 {
            events(&text)
        } else {
            vec![("error".into(), serde_json::from_str(&text).unwrap())]
        },
    )
}

fn tip(frame: &Value) -> [f64; 2] {
    let t = &frame["frame"]["arms"][0]["tip_m"];
    [t[0].as_f64().unwrap(), t[1].as_f64().unwrap()]
}

fn centreline(frame: &Value) -> Vec<[f64; 2]> {
    frame["frame"]["arms"][0]["centerline_m"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()])
        .collect()
}

fn farthest(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    a.iter().zip(b).map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1])).fold(0.0, f64::max)
}

#[test]
fn bad_requests_get_a_4xx_naming_the_field_and_the_server_keeps_serving() {
    let s = server(Limits::default());
    let addr = s.addr();
    let huge = format!(r#"{{"client":"a","target_m":[0.1,0.1],"pad":"{}"}}"#, "x".repeat(20_000));
    let cases: Vec<(&str, &str, String, u16, &str)> = vec![
        ("POST", "/api/plan", "{not json".into(), 400, "body"),
        ("POST", "/api/plan", "[1, 2]".into(), 400, "body"),
        ("POST", "/api/plan", r#"{"client":"a","target_m":[0.12,NaN]}"#.into(), 400, "body"),
        ("POST", "/api/plan", r#"{"client":"a","target_m":[0.12,1e999]}"#.into(), 400, "body"),
        (
            "POST",
            "/api/plan",
            r#"{"client":"a","target_m":[0.12,"NaN"]}"#.into(),
            400,
            "target_m[1]",
        ),
        ("POST", "/api/plan", r#"{"client":"a","target_m":[0.12]}"#.into(), 400, "target_m"),
        ("POST", "/api/plan", r#"{"client":"a","target_m":[5.0,0.1]}"#.into(), 400, "target_m[0]"),
        ("POST", "/api/plan", r#"{"client":"a"}"#.into(), 400, "target_m"),
        ("POST", "/api/plan", r#"{"target_m":[0.1,0.1]}"#.into(), 400, "client"),
        ("POST", "/api/plan", r#"{"client":"a b","target_m":[0.1,0.1]}"#.into(), 400, "client"),
        (
            "POST",
            "/api/plan",
            r#"{"client":"a","target_m":[0.1,0.1],"elements":5}"#.into(),
            400,
            "elements",
        ),
        (
            "POST",
            "/api/plan",
            r#"{"client":"a","target_m":[0.1,0.1],"elements":20.5}"#.into(),
            400,
            "elements",
        ),
        (
            "POST",
            "/api/plan",
            r#"{"client":"a","target_m":[0.1,0.1],"damping_rate_per_s":-1}"#.into(),
            400,
            "damping_rate_per_s",
        ),
        (
            "POST",
            "/api/plan",
            r#"{"client":"a","target_m":[0.1,0.1],"duration_s":1000}"#.into(),
            400,
            "duration_s",
        ),
        (
            "POST",
            "/api/plan",
            r#"{"client":"a","target_m":[0.1,0.1],"speed":0}"#.into(),
            400,
            "speed",
        ),
        (
            "POST",
            "/api/plan",
            r#"{"client":"a","target_m":[0.1,0.1],"reset":"yes"}"#.into(),
            400,
            "reset",
        ),
        (
            "POST",
            "/api/plan",
            r#"{"client":"a","target_m":[0.1,0.1],"colour":1}"#.into(),
            400,
            "colour",
        ),
        (
            "POST",
            "/api/plan",
            r#"{"client":"a","task":"swim","target_m":[0.1,0.1]}"#.into(),
            400,
            "task",
        ),
        ("POST", "/api/plan", r#"{"client":"a","task":"grasp"}"#.into(), 400, "object"),
        (
            "POST",
            "/api/plan",
            r#"{"client":"a","task":"grasp","object":{"center_m":[0.1,0.1],"radius_m":-1}}"#.into(),
            400,
            "object.radius_m",
        ),
        ("POST", "/api/plan", huge, 413, "body"),
        ("GET", "/api/nothing", String::new(), 404, "route"),
        ("GET", "/api/plan", String::new(), 405, "method"),
        ("DELETE", "/", String::new(), 405, "method"),
    ];
    for (method, path, body, status, field) in cases {
        let (got, text) = exchange(addr, method, path, body.as_bytes());
        assert_eq!(got, status, "{method} {path} {:.80}: {text}", body);
        let json: Value = serde_json::from_str(&text).unwrap_or_else(|_| panic!("{text}"));
        assert_eq!(json["field"], field, "{text}");
        assert!(json["error"].as_str().unwrap().starts_with(field), "{text}");
    }
    // Still serving: the page and a plan.
    let (status, page) = exchange(addr, "GET", "/", b"");
    assert_eq!(status, 200);
    assert!(page.contains("octoarm-scene") && page.contains("\"live\""));
    let (status, evs) = plan(
        addr,
        serde_json::json!({"client": "ok", "target_m": [0.12, 0.14], "duration_s": 0.08}),
    );
    assert_eq!(status, 200);
    assert_eq!(evs.first().unwrap().0, "plan");
    assert_eq!(evs.last().unwrap().1["reason"], "finished");
    s.stop();
}

#[test]
fn the_streamed_arm_settles_on_the_static_optimum_and_an_unreachable_target_shows_its_best_reach() {
    let s = server(Limits::default());
    let target = [0.12, 0.14];
    let (status, evs) = plan(
        s.addr(),
        serde_json::json!({"client": "settle", "target_m": target, "duration_s": 3.0, "speed": 4.0}),
    );
    assert_eq!(status, 200);
    let solution = &evs[0].1["solution"];
    assert_eq!(solution["reachable"], true);
    let static_tip = [
        solution["static_tip_m"][0].as_f64().unwrap(),
        solution["static_tip_m"][1].as_f64().unwrap(),
    ];
    assert!((static_tip[0] - target[0]).hypot(static_tip[1] - target[1]) < 1e-3);
    let frames: Vec<&Value> = evs.iter().filter(|(e, _)| e == "frame").map(|(_, d)| d).collect();
    assert_eq!(frames.len(), 75, "25 frames per simulated second for 3 s");
    let last = tip(frames.last().unwrap());
    let settled = (last[0] - static_tip[0]).hypot(last[1] - static_tip[1]);
    assert!(settled < 1e-3, "settled {settled} m from the static tip");
    // The streamed tip error is the tip's distance to the target.
    for f in &frames {
        let t = tip(f);
        let e = (t[0] - target[0]).hypot(t[1] - target[1]);
        assert!((f["tip_error_m"].as_f64().unwrap() - e).abs() < 2e-5);
    }
    // Energy never rises under constant activations (Proposition 2).
    let h: Vec<f64> = frames.iter().map(|f| f["energy_J"].as_f64().unwrap()).collect();
    assert!(h.windows(2).all(|w| w[1] <= w[0] * (1.0 + 1e-9)), "{h:?}");

    let far = [0.35, 0.0];
    let (status, evs) =
        plan(s.addr(), serde_json::json!({"client": "far", "target_m": far, "duration_s": 0.2}));
    assert_eq!(status, 200);
    let solution = &evs[0].1["solution"];
    assert_eq!(solution["reachable"], false);
    let best = [
        solution["static_tip_m"][0].as_f64().unwrap(),
        solution["static_tip_m"][1].as_f64().unwrap(),
    ];
    let error = solution["tip_error_m"].as_f64().unwrap();
    assert!((error - (best[0] - far[0]).hypot(best[1] - far[1])).abs() < 1e-9);
    assert!(error > 0.1, "an arm of 0.2 m does not reach 0.35 m: error {error} m");
    assert_eq!(evs.last().unwrap().1["reason"], "finished");
    s.stop();
}

#[test]
fn a_newer_plan_cancels_the_streaming_one_and_starts_where_the_arm_was_shown() {
    let s = server(Limits::default());
    let addr = s.addr();
    // A long plan, streaming in real time on its own thread.
    let first = std::thread::spawn(move || {
        plan(addr, serde_json::json!({"client": "c", "target_m": [0.12, 0.14], "duration_s": 8.0}))
    });
    std::thread::sleep(Duration::from_millis(600));
    let sent = Instant::now();
    let (status, second) = plan(
        addr,
        serde_json::json!({"client": "c", "target_m": [0.16, 0.06], "duration_s": 0.08}),
    );
    let (first_status, first) = first.join().unwrap();
    assert_eq!((first_status, status), (200, 200));
    let end = &first.last().unwrap().1;
    assert_eq!(end["reason"], "cancelled");
    assert!(end["simulated_s"].as_f64().unwrap() < 2.0, "{end}");
    assert!(sent.elapsed() < Duration::from_secs(2));
    let last_shown = centreline(&first.iter().rev().find(|(e, _)| e == "frame").unwrap().1);
    let next = centreline(&second.iter().find(|(e, _)| e == "frame").unwrap().1);
    let rest: Vec<[f64; 2]> = (0..last_shown.len())
        .map(|i| [0.2 * i as f64 / (last_shown.len() - 1) as f64, 0.0])
        .collect();
    // One frame (0.04 s) on from the last shown, far nearer it than the arm at rest is.
    let moved = farthest(&next, &last_shown);
    assert!(farthest(&last_shown, &rest) > 0.02, "the first plan had bent the arm");
    assert!(moved < 0.2 * farthest(&last_shown, &rest), "moved {moved} m in one frame");
    // reset: from rest again.
    let (_, third) = plan(
        addr,
        serde_json::json!({"client": "c", "target_m": [0.16, 0.06], "duration_s": 0.04, "reset": true}),
    );
    let from_rest = centreline(&third.iter().find(|(e, _)| e == "frame").unwrap().1);
    assert!(farthest(&from_rest, &rest) < 0.2 * farthest(&last_shown, &rest));
    assert!(s.stats().cancelled >= 1);
    s.stop();
}

/// [`SCENARIO`] with the paper's forward–backward and a budget that would take minutes.
const SLOW_OPTIMISER: &str = r#"
[arm]
elements = 40
[task]
kind = "reach"
targets = [[0.12, 0.14]]
[simulation]
dt = 5.0e-5
[optimizer]
method = "forward-backward"
max_iterations = 50000000
"#;

#[test]
fn a_newer_plan_cancels_one_still_optimising_between_its_iterations() {
    let s = server_of(SLOW_OPTIMISER, Limits::default());
    let addr = s.addr();
    let first = std::thread::spawn(move || {
        plan(addr, serde_json::json!({"client": "o", "target_m": [0.12, 0.14], "duration_s": 0.2}))
    });
    std::thread::sleep(Duration::from_millis(300));
    // A grasp: its own optimiser (projected Newton), done in a fraction of a second.
    let (center, radius) = octoarm::bilevel_opt::Grasp::PAPER_OBJECT;
    let sent = Instant::now();
    let (status, second) = plan(
        addr,
        serde_json::json!({"client": "o", "task": "grasp", "duration_s": 0.08,
                           "object": {"center_m": center, "radius_m": radius}}),
    );
    let replaced_after = sent.elapsed();
    let (first_status, first) = first.join().unwrap();
    assert_eq!((first_status, status), (200, 200));
    // Stopped while optimising: no plan and no frame, only the end.
    let names: Vec<&str> = first.iter().map(|(e, _)| e.as_str()).collect();
    assert_eq!(names, ["end"], "{first:?}");
    assert_eq!(first[0].1["reason"], "cancelled");
    assert_eq!(first[0].1["simulated_s"], 0.0);
    let names: Vec<&str> = second.iter().map(|(e, _)| e.as_str()).collect();
    assert_eq!((names[0], names[1], *names.last().unwrap()), ("plan", "frame", "end"));
    assert_eq!(second.last().unwrap().1["reason"], "finished");
    assert!(replaced_after < Duration::from_secs(5), "{replaced_after:?}");
    assert!(s.stats().cancelled >= 1);
    s.stop();
}

#[test]
fn plans_beyond_the_concurrent_limit_are_refused_with_429() {
    let s = server(Limits { max_jobs: 2, ..Limits::default() });
    let addr = s.addr();
    let long = |c: &'static str| {
        std::thread::spawn(move || {
            plan(
                addr,
                serde_json::json!({"client": c, "target_m": [0.12, 0.14], "duration_s": 1.5}),
            )
        })
    };
    let (a, b) = (long("j1"), long("j2"));
    std::thread::sleep(Duration::from_millis(400));
    assert_eq!(s.stats().jobs, 2);
    let (status, refusal) =
        plan(addr, serde_json::json!({"client": "j3", "target_m": [0.12, 0.14]}));
    assert_eq!(status, 429);
    assert_eq!(refusal[0].1["field"], "jobs");
    assert_eq!(a.join().unwrap().0, 200);
    assert_eq!(b.join().unwrap().0, 200);
    assert_eq!(s.stats().jobs, 0);
    let (status, _) = plan(
        addr,
        serde_json::json!({"client": "j3", "target_m": [0.12, 0.14], "duration_s": 0.04}),
    );
    assert_eq!(status, 200);
    s.stop();
}

/// Resident memory of this process, bytes (Linux).
fn resident_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let kb: u64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))?
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some(kb * 1024)
}

/// Request → first frame, s, and whether the plan finished.
fn timed_plan(addr: SocketAddr, client: &str, target: [f64; 2]) -> (f64, bool) {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    let body =
        serde_json::json!({"client": client, "target_m": target, "duration_s": 0.04}).to_string();
    let clock = Instant::now();
    write!(s, "POST /api/plan HTTP/1.1\r\nHost: t\r\nConnection: close\r\nContent-Length: {}\r\n\r\n{body}", body.len()).unwrap();
    let mut raw = Vec::new();
    let mut buf = [0u8; 4096];
    let mut first = None;
    loop {
        match s.read(&mut buf) {
            Ok(0) | Err(_) => break,
            Ok(n) => {
                raw.extend_from_slice(&buf[..n]);
                if first.is_none() && String::from_utf8_lossy(&raw).contains("event: frame") {
                    first = Some(clock.elapsed().as_secs_f64());
                }
            }
        }
    }
    let text = String::from_utf8_lossy(&raw);
    (
        first.unwrap_or(f64::INFINITY),
        text.starts_with("HTTP/1.1 200") && text.contains("\"finished\""),
    )
}

#[test]
fn loopback_load_serves_every_plan_with_replan_latency_under_50_ms_and_no_memory_growth() {
    let s = server(Limits::default());
    let addr = s.addr();
    let target = |k: usize| {
        let a = k as f64 * 0.7;
        [0.1 + 0.05 * a.cos(), 0.05 + 0.05 * a.sin()]
    };
    for k in 0..20 {
        assert!(timed_plan(addr, "warm", target(k)).1);
    }
    let before = resident_bytes();
    let clock = Instant::now();
    // Sequential: one page dragging a target, 150 re-plans.
    let mut latencies: Vec<f64> = (0..150)
        .map(|k| timed_plan(addr, "drag", target(k)))
        .map(|(l, ok)| {
            assert!(ok);
            l
        })
        .collect();
    // Concurrent: 3 pages at once, 30 re-plans each.
    let workers: Vec<_> = (0..3)
        .map(|w| {
            std::thread::spawn(move || {
                (0..30)
                    .map(|k| timed_plan(addr, &format!("page{w}"), target(k + w)))
                    .collect::<Vec<_>>()
            })
        })
        .collect();
    for w in workers {
        for (l, ok) in w.join().unwrap() {
            assert!(ok);
            latencies.push(l);
        }
    }
    let seconds = clock.elapsed().as_secs_f64();
    let after = resident_bytes();
    latencies.sort_by(f64::total_cmp);
    let at = |q: f64| latencies[((latencies.len() - 1) as f64 * q).round() as usize];
    eprintln!(
        "load: {} plans in {seconds:.2} s; request → first frame median {:.1} ms, 90 % {:.1} ms, worst {:.1} ms; resident {:?} → {:?} bytes",
        latencies.len(),
        1e3 * at(0.5),
        1e3 * at(0.9),
        1e3 * at(1.0),
        before,
        after
    );
    assert_eq!(latencies.len(), 240);
    assert!(at(0.5) < 0.025, "median re-plan latency {:.1} ms", 1e3 * at(0.5));
    if let (Some(b), Some(a)) = (before, after) {
        assert!(a < b + 8 * 1024 * 1024, "resident memory grew from {b} to {a} bytes");
    }
    let stats = s.stats();
    assert_eq!(stats.jobs, 0);
    assert!(stats.plans >= 260);
    s.stop();
}

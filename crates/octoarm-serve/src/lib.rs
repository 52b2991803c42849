//! octoarm-serve: the live viewer behind `cargo xtask serve`. A local HTTP server
//! (tiny_http, bound to 127.0.0.1 by default) serves the viewer page
//! (`octoarm::io::viewer`) in live mode; the user clicks or drags a target (or the grasp
//! object), the page posts it, and the server solves the bilevel problem for the
//! constant activations (eq. (14), through the octoarm facade) and simulates the damped
//! Hamiltonian arm under them (eq. (3)) from the state the arm was left in, streaming the
//! motion as Server-Sent Events; the arm settles on the static optimum (Proposition 2).
//!
//! A crate of its own, not a module of `octoarm`: it is an application, so the library's
//! users never compile an HTTP server, and it is rebuilt without rebuilding the library.
//!
//! - [`request`]: the plan request, read field by field (every refusal names its field).
//! - [`job`]: one plan — optimise, then stream the simulated motion until done or cancelled.
//!
//! Routes, messages and limits are in docs/viewer.md.

pub mod job;
pub mod request;

use job::{ArmState, End, Model};
use octoarm::Scenario;
use octoarm::bilevel_opt::CancelFlag;
use octoarm::io::viewer::{ArmView, FORMAT, Frame, PieceView, Scene, drawn_nodes};
use octoarm::muscle_energy::Activations;
use octoarm::run::Point;
use request::{Defaults, Refusal, parse_plan};
use serde::Serialize;
use std::collections::HashMap;
use std::io::{Read, Write};
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// What the server refuses beyond.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Limits {
    /// Largest request body, bytes.
    pub max_body_bytes: usize,
    /// Allowed `N`, inclusive.
    pub elements: [usize; 2],
    /// Longest simulated time one plan streams, s.
    pub max_duration_s: f64,
    /// Plans streaming at once (all clients).
    pub max_jobs: usize,
    /// Requests being handled at once (all routes).
    pub max_connections: usize,
    /// Clients (pages) whose arm state is kept; the least recently used is forgotten.
    pub max_clients: usize,
    /// Largest damping rate, 1/s.
    pub max_damping_rate_per_s: f64,
    /// Largest |x| or |y| of a target or object centre, m.
    pub max_target_distance_m: f64,
    /// Largest object radius, m.
    pub max_object_radius_m: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_body_bytes: 16 * 1024,
            elements: [10, 200],
            max_duration_s: 10.0,
            max_jobs: 4,
            max_connections: 32,
            max_clients: 64,
            max_damping_rate_per_s: 100.0,
            max_target_distance_m: 1.0,
            max_object_radius_m: 0.1,
        }
    }
}

/// A preset the page offers as a button.
#[derive(Clone, Debug, Serialize)]
pub struct Preset {
    /// Button label.
    pub name: String,
    /// Tooltip.
    pub description: String,
    /// `"reach"` or `"grasp"`.
    pub task: &'static str,
    /// The target `[x, y]`, m (reach).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target_m: Option<[f64; 2]>,
    /// The object (grasp).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub object: Option<octoarm::io::viewer::ObjectView>,
}

/// The reachable-workspace map drawn under the arm: one cell per grid point.
#[derive(Clone, Debug, Default, Serialize)]
pub struct MapView {
    /// Cell size `[dx, dy]`, m.
    pub cell_m: [f64; 2],
    /// Cell centres, m.
    pub x_m: Vec<f64>,
    /// Cell centres, m.
    pub y_m: Vec<f64>,
    /// Whether the optimal static tip is within 1 mm of the cell's target.
    pub reachable: Vec<bool>,
    /// `J` of the optimum, m.
    pub cost_m: Vec<f64>,
}

impl MapView {
    /// The map of `points` (a `workspace.csv` of a Cartesian grid).
    pub fn of(points: &[Point]) -> Self {
        let spacing = |v: Vec<f64>| -> f64 {
            let mut v = v;
            v.sort_by(f64::total_cmp);
            v.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
            v.windows(2).map(|w| w[1] - w[0]).fold(f64::INFINITY, f64::min)
        };
        let dx = spacing(points.iter().map(|p| p.x_m).collect());
        let dy = spacing(points.iter().map(|p| p.y_m).collect());
        let finite = |d: f64| if d.is_finite() { d } else { 0.005 };
        Self {
            cell_m: [finite(dx), finite(dy)],
            x_m: points.iter().map(|p| p.x_m).collect(),
            y_m: points.iter().map(|p| p.y_m).collect(),
            reachable: points.iter().map(|p| p.static_tip_error_m <= job::REACHED).collect(),
            cost_m: points.iter().map(|p| p.cost_total_m).collect(),
        }
    }
}

/// The presets of `scenario`: each of its reach targets, and the paper's grasp object.
pub fn presets(scenario: &Scenario) -> Vec<Preset> {
    use octoarm::scenario::Task;
    let mut presets = Vec::new();
    if let Task::Reach { targets, .. } = &scenario.task {
        for (k, t) in targets.iter().enumerate() {
            presets.push(Preset {
                name: format!("target {}", k + 1),
                description: format!(
                    "reach ({}, {}) m, target {} of {}",
                    t[0],
                    t[1],
                    k + 1,
                    scenario.source.display()
                ),
                task: "reach",
                target_m: Some(*t),
                object: None,
            });
        }
    }
    let (center, radius) = octoarm::bilevel_opt::Grasp::PAPER_OBJECT;
    presets.push(Preset {
        name: "paper's sphere".into(),
        description: format!(
            "grasp the paper's object: radius {radius} m at ({}, {}) m",
            center[0], center[1]
        ),
        task: "grasp",
        target_m: None,
        object: Some(octoarm::io::viewer::ObjectView { center_m: center, radius_m: radius }),
    });
    presets
}

/// The map of the `workspace.csv` at `path`.
pub fn read_map(path: &std::path::Path) -> Result<MapView, octoarm::Error> {
    Ok(MapView::of(&octoarm::io::read_workspace_csv(path)?))
}

/// What the server runs.
#[derive(Clone, Debug)]
pub struct Config {
    /// The arm, muscles, damping, optimiser and time step (a reach or grasp scenario).
    pub scenario: Scenario,
    /// Limits.
    pub limits: Limits,
    /// Preset buttons.
    pub presets: Vec<Preset>,
    /// The workspace map, if one has been computed.
    pub map: Option<MapView>,
}

/// The server failed to start.
#[derive(Debug)]
pub struct StartError(pub String);

impl std::fmt::Display for StartError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for StartError {}

/// One page's arm and its streaming job.
struct Client {
    /// Set to stop the job streaming now.
    cancel: CancelFlag,
    /// The arm the last job left; a job holds the lock while it streams.
    arm: Arc<Mutex<Option<ArmState>>>,
    last_used: Instant,
}

/// Counters, for `GET /api/stats` and the load test.
#[derive(Debug, Default, Serialize)]
pub struct Stats {
    /// Requests answered (any route, any status).
    pub requests: u64,
    /// Plans started.
    pub plans: u64,
    /// Plans cancelled by a newer one.
    pub cancelled: u64,
    /// Plans streaming now.
    pub jobs: usize,
    /// Requests being handled now.
    pub connections: usize,
}

struct Shared {
    model: Model,
    defaults: Defaults,
    limits: Limits,
    page: String,
    scene_json: String,
    clients: Mutex<HashMap<String, Client>>,
    jobs: AtomicUsize,
    connections: AtomicUsize,
    requests: AtomicU64,
    plans: AtomicU64,
    cancelled: AtomicU64,
    stopping: AtomicBool,
}

/// A running server.
pub struct Server {
    addr: SocketAddr,
    http: Arc<tiny_http::Server>,
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
}

/// The page's view of the live session: the scene the page starts from (the arm at rest)
/// and what the controls offer.
#[derive(Serialize)]
struct LiveScene<'a> {
    #[serde(flatten)]
    scene: Scene,
    live: LiveConfig<'a>,
}

#[derive(Serialize)]
struct LiveConfig<'a> {
    defaults: LiveDefaults,
    limits: &'a Limits,
    presets: &'a [Preset],
    object: octoarm::io::viewer::ObjectView,
    map: &'a Option<MapView>,
}

#[derive(Serialize)]
struct LiveDefaults {
    task: &'static str,
    elements: usize,
    damping_rate_per_s: f64,
    duration_s: f64,
}

fn model_and_defaults(scenario: &Scenario) -> Result<(Model, Defaults, [f64; 2], f64), StartError> {
    use octoarm::scenario::Task;
    let (task, mu_tip, object) = match &scenario.task {
        Task::Reach { mu_tip, .. } => ("reach", *mu_tip, octoarm::bilevel_opt::Grasp::PAPER_OBJECT),
        Task::Grasp { grasp, .. } => {
            let d = grasp.disc();
            ("grasp", 1e5, ([d.center.x, d.center.y], d.radius))
        }
        other => {
            return Err(StartError(format!(
                "{}: a {} scenario; serve needs a reach or grasp scenario",
                scenario.source.display(),
                other.kind()
            )));
        }
    };
    let rate = match scenario.damping {
        octoarm::dynamics_sim::Damping::MassProportional { rate } => rate,
        octoarm::dynamics_sim::Damping::PerLength { .. } => {
            return Err(StartError(format!(
                "{}: damping model per-length; serve streams the mass-proportional model (its rate is the page's damping control)",
                scenario.source.display()
            )));
        }
    };
    let model = Model {
        arm: scenario.arm.clone(),
        muscles: scenario.muscles,
        optimizer: scenario.optimizer.clone(),
        mu_tip,
        dt: scenario.simulation.dt,
    };
    let defaults = Defaults {
        task,
        elements: scenario.arm.elements,
        damping_rate_per_s: rate,
        duration_s: 2.5,
    };
    Ok((model, defaults, object.0, object.1))
}

impl Server {
    /// Binds `addr` (e.g. `127.0.0.1:8080`; port 0 picks a free one) and serves `config`
    /// on a thread of its own.
    pub fn start(addr: &str, config: Config) -> Result<Self, StartError> {
        let (model, defaults, center, radius) = model_and_defaults(&config.scenario)?;
        let limits = config.limits;
        if !(limits.elements[0]..=limits.elements[1]).contains(&defaults.elements) {
            return Err(StartError(format!(
                "{}: arm.elements = {} is outside the server's limit [{}, {}]",
                config.scenario.source.display(),
                defaults.elements,
                limits.elements[0],
                limits.elements[1]
            )));
        }
        let arm = &config.scenario.arm;
        let nodes = drawn_nodes(arm.elements + 1);
        let rest = octoarm::dynamics_sim::State::rest(arm).poses();
        let muscles = octoarm::muscle_energy::MUSCLE_NAMES.len();
        let scene = Scene {
            format: FORMAT,
            task: defaults.task,
            title: "octoarm live: click or drag to set the target".into(),
            arm: ArmView::of(arm, &nodes),
            targets_m: Vec::new(),
            object: None,
            schedule: vec![PieceView::of(0.0, 0.0, &Activations::zeros(muscles, arm.elements))],
            solutions: Vec::new(),
            frames: vec![Frame::of(0.0, &rest, &nodes)],
            curves: Default::default(),
        };
        let object = octoarm::io::viewer::ObjectView { center_m: center, radius_m: radius };
        let live = LiveScene {
            scene,
            live: LiveConfig {
                defaults: LiveDefaults {
                    task: defaults.task,
                    elements: defaults.elements,
                    damping_rate_per_s: defaults.damping_rate_per_s,
                    duration_s: defaults.duration_s,
                },
                limits: &limits,
                presets: &config.presets,
                object,
                map: &config.map,
            },
        };
        let scene_json = serde_json::to_string(&live).expect("the live scene serialises");
        let page = octoarm::io::viewer::page(&scene_json);
        let http = tiny_http::Server::http(addr)
            .map_err(|e| StartError(format!("cannot listen on {addr}: {e}")))?;
        let addr = http
            .server_addr()
            .to_ip()
            .ok_or_else(|| StartError(format!("{addr} is not an IP address")))?;
        let http = Arc::new(http);
        let shared = Arc::new(Shared {
            model,
            defaults,
            limits,
            page,
            scene_json,
            clients: Mutex::new(HashMap::new()),
            jobs: AtomicUsize::new(0),
            connections: AtomicUsize::new(0),
            requests: AtomicU64::new(0),
            plans: AtomicU64::new(0),
            cancelled: AtomicU64::new(0),
            stopping: AtomicBool::new(false),
        });
        let thread = {
            let (http, shared) = (http.clone(), shared.clone());
            std::thread::spawn(move || accept(&http, &shared))
        };
        Ok(Self { addr, http, shared, thread: Some(thread) })
    }

    /// The address it listens on.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The counters now.
    pub fn stats(&self) -> Stats {
        stats(&self.shared)
    }

    /// Serves until the process ends.
    pub fn wait(mut self) {
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }

    /// Cancels every job and stops serving.
    pub fn stop(mut self) {
        self.shutdown();
    }

    fn shutdown(&mut self) {
        self.shared.stopping.store(true, Ordering::SeqCst);
        for client in lock(&self.shared.clients).values() {
            client.cancel.cancel();
        }
        self.http.unblock();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        // Streaming jobs see the cancel flag within a frame.
        let deadline = Instant::now() + Duration::from_secs(5);
        while self.shared.connections.load(Ordering::SeqCst) > 0 && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(5));
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if self.thread.is_some() {
            self.shutdown();
        }
    }
}

/// A poisoned lock only means a handler panicked mid-update; the map is still usable.
fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

fn stats(shared: &Shared) -> Stats {
    Stats {
        requests: shared.requests.load(Ordering::SeqCst),
        plans: shared.plans.load(Ordering::SeqCst),
        cancelled: shared.cancelled.load(Ordering::SeqCst),
        jobs: shared.jobs.load(Ordering::SeqCst),
        connections: shared.connections.load(Ordering::SeqCst),
    }
}

fn accept(http: &tiny_http::Server, shared: &Arc<Shared>) {
    while !shared.stopping.load(Ordering::SeqCst) {
        let request = match http.recv_timeout(Duration::from_millis(200)) {
            Ok(Some(r)) => r,
            Ok(None) => continue,
            Err(_) => {
                // An accept error (e.g. out of file descriptors): wait, then go on serving.
                std::thread::sleep(Duration::from_millis(50));
                continue;
            }
        };
        shared.requests.fetch_add(1, Ordering::SeqCst);
        if shared.connections.fetch_add(1, Ordering::SeqCst) >= shared.limits.max_connections {
            shared.connections.fetch_sub(1, Ordering::SeqCst);
            let refusal = Refusal {
                status: 503,
                field: "connections".into(),
                message: format!(
                    "{} requests are being handled (the limit); try again",
                    shared.limits.max_connections
                ),
            };
            let _ = request.respond(json_response(refusal.status, refusal.body()));
            continue;
        }
        let shared = shared.clone();
        std::thread::spawn(move || {
            // A panic in a handler ends its thread only; the server keeps serving.
            let _ =
                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| handle(request, &shared)));
            shared.connections.fetch_sub(1, Ordering::SeqCst);
        });
    }
}

fn json_response(status: u16, body: String) -> tiny_http::Response<std::io::Cursor<Vec<u8>>> {
    tiny_http::Response::from_data(body.into_bytes())
        .with_status_code(status)
        .with_header(header("Content-Type", "application/json"))
        .with_header(header("Cache-Control", "no-store"))
}

fn header(name: &str, value: &str) -> tiny_http::Header {
    tiny_http::Header::from_bytes(name.as_bytes(), value.as_bytes()).expect("ASCII header")
}

const ROUTES: &str = "GET /, GET /api/scene, GET /api/stats, POST /api/plan";

fn handle(mut request: tiny_http::Request, shared: &Shared) {
    use tiny_http::Method;
    let received = Instant::now();
    let path = request.url().split('?').next().unwrap_or("").to_string();
    let method = request.method().clone();
    let response = match (&method, path.as_str()) {
        (Method::Get, "/" | "/index.html") => {
            tiny_http::Response::from_data(shared.page.clone().into_bytes())
                .with_header(header("Content-Type", "text/html; charset=utf-8"))
                .with_header(header("Cache-Control", "no-store"))
        }
        (Method::Get, "/api/scene") => json_response(200, shared.scene_json.clone()),
        (Method::Get, "/api/stats") => {
            json_response(200, serde_json::to_string(&stats(shared)).expect("stats serialise"))
        }
        (Method::Post, "/api/plan") => {
            match read_body(&mut request, shared.limits.max_body_bytes)
                .and_then(|body| parse_plan(&body, &shared.defaults, &shared.limits))
            {
                Ok(plan) => return start_plan(request, plan, shared, received),
                Err(refusal) => json_response(refusal.status, refusal.body()),
            }
        }
        (_, "/" | "/index.html" | "/api/scene" | "/api/stats" | "/api/plan") => {
            let refusal = Refusal {
                status: 405,
                field: "method".into(),
                message: format!("{method} is not allowed on {path}; the routes are {ROUTES}"),
            };
            json_response(refusal.status, refusal.body())
        }
        _ => {
            let shown: String = path.chars().take(80).collect();
            let refusal = Refusal {
                status: 404,
                field: "route".into(),
                message: format!("no route {method} {shown}; the routes are {ROUTES}"),
            };
            json_response(refusal.status, refusal.body())
        }
    };
    let _ = request.respond(response);
}

/// The body, refused (413) above `limit` bytes whether or not it announced its length.
fn read_body(request: &mut tiny_http::Request, limit: usize) -> Result<Vec<u8>, Refusal> {
    let too_large = |n: String| Refusal {
        status: 413,
        field: "body".into(),
        message: format!("{n} bytes is above the limit of {limit} bytes"),
    };
    if let Some(n) = request.body_length()
        && n > limit
    {
        return Err(too_large(n.to_string()));
    }
    let mut body = Vec::new();
    request
        .as_reader()
        .take(limit as u64 + 1)
        .read_to_end(&mut body)
        .map_err(|e| Refusal::bad("body", format!("could not be read: {e}")))?;
    if body.len() > limit {
        return Err(too_large(format!("more than {limit}")));
    }
    Ok(body)
}

/// Cancels the client's streaming job, takes its arm, and streams the new plan (its
/// headers `received` then).
fn start_plan(
    request: tiny_http::Request,
    plan: request::PlanRequest,
    shared: &Shared,
    received: Instant,
) {
    let (cancel, arm) = {
        let mut clients = lock(&shared.clients);
        if !clients.contains_key(&plan.client) && clients.len() >= shared.limits.max_clients {
            // Forget the least recently used page that is not streaming.
            let idle = clients
                .iter()
                .filter(|(_, c)| c.arm.try_lock().is_ok())
                .min_by_key(|(_, c)| c.last_used)
                .map(|(k, _)| k.clone());
            if let Some(k) = idle {
                clients.remove(&k);
            }
        }
        let client = clients.entry(plan.client.clone()).or_insert_with(|| Client {
            cancel: CancelFlag::default(),
            arm: Arc::new(Mutex::new(None)),
            last_used: Instant::now(),
        });
        client.cancel.cancel();
        client.cancel = CancelFlag::default();
        client.last_used = Instant::now();
        (client.cancel.clone(), client.arm.clone())
    };
    // Waits for the cancelled job (it stops within an optimiser iteration or a frame) and
    // takes the arm it left.
    let mut arm = lock(&arm);
    if cancel.is_cancelled() || shared.stopping.load(Ordering::SeqCst) {
        // An even newer plan of this client came in while this one waited.
        shared.cancelled.fetch_add(1, Ordering::SeqCst);
        let refusal = Refusal {
            status: 409,
            field: "client".into(),
            message: "a newer plan of this client replaced this one before it started".into(),
        };
        let _ = request.respond(json_response(refusal.status, refusal.body()));
        return;
    }
    let jobs = shared.jobs.fetch_add(1, Ordering::SeqCst);
    if jobs >= shared.limits.max_jobs {
        shared.jobs.fetch_sub(1, Ordering::SeqCst);
        let refusal = Refusal {
            status: 429,
            field: "jobs".into(),
            message: format!(
                "{} plans are streaming (the limit); try again",
                shared.limits.max_jobs
            ),
        };
        let _ = request.respond(json_response(refusal.status, refusal.body()));
        return;
    }
    shared.plans.fetch_add(1, Ordering::SeqCst);
    // Chunked, so that the stream's end is marked and the connection can serve again.
    let head = "HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\nCache-Control: no-store\r\nTransfer-Encoding: chunked\r\n\r\n";
    let mut out = Chunked {
        inner: request.into_writer(),
        buffer: Vec::new(),
        pending: head.as_bytes().to_vec(),
        held: 1,
    };
    if job::run(&shared.model, &plan, &mut arm, &mut out, &cancel, received) == End::Cancelled {
        shared.cancelled.fetch_add(1, Ordering::SeqCst);
    }
    let _ = out.finish();
    shared.jobs.fetch_sub(1, Ordering::SeqCst);
}

/// HTTP/1.1 chunked transfer coding: what is written between two flushes is one chunk.
/// The head and the first `held` chunks (the plan event) go out with the next one (the
/// first frame) in one write: two small writes in a row would wait for the client's
/// delayed acknowledgement (Nagle's algorithm; tiny_http leaves it on), ≈ 40 ms.
struct Chunked<W: Write> {
    inner: W,
    buffer: Vec<u8>,
    pending: Vec<u8>,
    held: usize,
}

impl<W: Write> Chunked<W> {
    fn frame_chunk(&mut self) {
        if !self.buffer.is_empty() {
            self.pending.extend_from_slice(format!("{:x}\r\n", self.buffer.len()).as_bytes());
            self.pending.append(&mut self.buffer);
            self.pending.extend_from_slice(b"\r\n");
        }
    }

    /// Writes what is held and the last chunk.
    fn finish(&mut self) -> std::io::Result<()> {
        self.frame_chunk();
        self.pending.extend_from_slice(b"0\r\n\r\n");
        self.inner.write_all(&self.pending)?;
        self.pending.clear();
        self.inner.flush()
    }
}

impl<W: Write> Write for Chunked<W> {
    fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
        self.buffer.extend_from_slice(bytes);
        Ok(bytes.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.frame_chunk();
        if self.held > 0 {
            self.held -= 1;
            return Ok(());
        }
        self.inner.write_all(&self.pending)?;
        self.pending.clear();
        self.inner.flush()
    }
}

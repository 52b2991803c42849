//! One plan: optimise the activations for the aim (eq. (14), by bilevel-opt through the
//! facade), then simulate the arm under them from the state it was left in (eq. (3),
//! Proposition 2), streaming a frame every 1/[`FRAME_RATE`] simulated seconds, paced to
//! the wall clock at the requested speed, until the duration is over, the client goes
//! away, or a newer plan of the same client cancels it.

use crate::request::{Aim, PlanRequest};
use octoarm::bilevel_opt::{
    CancelFlag, Grasp, OptimizeError, OptimizerOptions, Problem, Reach, Solution, optimize,
};
use octoarm::dynamics_sim::{
    Damping, Parameters, RecordOptions, Recording, Sampling, Schedule, Simulator, State,
};
use octoarm::io::viewer::{ArmView, FRAME_RATE, Frame, drawn_nodes};
use octoarm::muscle_energy::{MuscleParameters, StoredEnergy};
use octoarm::rod_kinematics::Arm;
use serde_json::json;
use std::io::Write;
use std::time::{Duration, Instant};

/// A tip within this distance (m) of the target counts as reached.
pub const REACHED: f64 = 1e-3;

/// The arm a client left: the simulator, at the last frame shown, holding the last
/// plan's activations. The next plan of the same `N` and damping goes on with it
/// (switching the activations costs `O(M·N)`; a new simulator would redo its stability
/// bound, ≈ 20 ms for `N = 100`).
#[derive(Clone, Debug)]
pub struct ArmState {
    /// Elements `N`.
    pub elements: usize,
    /// Damping rate, 1/s.
    pub damping_rate_per_s: f64,
    /// The simulator.
    pub simulator: Simulator,
}

/// What every plan shares: the scenario's arm, muscles, optimiser and time step.
#[derive(Clone, Debug)]
pub struct Model {
    /// The arm (its `elements` is replaced by each request's `N`).
    pub arm: Arm,
    /// The muscles.
    pub muscles: MuscleParameters,
    /// The reach optimiser's settings.
    pub optimizer: OptimizerOptions,
    /// `μ_tip` of a reach, 1/m.
    pub mu_tip: f64,
    /// Time step, s.
    pub dt: f64,
}

/// How a job ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    /// The duration was streamed.
    Finished,
    /// A newer plan of the same client, or the server stopping.
    Cancelled,
    /// The client stopped reading.
    Disconnected,
    /// The optimiser or the simulator refused or failed.
    Failed,
}

impl End {
    fn name(self) -> &'static str {
        match self {
            End::Finished => "finished",
            End::Cancelled => "cancelled",
            End::Disconnected => "disconnected",
            End::Failed => "failed",
        }
    }
}

fn event(out: &mut dyn Write, name: &str, data: &serde_json::Value) -> std::io::Result<()> {
    write!(out, "event: {name}\ndata: {data}\n\n")?;
    out.flush()
}

/// The optimum for `aim` on `energy`; `None` when `cancel` stopped the optimiser.
fn solve(
    model: &Model,
    energy: &StoredEnergy,
    aim: Aim,
    cancel: &CancelFlag,
) -> Result<Option<Solution>, String> {
    let (problem, options) = match aim {
        Aim::Reach { target_m } => {
            let reach = Reach::new(target_m, model.mu_tip).map_err(|e| format!("target_m: {e}"))?;
            let problem =
                Problem::new(energy.clone(), reach).map_err(|e| format!("target_m: {e}"))?;
            (problem, model.optimizer.clone())
        }
        Aim::Grasp { center_m, radius_m } => {
            let grasp = Grasp::paper(center_m, radius_m).map_err(|e| format!("object: {e}"))?;
            let problem =
                Problem::new(energy.clone(), grasp).map_err(|e| format!("object: {e}"))?;
            (problem, Grasp::optimizer_options())
        }
    };
    let options = OptimizerOptions { cancel: Some(cancel.clone()), ..options };
    match optimize(&problem, &options) {
        Ok(solution) => Ok(Some(solution)),
        Err(OptimizeError::Cancelled) => Ok(None),
        Err(e) => Err(format!("optimiser: {e}")),
    }
}

/// Runs `request` from `arm` (its state is updated to where the arm is left), writing
/// Server-Sent Events to `out`. `cancel` is checked between the optimiser's iterations,
/// between frames and while waiting. `received`: when the request's head came in.
pub fn run(
    model: &Model,
    request: &PlanRequest,
    arm_state: &mut Option<ArmState>,
    out: &mut dyn Write,
    cancel: &CancelFlag,
    received: Instant,
) -> End {
    match stream(model, request, arm_state, out, cancel, received) {
        Ok(end) => end,
        Err(Failure::Io) => End::Disconnected,
        Err(Failure::Refused(message)) => {
            let _ = event(out, "end", &json!({ "reason": "failed", "message": message }));
            End::Failed
        }
    }
}

enum Failure {
    Io,
    Refused(String),
}

impl From<std::io::Error> for Failure {
    fn from(_: std::io::Error) -> Self {
        Failure::Io
    }
}

fn stream(
    model: &Model,
    request: &PlanRequest,
    arm_state: &mut Option<ArmState>,
    out: &mut dyn Write,
    cancel: &CancelFlag,
    received: Instant,
) -> Result<End, Failure> {
    let asked = Instant::now();
    let arm = Arm { elements: request.elements, ..model.arm.clone() };
    let energy = StoredEnergy::octopus(arm.clone(), &model.muscles)
        .map_err(|e| Failure::Refused(format!("elements: {e}")))?;
    let Some(solution) = solve(model, &energy, request.aim, cancel).map_err(Failure::Refused)?
    else {
        // A newer plan came while this one was optimising: no plan, no frame, the arm as it was.
        let wall = asked.elapsed().as_secs_f64();
        event(
            out,
            "end",
            &json!({ "reason": End::Cancelled.name(), "simulated_s": 0.0, "wall_seconds": wall }),
        )?;
        return Ok(End::Cancelled);
    };
    let tip = solution.static_tip();
    let (task, aim_point) = match request.aim {
        Aim::Reach { target_m } => ("reach", target_m),
        Aim::Grasp { .. } => ("grasp", [tip.x, tip.y]),
    };
    let tip_error = (tip.x - aim_point[0]).hypot(tip.y - aim_point[1]);
    let nodes = drawn_nodes(arm.elements + 1);
    let report = &solution.report;
    let mut plan = json!({
        "task": task,
        "activations": (0..solution.activations.muscles())
            .map(|m| solution.activations.profile(m))
            .collect::<Vec<_>>(),
        "cost_m": solution.cost.total,
        "activation_cost_m": solution.cost.activation,
        "task_cost_m": solution.cost.task,
        "static_tip_m": [tip.x, tip.y, tip.theta],
        "optimizer": {
            "method": report.method.name(),
            "seconds": report.seconds,
            "iterations": report.iterations,
            "converged": report.converged,
            "kkt_residual": report.kkt_residual,
        },
    });
    match request.aim {
        Aim::Reach { target_m } => {
            plan["target_m"] = json!(target_m);
            plan["tip_error_m"] = json!(tip_error);
            plan["reachable"] = json!(tip_error <= REACHED);
        }
        Aim::Grasp { center_m, radius_m } => {
            plan["object"] = json!({ "center_m": center_m, "radius_m": radius_m });
            plan["tip_error_m"] = json!(0.0);
            plan["reachable"] = json!(true);
        }
    }
    event(
        out,
        "plan",
        &json!({ "solution": plan, "arm": ArmView::of(&arm, &nodes), "frame_rate_hz": FRAME_RATE }),
    )?;

    let parameters = Parameters {
        time_step: model.dt,
        damping: Damping::MassProportional { rate: request.damping_rate_per_s },
        ..Parameters::default()
    };
    let refused = |e: octoarm::dynamics_sim::SimError| Failure::Refused(format!("simulator: {e}"));
    let fresh =
        || Simulator::new(&energy, Schedule::constant(solution.activations.clone()), parameters);
    let mut sim = match arm_state.take() {
        Some(mut s) if s.elements == arm.elements && !request.reset => {
            if s.damping_rate_per_s == request.damping_rate_per_s {
                s.simulator.set_activations(&solution.activations).map_err(refused)?;
                s.simulator
            } else {
                let state: State = s.simulator.state().clone();
                fresh().and_then(|sim| sim.with_state(state)).map_err(refused)?
            }
        }
        _ => fresh().map_err(refused)?,
    };
    // No samples are kept: the frames are read from the simulator's state.
    let mut rec = Recording::new(RecordOptions {
        sampling: Sampling::EverySteps(u64::MAX),
        shape: false,
        probe_times: Vec::new(),
    });
    let frames = (request.duration_s * FRAME_RATE).round().max(1.0) as u64;
    let (clock, t0) = (Instant::now(), sim.time());
    let mut first_sent: Option<Instant> = None;
    let mut end = End::Finished;
    let mut failure = None;
    for k in 1..=frames {
        if cancel.is_cancelled() {
            end = End::Cancelled;
            break;
        }
        let t = k as f64 / FRAME_RATE;
        if let Err(e) = sim.run_until(t0 + t, &mut rec) {
            failure = Some(format!("simulation: {e}"));
            break;
        }
        rec.samples.clear();
        let poses = sim.state().poses();
        let energy_j = sim.energy().total();
        let now_tip = sim.state().tip();
        // Pace: frame k is due (t_k − t_1) / speed after the first was sent. A cancel
        // while waiting still sends the frame, so the next plan starts where the arm was shown.
        if let Some(first) = first_sent {
            let due = first + Duration::from_secs_f64((t - 1.0 / FRAME_RATE) / request.speed);
            while Instant::now() < due && !cancel.is_cancelled() {
                std::thread::sleep((due - Instant::now()).min(Duration::from_millis(2)));
            }
        }
        let mut frame = json!({
            "frame": Frame::of(t, &poses, &nodes),
            "energy_J": energy_j,
            "tip_error_m": (now_tip.x - aim_point[0]).hypot(now_tip.y - aim_point[1]),
        });
        if first_sent.is_none() {
            // The server's share of the re-plan latency: request to the first frame.
            frame["job_s"] = json!(received.elapsed().as_secs_f64());
        }
        let sent = event(out, "frame", &frame);
        if sent.is_err() {
            end = End::Disconnected;
            break;
        }
        first_sent.get_or_insert_with(Instant::now);
    }
    let simulated = sim.time() - t0;
    if failure.is_none() {
        *arm_state = Some(ArmState {
            elements: arm.elements,
            damping_rate_per_s: request.damping_rate_per_s,
            simulator: sim,
        });
    }
    if let Some(message) = failure {
        return Err(Failure::Refused(message));
    }
    if end == End::Disconnected {
        return Ok(end);
    }
    let wall = clock.elapsed().as_secs_f64();
    let _ = event(
        out,
        "end",
        &json!({
            "reason": end.name(),
            "simulated_s": simulated,
            "wall_seconds": wall,
        }),
    );
    Ok(end)
}

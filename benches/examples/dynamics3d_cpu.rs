//! The step of `benches/dynamics3d.rs` (`coomm`, N = 100, all seven groups active, 0.02 s
//! into the response, Δt = 1e-5 s) timed by the process's CPU time (`/proc/self/stat`,
//! 10 ms ticks) as well as the wall clock: on a shared machine the criterion medians also
//! count the time other jobs held the core, the CPU time does not.
//!
//! `cargo run --release -p octoarm-benches --example dynamics3d_cpu -- [STEPS] [drag]`
//! (default 200,000 steps, about 0.6 s of CPU: the ticks resolve it to ±2 %).

use dynamics_sim::Schedule;
use dynamics_sim::spatial::{Drag, SpatialParameters, SpatialSimulator};
use muscle_energy::Activations;
use muscle_energy::spatial::{Preset, SpatialEnergy};
use std::hint::black_box;

/// Every group active, each with its own profile along the arm (as in the criterion bench).
fn activations(n: usize) -> Activations {
    let p = |a: f64, b: f64| (0..n).map(|j| a + b * j as f64 / n as f64).collect::<Vec<_>>();
    Activations::from_profiles(&[
        p(0.3, 0.2),
        p(0.2, 0.3),
        p(0.4, -0.2),
        p(0.1, 0.1),
        p(0.05, 0.2),
        p(0.3, -0.1),
        p(0.1, 0.2),
    ])
    .unwrap()
}

fn main() {
    let steps: u64 = std::env::args().nth(1).map_or(200_000, |s| s.parse().unwrap());
    let drag = std::env::args().nth(2).is_some().then_some(Drag::COOMM);
    let energy = SpatialEnergy::preset(Preset::Coomm);
    let params = SpatialParameters { drag, ..Default::default() };
    let mut sim =
        SpatialSimulator::new(&energy, Schedule::constant(activations(100)), params).unwrap();
    for _ in 0..2000 {
        sim.step().unwrap();
    }
    let cpu = || {
        let stat = std::fs::read_to_string("/proc/self/stat").unwrap();
        let f: Vec<&str> = stat.rsplit(')').next().unwrap().split_whitespace().collect();
        (f[11].parse::<f64>().unwrap() + f[12].parse::<f64>().unwrap()) / 100.0
    };
    let c0 = cpu();
    let t = std::time::Instant::now();
    for _ in 0..steps {
        black_box(&mut sim).step().unwrap();
    }
    let tip = sim.state().tip().position;
    eprintln!(
        "{:.3} us/step cpu, {:.3} us/step wall, tip {:?}",
        (cpu() - c0) * 1e6 / steps as f64,
        t.elapsed().as_secs_f64() * 1e6 / steps as f64,
        tip
    );
}

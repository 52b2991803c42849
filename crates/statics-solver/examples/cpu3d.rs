use muscle_energy::Activations;
use muscle_energy::spatial::{Preset, SpatialEnergy};
use statics_solver::spatial::solve_spatial;

fn ticks() -> f64 {
    let s = std::fs::read_to_string("/proc/thread-self/stat").unwrap();
    let rest = &s[s.rfind(')').unwrap() + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    (f[11].parse::<f64>().unwrap() + f[12].parse::<f64>().unwrap()) / 100.0
}

fn main() {
    let energy = SpatialEnergy::preset(Preset::Coomm);
    let mut x = 42u64;
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    let values: Vec<f64> = (0..7 * 100).map(|_| next()).collect();
    let acts = Activations::from_element_major(7, values).unwrap();
    let eq = solve_spatial(&energy, &acts).unwrap();
    println!("iterations {} tip {:?}", eq.iterations, eq.tip().position);

    let reps = 4000;
    let t0 = ticks();
    for _ in 0..reps {
        std::hint::black_box(solve_spatial(std::hint::black_box(&energy), &acts).unwrap());
    }
    let t1 = ticks();
    println!("CPU time per solve: {:.1} µs", (t1 - t0) / reps as f64 * 1e6);
}

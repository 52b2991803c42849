use bilevel_opt::OptimizerOptions;
use bilevel_opt::spatial::{SpatialProblem, SpatialReach, optimize_spatial};
use muscle_energy::spatial::{Preset, SpatialEnergy};
fn cpu() -> f64 {
    let s = std::fs::read_to_string("/proc/thread-self/stat").unwrap();
    let f: Vec<&str> = s.rsplit(')').next().unwrap().split_whitespace().collect();
    (f[11].parse::<f64>().unwrap() + f[12].parse::<f64>().unwrap()) / 100.0
}
fn main() {
    for t in [[0.01, 0.15, 0.06], [0.02, 0.02, 0.02]] {
        let runs = 60;
        let (c0, w0) = (cpu(), std::time::Instant::now());
        for _ in 0..runs {
            let p = SpatialProblem::new(
                SpatialEnergy::preset(Preset::Coomm),
                SpatialReach::paper(t).unwrap(),
            )
            .unwrap();
            std::hint::black_box(optimize_spatial(&p, &OptimizerOptions::default()).unwrap());
        }
        println!(
            "{t:?}: CPU {:.2} ms, wall {:.2} ms per solve",
            (cpu() - c0) / runs as f64 * 1e3,
            w0.elapsed().as_secs_f64() / runs as f64 * 1e3
        );
    }
}

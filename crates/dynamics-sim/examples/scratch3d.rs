use dynamics_sim::Schedule;
use dynamics_sim::spatial::*;
use muscle_energy::Activations;
use muscle_energy::spatial::{Preset, SpatialEnergy};
fn main() {
    let energy = SpatialEnergy::preset(Preset::Coomm);
    let u = Activations::uniform(&[0.3, 0.2, 0.4, 0.1, 0.05, 0.3, 0.1], 100).unwrap();
    let mut sim =
        SpatialSimulator::new(&energy, Schedule::constant(u), SpatialParameters::default())
            .unwrap();
    for _ in 0..200000 {
        sim.step().unwrap();
    }
    println!("{:?}", sim.state().tip().position);
}

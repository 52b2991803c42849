use muscle_energy::spatial::{Preset, SpatialEnergy};
use nalgebra::Vector3;
use rod_kinematics::spatial::SpatialStrain;
use std::time::Instant;
fn main() {
    let energy = SpatialEnergy::preset(Preset::Coomm);
    let u = vec![0.3; 7];
    let w: Vec<SpatialStrain> = (0..100)
        .map(|j| {
            SpatialStrain::new(
                Vector3::new(0.01, -0.02, 0.95 + 0.001 * j as f64),
                Vector3::new(5.0, -3.0, 10.0),
            )
        })
        .collect();
    let t = Instant::now();
    let mut acc = 0.0;
    for _ in 0..10000 {
        for j in 0..100 {
            acc += energy.element(j).stress(&w[j], &u)[2];
        }
    }
    println!("stress per step {:?} {acc}", t.elapsed() / 10000);
    let t = Instant::now();
    for _ in 0..10000 {
        for j in 0..100 {
            acc += energy.element(j).stress_and_upper_stiffness(&w[j], &u).0[2];
        }
    }
    println!("stress+Q per step {:?} {acc}", t.elapsed() / 10000);
}

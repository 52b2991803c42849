//! Benchmarks live in this folder as criterion targets; see `Cargo.toml`.

use muscle_energy::Activations;

/// Deterministic pseudo-random activations in [0, 1] of `groups` muscle groups in `n`
/// elements, element-major (xorshift from `seed`; no rand dependency), shared by the
/// planar and 3D statics benches so both draw the same kind of input.
pub fn random_activations(groups: usize, n: usize, seed: u64) -> Activations {
    let mut x = seed.max(1);
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    let values: Vec<f64> = (0..groups * n).map(|_| next()).collect();
    Activations::from_element_major(groups, values).expect("values in [0, 1]")
}

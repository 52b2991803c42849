//! Fixtures and random generators shared by the workspace's integration tests.
//!
//! - [`arm`] and [`energy`]: the paper's arm (Table I: L0 = 0.2 m, radius 12 → 1.2 mm,
//!   E = 10 kPa, G = 4E/9, ρ = 1050 kg/m³) with `n` elements, and its stored energy with
//!   the muscles of Table II (`W(w; u) = W^e(w) + Σ_m u^m W^m(w)`, eq. (7)).
//! - [`config`]: proptest settings with a fixed seed, so every run sees the same cases.
//! - [`strategies`]: strains and activations in the ranges the arm reaches.
//! - [`central_difference`], [`central_difference_4`]: the finite-difference rules the
//!   derivative tests use.
//!
//! A dev-dependency only (`publish = false`), of integration tests (`tests/`): a unit test
//! inside rod-kinematics or muscle-energy using it would see a second copy of that
//! crate's types.

use muscle_energy::{MuscleParameters, StoredEnergy};
use proptest::test_runner::{Config, RngSeed};
use rod_kinematics::Arm;

/// The seed of every proptest of the workspace.
pub const SEED: u64 = 2021;

/// Proptest settings: `cases` cases drawn from the fixed [`SEED`].
pub fn config(cases: u32) -> Config {
    Config { cases, rng_seed: RngSeed::Fixed(SEED), ..Config::default() }
}

/// The paper's arm (Table I) cut into `n` elements.
pub fn arm(n: usize) -> Arm {
    Arm { elements: n, ..Arm::default() }
}

/// The stored energy of [`arm`]`(n)` with the paper's muscles (Table II).
pub fn energy(n: usize) -> StoredEnergy {
    energy_with(n, &MuscleParameters::default())
}

/// The stored energy of [`arm`]`(n)` with the muscles `muscles`.
pub fn energy_with(n: usize, muscles: &MuscleParameters) -> StoredEnergy {
    StoredEnergy::octopus(arm(n), muscles).expect("the paper's arm is valid")
}

/// `(f(h) − f(−h)) / 2h`: the derivative at 0 of `f` (a function of the offset from the
/// point) to `O(h²)`.
pub fn central_difference(h: f64, mut f: impl FnMut(f64) -> f64) -> f64 {
    (f(h) - f(-h)) / (2.0 * h)
}

/// `(8 (f(h) − f(−h)) − (f(2h) − f(−2h))) / 12h`: the derivative at 0 to `O(h⁴)`,
/// for functions whose third derivative is large (stiff penalties).
pub fn central_difference_4(h: f64, mut f: impl FnMut(f64) -> f64) -> f64 {
    (8.0 * (f(h) - f(-h)) - (f(2.0 * h) - f(-2.0 * h))) / (12.0 * h)
}

/// A deterministic stream of numbers in `[0, 1)` (Knuth's MMIX LCG), for tests that need
/// random values outside a proptest.
#[derive(Clone, Debug)]
pub struct Lcg(pub u64);

impl Lcg {
    /// The next number in `[0, 1)`.
    pub fn next_unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

pub mod strategies {
    //! Proptest strategies for strains and activations of the paper's arm.

    use muscle_energy::Activations;
    use proptest::prelude::*;
    use rod_kinematics::{Arm, Strain};

    /// One activation in `[0, 1]`, hitting the bounds 0 and 1 a third of the time each.
    pub fn activation() -> impl Strategy<Value = f64> {
        prop_oneof![Just(0.0), Just(1.0), 0.0..=1.0f64]
    }

    /// A profile of `n` activations in `[0, 1]` (one muscle along the arm).
    pub fn profile(n: usize) -> impl Strategy<Value = Vec<f64>> {
        prop::collection::vec(0.0..=1.0f64, n)
    }

    /// Activations of the three muscles on `n` elements, each uniform in `[lo, hi]`.
    pub fn activations_in(n: usize, lo: f64, hi: f64) -> impl Strategy<Value = Activations> {
        prop::collection::vec(lo..=hi, 3 * n)
            .prop_map(|v| Activations::from_element_major(3, v).expect("3 n values"))
    }

    /// Activations of the three muscles on `n` elements in `[0, 1]`.
    pub fn activations(n: usize) -> impl Strategy<Value = Activations> {
        activations_in(n, 0.0, 1.0)
    }

    /// A strain of element `j` of `arm` the arm can reach: `ν1 ∈ nu1`, `|ν2| ≤ nu2`,
    /// and the curvature drawn as the dimensionless `φ_j κ` with `|φ_j κ| ≤ phi_kappa`
    /// (beyond 1.2 a longitudinal fibre at `2φ/3` stretches past 1.8 or below 0.2).
    pub fn strain(
        arm: &Arm,
        j: usize,
        nu1: std::ops::Range<f64>,
        nu2: f64,
        phi_kappa: f64,
    ) -> impl Strategy<Value = Strain> + use<> {
        let radius = arm.section(j).radius;
        (nu1, -nu2..nu2, -phi_kappa..phi_kappa)
            .prop_map(move |(a, b, c)| Strain::new(a, b, c / radius))
    }

    /// The strains of every element of `arm`, as [`strain`].
    pub fn strains(
        arm: &Arm,
        nu1: std::ops::Range<f64>,
        nu2: f64,
        phi_kappa: f64,
    ) -> impl Strategy<Value = Vec<Strain>> + use<> {
        (0..arm.elements).map(|j| strain(arm, j, nu1.clone(), nu2, phi_kappa)).collect::<Vec<_>>()
    }
}

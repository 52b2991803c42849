//! Damping models (docs/model.md, Dynamics) and the exact damped kick they give each unknown.

use crate::error::SimError;
use crate::state::LumpedMass;
use rod_kinematics::Arm;

/// How the arm dissipates energy: `D q̇` with `D` diagonal, so that
/// `dH/dt = −q̇ᵀ D q̇ ≤ 0` (Proposition 2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Damping {
    /// `D = c M`: force density `−c ρA ṙ`, couple density `−c ρI θ̇`, every unknown
    /// decaying at the same rate `rate` (the default, `c = 6 s⁻¹`, near-critical for the
    /// first bending mode).
    MassProportional {
        /// `c`, 1/s.
        rate: f64,
    },
    /// The paper's literal damping: force density `−γ ṙ` (γ in N·s/m²) and couple
    /// density `−γ θ̇` (γ in N·s), the same number `γ` for both (paper: 0.02). It lets
    /// the thin tip creep for minutes (docs/model.md, Dynamics).
    PerLength {
        /// `γ`, N·s/m² for forces and N·s for couples.
        gamma: f64,
    },
}

impl Default for Damping {
    fn default() -> Self {
        Self::MassProportional { rate: 6.0 }
    }
}

impl Damping {
    /// The paper's per-length damping, `γ = 0.02`.
    pub const PAPER: Damping = Damping::PerLength { gamma: 0.02 };

    /// No dissipation at all (H conserved up to the integrator's error).
    pub const NONE: Damping = Damping::MassProportional { rate: 0.0 };

    pub(crate) fn validate(&self) -> Result<(), SimError> {
        let (field, v) = match *self {
            Damping::MassProportional { rate } => ("damping.rate", rate),
            Damping::PerLength { gamma } => ("damping.gamma", gamma),
        };
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            Err(SimError::Parameter {
                field, value: v.to_string(), allowed: "a finite number ≥ 0"
            })
        }
    }

    /// Decay rates `λ` (1/s) of the translational and rotational velocity of every
    /// node (index 0, the clamped base, included for alignment).
    pub fn decay_rates(&self, arm: &Arm, mass: &LumpedMass) -> (Vec<f64>, Vec<f64>) {
        let n = arm.elements;
        match *self {
            Damping::MassProportional { rate } => (vec![rate; n + 1], vec![rate; n + 1]),
            Damping::PerLength { gamma } => {
                let l = arm.element_length();
                let share = |i: usize| if i == 0 || i == n { 0.5 * l } else { l };
                let per = |i: usize, m: f64| if m > 0.0 { gamma * share(i) / m } else { 0.0 };
                (
                    (0..=n).map(|i| per(i, mass.translational[i])).collect(),
                    (0..=n).map(|i| per(i, mass.rotational[i])).collect(),
                )
            }
        }
    }
}

/// The velocity update of one unknown over a step `h` with decay rate `λ` and mass `m`,
/// exact for a force held constant over the step:
/// `v ← e^(−λh) v + (1 − e^(−λh))/λ · f/m` (docs/model.md, Dynamics), i.e. `v ← decay · v + gain · f`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kick {
    /// `e^(−λh)`, dimensionless.
    pub decay: f64,
    /// `(1 − e^(−λh))/(λ m)`, s/kg (or s/(kg·m²) for a rotation); `h/m` when `λ = 0`.
    pub gain: f64,
}

impl Kick {
    /// The kick for step `h` (s), decay rate `lambda` (1/s), mass or inertia `mass`.
    pub fn new(h: f64, lambda: f64, mass: f64) -> Self {
        if lambda == 0.0 {
            Self { decay: 1.0, gain: h / mass }
        } else {
            Self { decay: (-lambda * h).exp(), gain: -(-lambda * h).exp_m1() / (lambda * mass) }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kick_is_the_exact_solution_of_the_damped_forced_velocity() {
        // m v' = f − λ m v from v0: v(h) = f/(λm) + (v0 − f/(λm)) e^{−λh}.
        let (h, lambda, m, f, v0) = (1e-3, 37.0, 0.2, 1.5, -0.3);
        let k = Kick::new(h, lambda, m);
        let exact = f / (lambda * m) + (v0 - f / (lambda * m)) * (-lambda * h).exp();
        assert!((k.decay * v0 + k.gain * f - exact).abs() < 1e-15);
        // Stiff limit: the velocity reaches the terminal value f/(λm), it is not frozen.
        let k = Kick::new(1e-5, 1e9, 1e-12);
        assert!((k.gain * 2e-9 - 2e-9 / (1e9 * 1e-12)).abs() < 1e-18 && k.decay == 0.0);
        assert_eq!(Kick::new(1e-5, 0.0, 2.0), Kick { decay: 1.0, gain: 5e-6 });
    }

    #[test]
    fn per_length_damping_is_stiffest_at_the_thin_tip() {
        let arm = Arm::default();
        let mass = LumpedMass::of(&arm, arm.density);
        let (lt, lr) = Damping::PAPER.decay_rates(&arm, &mass);
        assert!(lr[100] > 1e6 && lr[100] > lr[1] && lt[100] > lt[1]);
        assert!(Damping::MassProportional { rate: -1.0 }.validate().is_err());
        assert!(Damping::PerLength { gamma: f64::NAN }.validate().is_err());
    }
}

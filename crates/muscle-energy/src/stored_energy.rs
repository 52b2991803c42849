//! The total stored energy `W(w; u) = W^e(w) + Σ_m u^m W^m(w)` per element, its
//! gradient `P`, Hessian `Q` and activation derivative `∂P/∂u`, and the discrete
//! potential `V_h = Σ_j ℓ W(w_j; u_j)` (docs/model.md, Discretisation).

use crate::activation::Activations;
use crate::elastic::ElasticStiffness;
use crate::muscle::{Fiber, Muscle, MuscleParameters, octopus_muscles};
use nalgebra::{Matrix3, Vector3};
use rod_kinematics::{Arm, ArmError, Section, Strain};
use std::sync::Arc;

/// The arm's stored energy: its elastic sections and muscle fibres, element by element.
#[derive(Clone, Debug)]
pub struct StoredEnergy {
    arm: Arm,
    muscles: Vec<Arc<dyn Muscle>>,
    sections: Vec<Section>,
    elastic: Vec<ElasticStiffness>,
    /// Element-major: `fibers[j * M + m]`.
    fibers: Vec<Fiber>,
}

/// The stored energy of one element, evaluated at a strain and activations.
#[derive(Clone, Copy, Debug)]
pub struct ElementEnergy<'a> {
    /// The element's midpoint cross-section.
    pub section: Section,
    /// Its elastic stiffnesses.
    pub elastic: ElasticStiffness,
    /// One fibre per muscle.
    pub fibers: &'a [Fiber],
}

impl StoredEnergy {
    /// The arm `arm` carrying `muscles`. Fails if `arm` is out of range.
    pub fn new(arm: Arm, muscles: Vec<Box<dyn Muscle>>) -> Result<Self, ArmError> {
        Self::with_muscles(arm, muscles.into_iter().map(Arc::from).collect())
    }

    /// The same arm and muscles on a mesh of `elements` elements (e.g. a coarse one for a
    /// starting point). Fails if `elements` is out of range for the arm.
    pub fn remeshed(&self, elements: usize) -> Result<Self, ArmError> {
        Self::with_muscles(Arm { elements, ..self.arm.clone() }, self.muscles.clone())
    }

    fn with_muscles(arm: Arm, muscles: Vec<Arc<dyn Muscle>>) -> Result<Self, ArmError> {
        arm.validate()?;
        let sections = arm.sections();
        let elastic = sections.iter().map(|s| ElasticStiffness::of(&arm, s)).collect();
        let fibers =
            sections.iter().flat_map(|s| muscles.iter().map(move |m| m.fiber(s))).collect();
        Ok(Self { arm, muscles, sections, elastic, fibers })
    }

    /// The paper's arm: `arm` with the three muscles of Table II.
    pub fn octopus(arm: Arm, muscles: &MuscleParameters) -> Result<Self, ArmError> {
        Self::new(arm, octopus_muscles(muscles))
    }

    /// The arm's parameters.
    pub fn arm(&self) -> &Arm {
        &self.arm
    }

    /// Number of elements N.
    pub fn elements(&self) -> usize {
        self.arm.elements
    }

    /// Number of muscles M.
    pub fn muscle_count(&self) -> usize {
        self.muscles.len()
    }

    /// The muscles, in activation order.
    pub fn muscles(&self) -> impl Iterator<Item = &dyn Muscle> {
        self.muscles.iter().map(|m| m.as_ref())
    }

    /// Element `j`'s stored energy.
    #[inline]
    pub fn element(&self, j: usize) -> ElementEnergy<'_> {
        let m = self.muscles.len();
        ElementEnergy {
            section: self.sections[j],
            elastic: self.elastic[j],
            fibers: &self.fibers[j * m..(j + 1) * m],
        }
    }

    /// The discrete potential `V_h = Σ_j ℓ W(w_j; u_j)`, J.
    pub fn potential(&self, strains: &[Strain], activations: &Activations) -> f64 {
        let l = self.arm.element_length();
        strains
            .iter()
            .enumerate()
            .map(|(j, w)| l * self.element(j).energy(w, activations.element(j)))
            .sum()
    }
}

impl ElementEnergy<'_> {
    /// `W(w; u)`, J/m.
    #[inline]
    pub fn energy(&self, w: &Strain, u: &[f64]) -> f64 {
        let mut e = self.elastic.energy(w.nu1, w.nu2, w.kappa);
        for (f, &a) in self.fibers.iter().zip(u) {
            e += a * f.capacity * f.curve.integral(f.stretch(w));
        }
        e
    }

    /// `P = ∂W/∂w = (n1, n2, m)`: internal force (N) and couple (N·m), eqs. (8) and (13).
    #[inline]
    pub fn stress(&self, w: &Strain, u: &[f64]) -> Vector3<f64> {
        let k = &self.elastic;
        let mut p = Vector3::new(k.ea * (w.nu1 - 1.0), k.ga * w.nu2, k.ei * w.kappa);
        for (f, &a) in self.fibers.iter().zip(u) {
            p += f.gradient * (a * f.capacity * f.curve.force(f.stretch(w)));
        }
        p
    }

    /// `Q = ∂P/∂w` (Definition 2). At a kink of `f_l` the one-sided value from inside
    /// the active range is returned.
    #[inline]
    pub fn stiffness(&self, w: &Strain, u: &[f64]) -> Matrix3<f64> {
        self.stress_and_stiffness(w, u).1
    }

    /// `P` and `Q` together (one evaluation of each fibre).
    #[inline]
    pub fn stress_and_stiffness(&self, w: &Strain, u: &[f64]) -> (Vector3<f64>, Matrix3<f64>) {
        let k = &self.elastic;
        let mut p = Vector3::new(k.ea * (w.nu1 - 1.0), k.ga * w.nu2, k.ei * w.kappa);
        // The upper triangle of Q: q00, q01, q02, q11, q12, q22.
        let mut q = [k.ea, 0.0, 0.0, k.ga, 0.0, k.ei];
        for (f, &a) in self.fibers.iter().zip(u) {
            let (force, slope) = f.curve.force_and_slope(f.stretch(w));
            let scale = a * f.capacity;
            let g = &f.gradient;
            p += g * (scale * force);
            let s = scale * slope;
            add_outer(&mut q, g, s);
        }
        let q = Matrix3::new(q[0], q[1], q[2], q[1], q[3], q[4], q[2], q[4], q[5]);
        (p, q)
    }

    /// `P` at the rest strain and the upper triangle of the secant stiffness
    /// `Q̃ = diag(EA, GA, EI) + Σ_m u^m cap_m max(0, f_l'(ν^m_rest − shortening)) g_m g_mᵀ`
    /// (each fibre as stiff as it is `shortening` below its rest stretch; positive
    /// definite): a solver's linear system for a first step from rest that sees the
    /// muscles' stiffness where a muscle that pulls goes (at the rest stretch the Hill
    /// curve is flat). `(q, p)`, `q` as `[q00, q01, q02, q11, q12, q22]`.
    #[inline]
    pub fn secant_system(&self, u: &[f64], shortening: f64) -> ([f64; 6], [f64; 3]) {
        let k = &self.elastic;
        let mut p = [0.0; 3];
        let mut q = [k.ea, 0.0, 0.0, k.ga, 0.0, k.ei];
        for (f, &a) in self.fibers.iter().zip(u) {
            let rest = f.offset + f.gradient.x;
            let scale = a * f.capacity;
            let g = &f.gradient;
            let t = scale * f.curve.force_and_slope(rest).0;
            p[0] += g.x * t;
            p[1] += g.y * t;
            p[2] += g.z * t;
            let s = scale * f.curve.force_and_slope(rest - shortening).1.max(0.0);
            add_outer(&mut q, g, s);
        }
        (q, p)
    }

    /// An upper bound on `Q` over all strains: every fibre at the steepest rising slope
    /// of its curve, `Q̂ = diag(EA, GA, EI) + Σ_m u^m cap_m max(0, max f_l') g_m g_mᵀ`
    /// (so `Q(w; u) ≤ Q̂` for every `w` where `f_l` is differentiable). Used to bound
    /// the highest vibration frequency of the arm for the dynamics' time step.
    pub fn stiffness_bound(&self, u: &[f64]) -> Matrix3<f64> {
        let k = &self.elastic;
        let mut q = Matrix3::from_diagonal(&Vector3::new(k.ea, k.ga, k.ei));
        for (f, &a) in self.fibers.iter().zip(u) {
            q += f.gradient * f.gradient.transpose() * (a * f.capacity * f.curve.max_slope());
        }
        q
    }

    /// `W^m(w)` of muscle `m` (J/m), so that `W = W^e + Σ u^m W^m`.
    #[inline]
    pub fn muscle_energy(&self, w: &Strain, m: usize) -> f64 {
        let f = &self.fibers[m];
        f.capacity * f.curve.integral(f.stretch(w))
    }

    /// `∂W^m/∂w = ∂P/∂u^m`: the force and couple of muscle `m` at full activation
    /// (Proposition 1).
    #[inline]
    pub fn muscle_stress(&self, w: &Strain, m: usize) -> Vector3<f64> {
        let f = &self.fibers[m];
        f.gradient * (f.capacity * f.curve.force(f.stretch(w)))
    }

    /// Whether some fibre stretch lies within `margin` of a kink of its curve.
    pub fn near_kink(&self, w: &Strain, margin: f64) -> bool {
        self.fibers.iter().any(|f| {
            let z = f.stretch(w);
            f.curve.kinks().iter().any(|k| (z - k).abs() < margin)
        })
    }
}

/// `q += s g gᵀ` on the upper triangle `q = [q00, q01, q02, q11, q12, q22]`.
#[inline]
fn add_outer(q: &mut [f64; 6], g: &Vector3<f64>, s: f64) {
    q[0] += g.x * g.x * s;
    q[1] += g.x * g.y * s;
    q[2] += g.x * g.z * s;
    q[3] += g.y * g.y * s;
    q[4] += g.y * g.z * s;
    q[5] += g.z * g.z * s;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The arm remeshed is the arm built on that mesh: the same sections, stiffnesses and
    /// fibres element by element.
    #[test]
    fn remeshed_energy_is_the_energy_built_on_that_mesh() {
        let muscles = MuscleParameters::default();
        let fine = StoredEnergy::octopus(Arm::default(), &muscles).unwrap();
        let coarse = fine.remeshed(20).unwrap();
        let built =
            StoredEnergy::octopus(Arm { elements: 20, ..Arm::default() }, &muscles).unwrap();
        assert_eq!(coarse.elements(), 20);
        assert_eq!(coarse.arm(), built.arm());
        for j in 0..20 {
            let (a, b) = (coarse.element(j), built.element(j));
            assert_eq!((a.section, a.elastic), (b.section, b.elastic), "element {j}");
            assert_eq!(a.fibers, b.fibers, "element {j}");
        }
        assert!(fine.remeshed(0).is_err());
    }
}

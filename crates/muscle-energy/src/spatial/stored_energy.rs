//! The spatial arm's stored energy per element, `W(w; u) = Wᵉ(w) + Σ_g u_g Σ_{f ∈ g} W_f(w)`,
//! its gradient `P ∈ R⁶`, Hessian `Q ∈ R⁶ˣ⁶` and `∂P/∂u_g`, and the discrete potential
//! `V_h = Σ_j ℓ W(w_j; u_j)`.

use super::chunk::{FibreChunk, LaneSums};
use super::fibre::{Fibre, FibreGeometry};
use super::groups::{FibreLaw, GroupKind, MuscleGroup, Preset, TransverseLaw, helix_rate};
use crate::activation::Activations;
use nalgebra::{Matrix6, Vector3, Vector6};
use rod_kinematics::ArmError;
use rod_kinematics::spatial::{SpatialArm, SpatialSection, SpatialStrain};
use std::f64::consts::FRAC_PI_2;

/// The elastic stiffness of one section: `diag(S)` (N) and `diag(B)` (N·m²).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialStiffness {
    /// `(α_c G A, α_c G A, E A)`, N.
    pub shear_stretch: Vector3<f64>,
    /// `(E I, E I, G J)`, N·m².
    pub bend_twist: Vector3<f64>,
}

impl SpatialStiffness {
    /// The stiffness of `section` in `arm`'s material.
    pub fn of(arm: &SpatialArm, section: &SpatialSection) -> Self {
        let shear = arm.shear_coefficient * arm.shear_modulus * section.area;
        let bend = arm.youngs_modulus * section.inertia;
        Self {
            shear_stretch: Vector3::new(shear, shear, arm.youngs_modulus * section.area),
            bend_twist: Vector3::new(bend, bend, arm.shear_modulus * section.polar),
        }
    }

    /// The diagonal `(S, B)` of the elastic Hessian.
    #[inline]
    pub fn diagonal(&self) -> Vector6<f64> {
        let (s, b) = (self.shear_stretch, self.bend_twist);
        Vector6::new(s.x, s.y, s.z, b.x, b.y, b.z)
    }
}

/// The spatial arm's stored energy: sections, elastic stiffnesses and fibres per element.
#[derive(Clone, Debug)]
pub struct SpatialEnergy {
    arm: SpatialArm,
    groups: Vec<MuscleGroup>,
    sections: Vec<SpatialSection>,
    elastic: Vec<SpatialStiffness>,
    fibres: Vec<Fibre>,
    /// Element `j`'s fibres are `fibres[starts[j]..starts[j + 1]]`.
    starts: Vec<usize>,
    /// The exact-law off-centre fibres again, packed four to a chunk.
    chunks: Vec<FibreChunk>,
    /// Element `j`'s chunks are `chunks[chunk_starts[j]..chunk_starts[j + 1]]`.
    chunk_starts: Vec<usize>,
    /// Whether every element has the fibres of element 0 in the same order: the same
    /// groups, kinds, laws and curves (the sections may differ).
    uniform_layout: bool,
}

/// The stored energy of one element.
#[derive(Clone, Copy, Debug)]
pub struct SpatialElement<'a> {
    /// The element's midpoint section.
    pub section: SpatialSection,
    /// Its elastic stiffness.
    pub elastic: SpatialStiffness,
    /// Its fibres, each naming its group.
    pub fibres: &'a [Fibre],
    /// Its exact-law off-centre fibres packed for lane-wise evaluation (the same fibres
    /// as in `fibres`; [`SpatialElement::energy`] and
    /// [`SpatialElement::stress_and_stiffness`] evaluate them from here).
    pub chunks: &'a [FibreChunk],
}

impl SpatialEnergy {
    /// `arm` carrying `groups` (activation order = `groups` order).
    pub fn new(arm: SpatialArm, groups: Vec<MuscleGroup>) -> Result<Self, ArmError> {
        arm.validate()?;
        let sections = arm.sections();
        let elastic = sections.iter().map(|s| SpatialStiffness::of(&arm, s)).collect();
        let mut fibres = Vec::new();
        let mut starts = vec![0];
        let mut chunks = Vec::new();
        let mut chunk_starts = vec![0];
        for section in &sections {
            for (g, group) in groups.iter().enumerate() {
                push_fibres(&arm, section, g, group, &mut fibres);
            }
            chunks.extend(FibreChunk::pack(&fibres[*starts.last().expect("starts at 0")..]));
            starts.push(fibres.len());
            chunk_starts.push(chunks.len());
        }
        let layout = |j: usize| {
            fibres[starts[j]..starts[j + 1]].iter().map(|f: &Fibre| {
                let kind = match f.geometry {
                    FibreGeometry::Offset { law, .. } => (false, law == FibreLaw::Exact),
                    FibreGeometry::Transverse(law) => (true, law == TransverseLaw::Exact),
                };
                (f.group, kind, f.curve)
            })
        };
        let uniform_layout = (1..sections.len()).all(|j| layout(j).eq(layout(0)));
        Ok(Self {
            arm,
            groups,
            sections,
            elastic,
            fibres,
            starts,
            chunks,
            chunk_starts,
            uniform_layout,
        })
    }

    /// A preset's arm and muscles.
    pub fn preset(preset: Preset) -> Self {
        Self::new(preset.arm(), preset.groups()).expect("the presets are valid arms")
    }

    /// A preset's muscles on `arm` (e.g. the preset's arm with one value overridden).
    pub fn preset_on(preset: Preset, arm: SpatialArm) -> Result<Self, ArmError> {
        Self::new(arm, preset.groups())
    }

    /// Whether every element has the same fibres (groups, kinds, stretch laws, curves) in
    /// the same order as element 0, only its section differing: then elements can share
    /// SIMD lanes ([`SpatialLanes`](super::SpatialLanes)).
    pub fn uniform_layout(&self) -> bool {
        self.uniform_layout
    }

    /// The arm's parameters.
    pub fn arm(&self) -> &SpatialArm {
        &self.arm
    }

    /// Number of elements N.
    pub fn elements(&self) -> usize {
        self.arm.elements
    }

    /// The muscle groups, in activation order.
    pub fn groups(&self) -> &[MuscleGroup] {
        &self.groups
    }

    /// Number of groups (activation fields).
    pub fn group_count(&self) -> usize {
        self.groups.len()
    }

    /// The index of the group called `name`.
    pub fn group_index(&self, name: &str) -> Option<usize> {
        self.groups.iter().position(|g| g.name == name)
    }

    /// Element `j`'s stored energy.
    #[inline]
    pub fn element(&self, j: usize) -> SpatialElement<'_> {
        SpatialElement {
            section: self.sections[j],
            elastic: self.elastic[j],
            fibres: &self.fibres[self.starts[j]..self.starts[j + 1]],
            chunks: &self.chunks[self.chunk_starts[j]..self.chunk_starts[j + 1]],
        }
    }

    /// `V_h = Σ_j ℓ W(w_j; u_j)`, J.
    pub fn potential(&self, strains: &[SpatialStrain], activations: &Activations) -> f64 {
        let l = self.arm.element_length();
        strains
            .iter()
            .enumerate()
            .map(|(j, w)| l * self.element(j).energy(w, activations.element(j)))
            .sum()
    }
}

/// The symmetric matrix whose upper triangle is `q`'s.
#[inline]
pub fn symmetric(q: &[[f64; 6]; 6]) -> Matrix6<f64> {
    Matrix6::from_fn(|i, k| if i <= k { q[i][k] } else { q[k][i] })
}

fn push_fibres(
    arm: &SpatialArm,
    section: &SpatialSection,
    g: usize,
    group: &MuscleGroup,
    out: &mut Vec<Fibre>,
) {
    let capacity = group.max_stress * group.area_fraction * section.area;
    match &group.kind {
        GroupKind::Transverse { law } => out.push(Fibre {
            group: g,
            capacity,
            geometry: FibreGeometry::Transverse(*law),
            curve: group.curve,
        }),
        GroupKind::Helical { angles, offset_fraction, turns, law } => {
            let rate = helix_rate(*turns, arm.length);
            let (rho, phi, dphi) = (*offset_fraction, section.radius, section.radius_slope);
            for &theta in angles {
                let (sin, cos) = quarter_exact_sin_cos(theta, rate * section.s);
                let x = Vector3::new(cos, sin, 0.0) * (rho * phi);
                let dx = match law {
                    FibreLaw::Exact => {
                        Vector3::new(cos, sin, 0.0) * (rho * dphi)
                            + Vector3::new(-sin, cos, 0.0) * (rho * phi * rate)
                    }
                    FibreLaw::Linear => Vector3::zeros(),
                };
                let rest = (Vector3::z() + dx).norm();
                out.push(Fibre {
                    group: g,
                    capacity,
                    geometry: FibreGeometry::Offset { x, dx, rest, law: *law },
                    curve: group.curve,
                });
            }
        }
    }
}

/// `sin` and `cos` of `θ₀ + δ`, with the whole quarter turns of `θ₀` applied exactly, so
/// that fibres at `kπ/2` sit exactly on the axes of the section and the quarter-turn
/// symmetry of the arm holds to round-off.
fn quarter_exact_sin_cos(theta: f64, delta: f64) -> (f64, f64) {
    let quarters = (theta / FRAC_PI_2).round();
    let (sin, cos) = (theta - quarters * FRAC_PI_2 + delta).sin_cos();
    match (quarters as i64).rem_euclid(4) {
        0 => (sin, cos),
        1 => (cos, -sin),
        2 => (-sin, -cos),
        _ => (-cos, sin),
    }
}

impl SpatialElement<'_> {
    /// `Wᵉ(w) = ½ (ν − e3)ᵀ S (ν − e3) + ½ κᵀ B κ`, J/m.
    #[inline]
    pub fn elastic_energy(&self, w: &SpatialStrain) -> f64 {
        let e = w.nu - Vector3::z();
        let k = &self.elastic;
        0.5 * (e.component_mul(&e).dot(&k.shear_stretch)
            + w.kappa.component_mul(&w.kappa).dot(&k.bend_twist))
    }

    /// `W(w; u)`, J/m, `u` one activation per group.
    #[inline]
    pub fn energy(&self, w: &SpatialStrain, u: &[f64]) -> f64 {
        let mut e = self.elastic_energy(w);
        for f in self.fibres.iter().filter(|f| !f.is_chunked()) {
            let a = u[f.group];
            if a != 0.0 {
                e += a * f.energy(w);
            }
        }
        for c in self.chunks {
            e += c.energy(w, u);
        }
        e
    }

    /// `P = ∂W/∂w = (n, m)`: internal force (N) and couple (N·m), material components.
    #[inline]
    pub fn stress(&self, w: &SpatialStrain, u: &[f64]) -> Vector6<f64> {
        let k = &self.elastic;
        let n = (w.nu - Vector3::z()).component_mul(&k.shear_stretch);
        let m = w.kappa.component_mul(&k.bend_twist);
        let mut p = Vector6::new(n.x, n.y, n.z, m.x, m.y, m.z);
        for f in self.fibres {
            let a = u[f.group];
            if a != 0.0 {
                p += f.stress(w) * a;
            }
        }
        p
    }

    /// `P` and `Q = ∂P/∂w` together. At a kink of `f_l` the one-sided value from inside
    /// the active range is returned.
    #[inline]
    pub fn stress_and_stiffness(
        &self,
        w: &SpatialStrain,
        u: &[f64],
    ) -> (Vector6<f64>, Matrix6<f64>) {
        let (p, q) = self.stress_and_upper_stiffness(w, u);
        (p, symmetric(&q))
    }

    /// `P` and the upper triangle of `Q` (`q[i][k]` for `i ≤ k`; below it zero), as
    /// [`SpatialElement::stress_and_stiffness`] without filling the lower triangle (what
    /// a Newton step needs).
    #[inline]
    pub fn stress_and_upper_stiffness(
        &self,
        w: &SpatialStrain,
        u: &[f64],
    ) -> (Vector6<f64>, [[f64; 6]; 6]) {
        let k = &self.elastic;
        let n = (w.nu - Vector3::z()).component_mul(&k.shear_stretch);
        let m = w.kappa.component_mul(&k.bend_twist);
        let mut p = Vector6::new(n.x, n.y, n.z, m.x, m.y, m.z);
        let mut q = [[0.0; 6]; 6];
        let d = k.diagonal();
        for i in 0..6 {
            q[i][i] = d[i];
        }
        for f in self.fibres.iter().filter(|f| !f.is_chunked()) {
            let a = u[f.group];
            if a != 0.0 {
                f.accumulate(w, a, &mut p, &mut q);
            }
        }
        let mut sums = LaneSums::default();
        for c in self.chunks {
            c.accumulate(w, u, &mut sums);
        }
        sums.finish(&mut p, &mut q);
        (p, q)
    }

    /// `Q = ∂P/∂w`.
    #[inline]
    pub fn stiffness(&self, w: &SpatialStrain, u: &[f64]) -> Matrix6<f64> {
        self.stress_and_stiffness(w, u).1
    }

    /// `W_g(w)`: group `g`'s stored energy at full activation, J/m.
    pub fn group_energy(&self, w: &SpatialStrain, g: usize) -> f64 {
        self.fibres.iter().filter(|f| f.group == g).map(|f| f.energy(w)).sum()
    }

    /// `∂P/∂u_g` of every group at once into `out` (one entry per group).
    pub fn group_stresses(&self, w: &SpatialStrain, out: &mut [Vector6<f64>]) {
        out.fill(Vector6::zeros());
        for f in self.fibres {
            out[f.group] += f.stress(w);
        }
    }

    /// `∂P/∂u_g = ∂W_g/∂w`: group `g`'s force and couple at full activation.
    pub fn group_stress(&self, w: &SpatialStrain, g: usize) -> Vector6<f64> {
        self.fibres.iter().filter(|f| f.group == g).map(|f| f.stress(w)).sum()
    }
}

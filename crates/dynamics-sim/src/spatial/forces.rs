//! Nodal forces and torques `−∂V_h/∂(r, θ)`, `V_h = Σ_j ℓ W(w_j; u_j)` (docs/model.md,
//! "Dynamics in 3D"), through the SO(3) variations of the midpoint scheme.
//!
//! Element `j` joins nodes `j` and `j + 1` (director quaternions `q_j = Q_jᵀ`):
//! `exp(φ) = q_j⁻¹ q_{j+1}`, `κ = φ/ℓ`, the midpoint frame `q̄ = q_j h` with
//! `h = exp(φ/2)` (the normalised `1 + q_j⁻¹ q_{j+1}` in the hemisphere `w ≥ 0`), and
//! `ν = q̄⁻¹ (r_{j+1} − r_j)/ℓ`. A node's rotation is varied in its material frame,
//! `q_i ← q_i exp(δθ_i)` (`Q_i ← exp(−[δθ_i]×) Q_i`), so that
//! `δφ = J_r⁻¹(φ) δθ_{j+1} − J_l⁻¹(φ) δθ_j`, the midpoint frame turns by
//! `δη = hᵀ δθ_j + ½ J_r(φ/2) δφ` and `δν = [ν]× δη + q̄ᵀ δ(r_{j+1} − r_j)/ℓ`. With
//! `P = (n, m)` from muscle-energy, `a = ℓ n × ν` and `b = m + ½ J_r(φ/2)ᵀ a`:
//!
//! - `∂(ℓW)/∂r_{j+1} = −∂(ℓW)/∂r_j = q̄ n =: F_j` (the internal force, lab frame),
//! - `∂(ℓW)/∂θ_j = h a − J_r⁻¹(φ) b =: G_j` (material frame of node `j`),
//! - `∂(ℓW)/∂θ_{j+1} = J_r⁻ᵀ(φ) b =: H_j` (material frame of node `j + 1`),
//!
//! so node `i` feels the force `F_i − F_{i−1}` and the torque `−(H_{i−1} + G_i)`, with
//! the terms of the non-existent element `N` zero.

use super::lanes::ElementBlocks;
use muscle_energy::spatial::{SpatialElement, SpatialEnergy};
use nalgebra::{Quaternion, UnitQuaternion, Vector3, Vector6};
use rod_kinematics::spatial::SpatialStrain;
use rod_kinematics::spatial::rotation::{
    left_jacobian, left_jacobian_inverse, log_quaternion, right_jacobian_inverse,
};

/// One element's strain and the frames it is measured in.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ElementFrame {
    pub(crate) strain: SpatialStrain,
    /// `φ = ℓκ`, rad.
    pub(crate) phi: Vector3<f64>,
    /// `h = exp(φ/2)`.
    pub(crate) half: UnitQuaternion<f64>,
    /// `q̄ = q_j h`.
    pub(crate) mid: UnitQuaternion<f64>,
}

/// The frame of the element between the nodes with orientations `q0`, `q1` and
/// displacements (from the rest positions) `d0`, `d1` (m), element length `1/inv_l`.
#[inline]
pub(crate) fn element_frame(
    q0: &UnitQuaternion<f64>,
    q1: &UnitQuaternion<f64>,
    d0: &Vector3<f64>,
    d1: &Vector3<f64>,
    inv_l: f64,
) -> ElementFrame {
    let mut p = *(q0.inverse() * q1).quaternion();
    if p.w < 0.0 {
        p = -p;
    }
    let half = UnitQuaternion::new_normalize(Quaternion::new(1.0 + p.w, p.i, p.j, p.k));
    let phi = log_quaternion(&UnitQuaternion::new_unchecked(p));
    let mid = q0 * half;
    let e = Vector3::new(1.0, 0.0, 0.0) + (d1 - d0) * inv_l;
    let nu = mid.inverse_transform_vector(&e);
    ElementFrame { strain: SpatialStrain::new(nu, phi * inv_l), phi, half, mid }
}

/// `(F_j, G_j, H_j)` of the module docs for element stress `p = (n, m)` and length `l`.
#[inline]
pub(crate) fn element_loads(
    frame: &ElementFrame,
    p: &Vector6<f64>,
    l: f64,
) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let n = Vector3::new(p[0], p[1], p[2]);
    let m = Vector3::new(p[3], p[4], p[5]);
    let a = n.cross(&frame.strain.nu) * l;
    let b = m + left_jacobian(&(frame.phi * 0.5)) * a * 0.5;
    let force = frame.mid.transform_vector(&n);
    let tail = frame.half.transform_vector(&a) - right_jacobian_inverse(&frame.phi) * b;
    let head = left_jacobian_inverse(&frame.phi) * b;
    (force, tail, head)
}

/// The element loop's outputs: per element `F_j`, `G_j`, `H_j` and the strains.
#[derive(Clone, Debug)]
pub(crate) struct SpatialForces {
    pub(crate) length: f64,
    inv_length: f64,
    pub(crate) strains: Vec<SpatialStrain>,
    /// Midpoint frames `q̄_j`.
    pub(crate) mids: Vec<UnitQuaternion<f64>>,
    /// `F_j` (N + 1, entry N zero), N.
    pub(crate) force: Vec<Vector3<f64>>,
    /// `G_j` (N + 1, entry N zero), N·m.
    pub(crate) tail: Vec<Vector3<f64>>,
    /// `H_j` (N), N·m.
    pub(crate) head: Vec<Vector3<f64>>,
    /// The elements in SIMD blocks, when the energy's fibres fit lanes.
    blocks: Option<ElementBlocks>,
}

impl SpatialForces {
    pub(crate) fn new(energy: &SpatialEnergy) -> Self {
        let elements = energy.elements();
        let element_length = energy.arm().element_length();
        Self {
            blocks: ElementBlocks::new(energy),
            length: element_length,
            inv_length: 1.0 / element_length,
            strains: vec![SpatialStrain::REST; elements],
            mids: vec![UnitQuaternion::identity(); elements],
            force: vec![Vector3::zeros(); elements + 1],
            tail: vec![Vector3::zeros(); elements + 1],
            head: vec![Vector3::zeros(); elements],
        }
    }

    /// The strains (and midpoint frames) at the nodal displacements `d` and orientations `q`.
    pub(crate) fn strains_of(&mut self, d: &[Vector3<f64>], q: &[UnitQuaternion<f64>]) {
        for j in 0..self.head.len() {
            let f = element_frame(&q[j], &q[j + 1], &d[j], &d[j + 1], self.inv_length);
            self.strains[j] = f.strain;
            self.mids[j] = f.mid;
        }
    }

    /// Hands the element-major activations `u` to the SIMD blocks: call whenever the
    /// activations given to [`SpatialForces::evaluate`] change.
    pub(crate) fn load(&mut self, energy: &SpatialEnergy, u: &[f64]) {
        if let Some(b) = &mut self.blocks {
            b.load(energy, u);
        }
    }

    /// Every element's strain, stress and nodal loads at `d`, `q` with element-major
    /// activations `u` (one per group and element; the last ones [`SpatialForces::load`]ed).
    pub(crate) fn evaluate(
        &mut self,
        energy: &SpatialEnergy,
        u: &[f64],
        d: &[Vector3<f64>],
        q: &[UnitQuaternion<f64>],
    ) {
        if let Some(blocks) = &self.blocks {
            let n = self.head.len();
            blocks.evaluate(
                energy,
                u,
                self.length,
                d,
                q,
                &mut self.strains,
                &mut self.mids,
                &mut self.force[..n],
                &mut self.tail[..n],
                &mut self.head,
            );
            return;
        }
        let g = energy.group_count();
        let l = self.length;
        for j in 0..self.head.len() {
            let frame = element_frame(&q[j], &q[j + 1], &d[j], &d[j + 1], self.inv_length);
            let p = energy.element(j).stress(&frame.strain, &u[j * g..(j + 1) * g]);
            let (force, tail, head) = element_loads(&frame, &p, l);
            self.strains[j] = frame.strain;
            self.mids[j] = frame.mid;
            self.force[j] = force;
            self.tail[j] = tail;
            self.head[j] = head;
        }
    }

    /// The force (N, lab) and torque (N·m, material frame of the node) on node `i ≥ 1`
    /// after [`SpatialForces::evaluate`].
    #[inline]
    pub(crate) fn node(&self, i: usize) -> (Vector3<f64>, Vector3<f64>) {
        (self.force[i] - self.force[i - 1], -(self.head[i - 1] + self.tail[i]))
    }

    /// `V_h` and its elastic part (J) at the strains of the last evaluation.
    pub(crate) fn potential(&self, energy: &SpatialEnergy, u: &[f64]) -> (f64, f64) {
        let g = energy.group_count();
        let (mut total, mut elastic) = (0.0, 0.0);
        for (j, w) in self.strains.iter().enumerate() {
            let el: SpatialElement<'_> = energy.element(j);
            total += self.length * el.energy(w, &u[j * g..(j + 1) * g]);
            elastic += self.length * el.elastic_energy(w);
        }
        (total, elastic)
    }
}

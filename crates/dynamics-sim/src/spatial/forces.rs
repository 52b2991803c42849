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
//! the terms of the non-existent element `N` zero, and half the drag force of each of its
//! elements.

use super::environment::Drag;
use super::lanes::ElementBlocks;
use super::state::{SpatialState, padded_len};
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

/// The drag of an evaluation: COOMM's law and each element's scale (padded with zeros).
#[derive(Clone, Copy, Debug)]
pub(crate) struct DragLoad<'a> {
    pub(crate) law: &'a Drag,
    /// Per element `φ_j/(φ_ref ℓ)`, 1/m ([`Drag::element_scales`]), padded to the columns.
    pub(crate) scale: &'a [f64],
}

/// The element loop's outputs, by component and shifted by one node so that node `i`
/// reads its loads at `i` and `i + 1`: column index `j + 1` holds element `j`'s `F_j`,
/// `G_j`, `H_j` and drag force `D_j`; index 0 and every index past N hold zero.
#[derive(Clone, Debug)]
pub(crate) struct SpatialForces {
    pub(crate) length: f64,
    inv_length: f64,
    elements: usize,
    /// The strains of the last [`SpatialForces::strains_of`].
    pub(crate) strains: Vec<SpatialStrain>,
    /// `F_j` (lab), N.
    pub(crate) force: [Vec<f64>; 3],
    /// `G_j` (material frame of node `j`), N·m.
    pub(crate) tail: [Vec<f64>; 3],
    /// `H_j` (material frame of node `j + 1`), N·m.
    pub(crate) head: [Vec<f64>; 3],
    /// The drag force on element `j` (lab), N (zero without drag).
    pub(crate) drag: [Vec<f64>; 3],
    /// The elements in SIMD blocks, when the energy's fibres fit lanes.
    blocks: Option<ElementBlocks>,
}

/// The columns of one evaluation's outputs (see [`SpatialForces`]).
pub(crate) struct LoadColumns<'a> {
    pub(crate) force: &'a mut [Vec<f64>; 3],
    pub(crate) tail: &'a mut [Vec<f64>; 3],
    pub(crate) head: &'a mut [Vec<f64>; 3],
    pub(crate) drag: &'a mut [Vec<f64>; 3],
}

impl LoadColumns<'_> {
    /// Stores element `j`'s loads.
    #[inline]
    pub(crate) fn set(&mut self, j: usize, loads: [Vector3<f64>; 4]) {
        let [f, t, h, d] = loads;
        for k in 0..3 {
            self.force[k][j + 1] = f[k];
            self.tail[k][j + 1] = t[k];
            self.head[k][j + 1] = h[k];
            self.drag[k][j + 1] = d[k];
        }
    }
}

/// Element `j`'s `F_j`, `G_j`, `H_j` and drag force by the exact scalar code.
pub(crate) fn element_scalar(
    energy: &SpatialEnergy,
    u: &[f64],
    state: &SpatialState,
    drag: Option<DragLoad<'_>>,
    j: usize,
) -> [Vector3<f64>; 4] {
    let g = energy.group_count();
    let l = state.element_length;
    let (q0, q1) = (state.orientation_of(j), state.orientation_of(j + 1));
    let (d0, d1) = (state.displacement_of(j), state.displacement_of(j + 1));
    let frame = element_frame(&q0, &q1, &d0, &d1, 1.0 / l);
    let p = energy.element(j).stress(&frame.strain, &u[j * g..(j + 1) * g]);
    let (force, tail, head) = element_loads(&frame, &p, l);
    let drag = drag.map_or(Vector3::zeros(), |drag| {
        let mid = &frame.mid;
        let v = mid
            .inverse_transform_vector(&((state.velocity_of(j) + state.velocity_of(j + 1)) * 0.5));
        let length = l * frame.strain.nu.norm();
        mid.transform_vector(&drag.law.material_force(&v, length, drag.scale[j]))
    });
    [force, tail, head, drag]
}

impl SpatialForces {
    pub(crate) fn new(energy: &SpatialEnergy) -> Self {
        let elements = energy.elements();
        let element_length = energy.arm().element_length();
        let len = padded_len(elements);
        let zeros = || [vec![0.0; len], vec![0.0; len], vec![0.0; len]];
        Self {
            blocks: ElementBlocks::new(energy),
            length: element_length,
            inv_length: 1.0 / element_length,
            elements,
            strains: vec![SpatialStrain::REST; elements],
            force: zeros(),
            tail: zeros(),
            head: zeros(),
            drag: zeros(),
        }
    }

    /// The strains at `state`.
    pub(crate) fn strains_of(&mut self, state: &SpatialState) {
        for j in 0..self.elements {
            let (q0, q1) = (state.orientation_of(j), state.orientation_of(j + 1));
            let (d0, d1) = (state.displacement_of(j), state.displacement_of(j + 1));
            self.strains[j] = element_frame(&q0, &q1, &d0, &d1, self.inv_length).strain;
        }
    }

    /// Hands the element-major activations `u` to the SIMD blocks: call whenever the
    /// activations given to [`SpatialForces::evaluate`] change.
    pub(crate) fn load(&mut self, energy: &SpatialEnergy, u: &[f64]) {
        if let Some(b) = &mut self.blocks {
            b.load(energy, u);
        }
    }

    /// Every element's loads at `state` with element-major activations `u` (one per group
    /// and element; the last ones [`SpatialForces::load`]ed), and the drag if given.
    pub(crate) fn evaluate(
        &mut self,
        energy: &SpatialEnergy,
        u: &[f64],
        state: &SpatialState,
        drag: Option<DragLoad<'_>>,
    ) {
        let mut out = LoadColumns {
            force: &mut self.force,
            tail: &mut self.tail,
            head: &mut self.head,
            drag: &mut self.drag,
        };
        if let Some(blocks) = &self.blocks {
            blocks.evaluate(energy, u, state, drag, &mut out);
            return;
        }
        for j in 0..self.elements {
            out.set(j, element_scalar(energy, u, state, drag, j));
        }
    }

    /// The force (N, lab) and torque (N·m, material frame of the node) on node `i ≥ 1`
    /// after [`SpatialForces::evaluate`], without the drag.
    #[inline]
    pub(crate) fn node(&self, i: usize) -> (Vector3<f64>, Vector3<f64>) {
        let at = |c: &[Vec<f64>; 3], i: usize| Vector3::new(c[0][i], c[1][i], c[2][i]);
        (at(&self.force, i + 1) - at(&self.force, i), -(at(&self.head, i) + at(&self.tail, i + 1)))
    }

    /// `V_h` and its elastic part (J) at the strains of the last
    /// [`SpatialForces::strains_of`].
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

//! Reaching a point in space with the tip: `T = ½ μ_tip |r_N − r*|²`, optionally with
//! COOMM's orientation term `μ_Q (3 − tr(Q_N Q*ᵀ))` (COOMM's `−μ_Q tr(Q_N Q*ᵀ)` up to the
//! constant `3 μ_Q`, so that `T ≥ 0` and vanishes on the target).

use super::task::{NodeCurvature, NodeGradient, SpatialCurvatureRow, SpatialTask};
use crate::task::TaskError;
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use rod_kinematics::spatial::{SpatialArm, SpatialPose};

/// Task weight factors of the continuation stages ([`SpatialTask::relaxations`]): with
/// the full `μ_tip` the Newton method's fast basin around the optimum is tiny.
const STAGES: [f64; 3] = [1e-3, 1e-2, 1e-1];

/// A target frame for the tip, with its weight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TipOrientation {
    /// `Q*`: rows are the target directors `d1*, d2*, d3*` (lab components).
    pub directors: Matrix3<f64>,
    /// Weight `μ_Q`, m (COOMM: 1e3 with its `μ_r = 1e6`).
    pub mu_q: f64,
}

/// Reach `target` (m) with the tip node, weight `mu_tip` (1/m), and optionally turn the
/// tip frame toward `orientation`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialReach {
    /// Target position `r*`, m.
    pub target: Vector3<f64>,
    /// Weight `μ_tip`, 1/m (the paper: 1e5).
    pub mu_tip: f64,
    /// The orientation term, if any.
    pub orientation: Option<TipOrientation>,
}

impl SpatialReach {
    /// The paper's tip weight `μ_tip = 1e5` 1/m.
    pub const PAPER_MU_TIP: f64 = 1e5;

    /// Reach `target = [x, y, z]` (m) with weight `mu_tip` (1/m), no orientation term.
    /// NaN or infinite values and negative weights are errors naming the field.
    pub fn new(target: [f64; 3], mu_tip: f64) -> Result<Self, TaskError> {
        for (name, v) in ["target.x", "target.y", "target.z"].into_iter().zip(target) {
            if !v.is_finite() {
                return Err(TaskError::NotFinite { name, value: v });
            }
        }
        if !(mu_tip.is_finite() && mu_tip >= 0.0) {
            return Err(TaskError::OutOfRange {
                name: "mu_tip",
                value: mu_tip,
                allowed: "a finite number ≥ 0",
            });
        }
        Ok(Self { target: Vector3::from(target), mu_tip, orientation: None })
    }

    /// The paper's reach of `target` (m), `μ_tip = 1e5` 1/m.
    pub fn paper(target: [f64; 3]) -> Result<Self, TaskError> {
        Self::new(target, Self::PAPER_MU_TIP)
    }

    /// This reach with the orientation term toward the frame `directors` (rows
    /// `d1*, d2*, d3*`, a rotation to 1e-9) with weight `mu_q` (m, ≥ 0).
    pub fn with_orientation(self, directors: Matrix3<f64>, mu_q: f64) -> Result<Self, TaskError> {
        if !(mu_q.is_finite() && mu_q >= 0.0) {
            return Err(TaskError::OutOfRange {
                name: "mu_q",
                value: mu_q,
                allowed: "a finite number ≥ 0",
            });
        }
        let orthogonal = (directors * directors.transpose() - Matrix3::identity()).amax() <= 1e-9;
        if !(orthogonal && (directors.determinant() - 1.0).abs() <= 1e-9) {
            return Err(TaskError::OutOfRange {
                name: "orientation",
                value: directors.determinant(),
                allowed: "a rotation matrix (orthonormal rows, determinant 1 to 1e-9)",
            });
        }
        Ok(Self { orientation: Some(TipOrientation { directors, mu_q }), ..self })
    }

    /// Refuses a target inside the clamped base's cross-section (within the base radius
    /// of the origin).
    pub fn validate(&self, arm: &SpatialArm) -> Result<(), TaskError> {
        if self.target.norm() <= arm.radius_base {
            return Err(TaskError::TargetAtBase {
                x: self.target.x,
                y: self.target.y,
                base_radius: arm.radius_base,
            });
        }
        Ok(())
    }

    /// This task with both weights scaled by `factor` (a continuation stage).
    pub fn scaled(&self, factor: f64) -> Self {
        Self {
            mu_tip: self.mu_tip * factor,
            orientation: self.orientation.map(|o| TipOrientation { mu_q: o.mu_q * factor, ..o }),
            ..*self
        }
    }

    /// `T` at the tip pose `tip`, m.
    pub fn cost(&self, tip: &SpatialPose) -> f64 {
        let mut t = 0.5 * self.mu_tip * (tip.position - self.target).norm_squared();
        if let Some(o) = &self.orientation {
            t += o.mu_q * (3.0 - (tip.directors() * o.directors.transpose()).trace());
        }
        t
    }

    /// `∂T/∂(r_N, θ_N)` at the tip pose `tip`.
    pub fn gradient(&self, tip: &SpatialPose) -> NodeGradient {
        let position = (tip.position - self.target) * self.mu_tip;
        let rotation = match &self.orientation {
            // With Q ← Q(I − [δθ]×): δ tr(Q Q*ᵀ) = −tr([δθ]× M), M = Q*ᵀ Q, and
            // tr([a]× M) = a · (M₂₃ − M₃₂, M₃₁ − M₁₃, M₁₂ − M₂₁).
            Some(o) => {
                let m = o.directors.transpose() * tip.directors();
                Vector3::new(m[(1, 2)] - m[(2, 1)], m[(2, 0)] - m[(0, 2)], m[(0, 1)] - m[(1, 0)])
                    * o.mu_q
            }
            None => Vector3::zeros(),
        };
        NodeGradient { position, rotation }
    }

    /// `∂(∂T/∂θ_N)/∂θ_N` at `tip`: how the rotation gradient of [`Self::gradient`] moves
    /// when the tip frame turns by `δθ` (`Q ← Q(I − [δθ]×)`), m per rad².
    pub fn rotation_gradient_jacobian(&self, tip: &SpatialPose) -> Matrix3<f64> {
        let Some(o) = &self.orientation else { return Matrix3::zeros() };
        let m = o.directors.transpose() * tip.directors();
        let mut out = Matrix3::zeros();
        for k in 0..3 {
            let dm = -m * rod_kinematics::spatial::rotation::hat(&Vector3::ith(k, 1.0));
            let col = Vector3::new(
                dm[(1, 2)] - dm[(2, 1)],
                dm[(2, 0)] - dm[(0, 2)],
                dm[(0, 1)] - dm[(1, 0)],
            );
            out.set_column(k, &(col * o.mu_q));
        }
        out
    }

    /// Distance from the tip `tip` to the target, m.
    pub fn tip_error(&self, tip: &SpatialPose) -> f64 {
        (tip.position - self.target).norm()
    }
}

impl SpatialTask for SpatialReach {
    fn validate(&self, arm: &SpatialArm) -> Result<(), TaskError> {
        SpatialReach::validate(self, arm)
    }

    fn cost(&self, _arm: &SpatialArm, poses: &[SpatialPose]) -> f64 {
        SpatialReach::cost(self, &poses[poses.len() - 1])
    }

    fn add_gradient(
        &self,
        _arm: &SpatialArm,
        poses: &[SpatialPose],
        gradient: &mut [NodeGradient],
    ) {
        let n = poses.len() - 1;
        let g = self.gradient(&poses[n]);
        gradient[n].position += g.position;
        gradient[n].rotation += g.rotation;
    }

    /// `diag(μ_tip I, ∂(∂T/∂θ_N)/∂θ_N)` at the tip.
    fn add_curvature(
        &self,
        _arm: &SpatialArm,
        poses: &[SpatialPose],
        blocks: &mut Vec<NodeCurvature>,
    ) {
        let n = poses.len() - 1;
        let mut matrix = Matrix6::zeros();
        matrix.fixed_view_mut::<3, 3>(0, 0).fill_diagonal(self.mu_tip);
        matrix.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.rotation_gradient_jacobian(&poses[n]));
        blocks.push(NodeCurvature { node: n, matrix });
    }

    /// `√μ_tip` along each lab axis of the tip position and, with the orientation term,
    /// `√(2 μ_Q)` along each axis of its turn (the term's curvature at the target frame).
    fn add_rows(
        &self,
        _arm: &SpatialArm,
        poses: &[SpatialPose],
        rows: &mut Vec<SpatialCurvatureRow>,
    ) {
        let node = poses.len() - 1;
        let root = self.mu_tip.sqrt();
        for k in 0..3 {
            rows.push(SpatialCurvatureRow { node, direction: Vector6::ith(k, root) });
        }
        if let Some(o) = &self.orientation {
            let root = (2.0 * o.mu_q).sqrt();
            for k in 0..3 {
                rows.push(SpatialCurvatureRow { node, direction: Vector6::ith(3 + k, root) });
            }
        }
    }

    /// Both weights scaled by 1e-3, 1e-2, 1e-1.
    fn relaxations(&self) -> Vec<Self> {
        STAGES.iter().map(|&f| self.scaled(f)).collect()
    }
}

//! Reaching a point with the tip (Sec. V-B.1): `T = μ_tip · ½ |r* − r(L0)|²`.

use crate::task::{CurvatureRow, Task, TaskError, finite, non_negative};
use nalgebra::{Vector2, Vector3};
use rod_kinematics::{Arm, Pose};

/// Reach the target `target` (m) with the tip, weight `mu_tip` (1/m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reach {
    /// Target position `r*`, m.
    pub target: Vector2<f64>,
    /// Weight `μ_tip`, 1/m (the paper: 1e5).
    pub mu_tip: f64,
}

impl Reach {
    /// The paper's tip weight `μ_tip = 1e5` 1/m.
    pub const PAPER_MU_TIP: f64 = 1e5;

    /// Reach `target = [x, y]` (m) with weight `mu_tip` (1/m). NaN or infinite values and
    /// negative weights are errors; the base check needs the arm ([`Task::validate`]).
    pub fn new(target: [f64; 2], mu_tip: f64) -> Result<Self, TaskError> {
        finite("target.x", target[0])?;
        finite("target.y", target[1])?;
        non_negative("mu_tip", mu_tip)?;
        Ok(Self { target: Vector2::new(target[0], target[1]), mu_tip })
    }

    /// The paper's reach of `target` (m), `μ_tip = 1e5` 1/m.
    pub fn paper(target: [f64; 2]) -> Result<Self, TaskError> {
        Self::new(target, Self::PAPER_MU_TIP)
    }

    /// Distance from the tip of `poses` to the target, m (by `hypot`, as the summaries
    /// of `octoarm::run` compute it, so the two agree to the last bit).
    pub fn tip_error(&self, poses: &[Pose]) -> f64 {
        let d = tip(poses).position() - self.target;
        d.x.hypot(d.y)
    }
}

fn tip(poses: &[Pose]) -> Pose {
    *poses.last().expect("poses hold N + 1 ≥ 3 nodes")
}

impl Task for Reach {
    fn name(&self) -> &str {
        "reach"
    }

    fn validate(&self, arm: &Arm) -> Result<(), TaskError> {
        finite("target.x", self.target.x)?;
        finite("target.y", self.target.y)?;
        non_negative("mu_tip", self.mu_tip)?;
        if self.target.norm() <= arm.radius_base {
            return Err(TaskError::TargetAtBase {
                x: self.target.x,
                y: self.target.y,
                base_radius: arm.radius_base,
            });
        }
        Ok(())
    }

    fn cost(&self, _arm: &Arm, poses: &[Pose]) -> f64 {
        0.5 * self.mu_tip * (tip(poses).position() - self.target).norm_squared()
    }

    fn add_gradient(&self, _arm: &Arm, poses: &[Pose], gradient: &mut [Vector3<f64>]) {
        let e = tip(poses).position() - self.target;
        let n = poses.len() - 1;
        gradient[n] += Vector3::new(self.mu_tip * e.x, self.mu_tip * e.y, 0.0);
    }

    /// `μ_tip` scaled by 1e-5, 1e-3, 1e-1: with the full weight the tip sits within µm of
    /// the target and the multiplier `μ_tip (r_N − r*)` hangs on that µm, so Newton's fast
    /// basin is tiny; each smaller weight's optimum lies inside the next one's. The first
    /// weight is small enough (the tip term's curvature ≈ the activation cost's) that the
    /// straight arm at `α = 0`, where the tip pull makes `∇²J` strongly indefinite, is
    /// left in a few damped steps; at 1e-3 from `α = 0` the damping first had to rise to
    /// ≈ 1e3 ℓ and then took eight accepted steps to fall back below 0.1 ℓ.
    fn relaxations(&self) -> Vec<Box<dyn Task>> {
        [1e-5, 1e-3, 1e-1]
            .iter()
            .map(|f| Box::new(Reach { mu_tip: self.mu_tip * f, ..*self }) as Box<dyn Task>)
            .collect()
    }

    /// 1e-2: each relaxation's `μ_tip` is 100× the last one's, so the next stage starts at
    /// a KKT residual near 1 however closely this one was solved; its optimum only has to
    /// be in the next stage's basin (the default 1e-3 costs about one step more per stage).
    fn relaxation_tolerance(&self) -> f64 {
        1e-2
    }

    /// The tip's distance to the target does not depend on the mesh.
    fn remeshed(&self) -> Option<Box<dyn Task>> {
        Some(Box::new(*self))
    }

    fn add_curvature(&self, _arm: &Arm, poses: &[Pose], rows: &mut Vec<CurvatureRow>) {
        // The tip cost is quadratic in r_N: its Hessian μ diag(1, 1, 0) exactly.
        let node = poses.len() - 1;
        let s = self.mu_tip.sqrt();
        rows.push(CurvatureRow { node, direction: Vector3::new(s, 0.0, 0.0) });
        rows.push(CurvatureRow { node, direction: Vector3::new(0.0, s, 0.0) });
    }
}

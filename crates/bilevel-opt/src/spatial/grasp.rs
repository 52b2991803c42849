//! Grasping a cylinder in space (COOMM's grasp, the 3D form of the planar grasp): pull
//! the distal arm onto the surface without entering the object, optionally turning each
//! node's `d1` toward the axis; and the diagnostics of how well the arm holds it.
//!
//! With the surface gap `g_i = d(r_i) − φ(s_i)` (m) of node `i` (`d` the signed distance
//! to the solid cylinder, [`Cylinder::surface_gap`]) and nodes `s_i = iℓ`:
//!
//! - Pull: `Σ_{s_i ∈ [s_from, L0]} ℓ μ_grasp Φ_ε(g_i)`, `Φ_ε(g) = √(g² + ε²) − ε` (m), the
//!   planar form: within `ε` of `|g|`, smooth at contact where the optimum sits.
//! - Obstacle `Ψ ≤ 0` (no node inside): the penalty `ξ/2 Σ_{i≥1} ℓ max(0, −g_i)²` over every
//!   node but the clamped base. The penetration this leaves is reported, never hidden
//!   ([`SpatialGraspDiagnostics::max_penetration`]).
//! - Turn (COOMM's director term, its "third method"): `Σ_{s_i ∈ [s_from, L0]} ℓ μ_turn
//!   (1 + d1_i · ρ̂_i)`, `ρ̂_i` the unit vector from the axis to node `i` normal to the
//!   axis: zero when `d1` points at the axis, `2 ℓ μ_turn` when it points away.
//!
//! The Newton method reaches the sharp problem by continuation in `(ξ, ε)`
//! ([`SpatialTask::relaxations`]): the contact is found while the obstacle is soft and the
//! pull gentle near the surface.

use super::task::{NodeCurvature, NodeGradient, SpatialCurvatureRow, SpatialTask};
use crate::optimizer::OptimizerOptions;
use crate::task::{TaskError, non_negative};
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
pub use rod_kinematics::spatial::Cylinder;
use rod_kinematics::spatial::rotation::hat;
use rod_kinematics::spatial::{SpatialArm, SpatialPose};

/// Grasp a [`Cylinder`] with the distal arm: pull, obstacle penalty and the optional turn
/// of `d1` toward the axis. Weights in SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialGrasp {
    /// The object.
    pub cylinder: Cylinder,
    /// Pull weight `μ_grasp` on the grasping part, 1/m (the planar paper's 1e5).
    pub mu_grasp: f64,
    /// Obstacle penalty weight `ξ`, 1/m² (default 1e9). The pull itself vanishes at
    /// contact (`Φ_ε'(0) = 0`); what sinks a node in is the rest of the arm pressing it
    /// there. Measured on six placements at N = 100 the deepest node sank 332, 243, 145 µm
    /// for `ξ` = 1e8, 3e8, 1e9 (about `ξ^(-1/2)`): 1e9 keeps 3× below the 0.5 mm target.
    pub xi: f64,
    /// Smoothing length `ε` of the pull, m (> 0; default 3e-4: the pull's slope is within
    /// 1.1 % of 1 from a gap of 2 mm).
    pub smoothing: f64,
    /// Weight `μ_turn` of turning `d1` toward the axis on the grasping part,
    /// dimensionless (m of cost per m of arm; 0 = off, the default).
    pub mu_turn: f64,
    /// Where the grasping part begins, a fraction of `L0` (default 0.4); it ends at the
    /// tip.
    pub from_fraction: f64,
}

/// How an arm holds a cylinder, measured on the centreline interpolated linearly between
/// nodes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialGraspDiagnostics {
    /// Share of the grasping part `s ∈ [s_from, L0]` whose surface lies within
    /// [`SpatialGrasp::CONTACT_GAP`] of the object's (or penetrates it), in [0, 1].
    pub contact_fraction: f64,
    /// Largest penetration of the arm's surface into the object over every node but the
    /// base, m (0 if none).
    pub max_penetration: f64,
    /// Wrap: the angle about the cylinder's axis swept by the contact part, rad (2π: one
    /// full turn around the object; more for a helix of several turns).
    pub wrap_angle: f64,
    /// First arc length at which the grasping part is in contact, m (`None`: no contact).
    pub first_contact_s: Option<f64>,
    /// Smallest surface gap over every node but the base, m (negative: penetration).
    pub min_gap: f64,
}

impl SpatialGrasp {
    /// Surface gap (m) within which a point of the arm counts as in contact.
    pub const CONTACT_GAP: f64 = 2e-3;
    /// Default pull weight `μ_grasp`, 1/m.
    pub const DEFAULT_MU_GRASP: f64 = 1e5;
    /// Default penalty weight `ξ`, 1/m².
    pub const DEFAULT_XI: f64 = 1e9;
    /// Default smoothing length `ε`, m.
    pub const DEFAULT_SMOOTHING: f64 = 3e-4;
    /// Default start of the grasping part, a fraction of `L0`.
    pub const DEFAULT_FROM_FRACTION: f64 = 0.4;
    /// KKT tolerance (dimensionless, a change of activation) the grasp is solved to: as
    /// the planar grasp's, 1e-6. The pull's and the penalty's gradients per node
    /// (`ℓ μ_grasp` ≈ 2e2 at N = 100) cancel at the optimum, so round-off leaves a residual
    /// far above the reach's 1e-8 floor; 1e-6 is a change of activation no muscle
    /// resolves.
    pub const TOLERANCE: f64 = 1e-6;
    /// Newton iterations allowed per continuation stage.
    pub const MAX_ITERATIONS: usize = 400;

    /// COOMM's grasp object: centre (0.06, −0.05, 0.02) m, axis ẑ, radius 0.02 m, length
    /// 0.4 m.
    pub fn coomm_cylinder() -> Cylinder {
        Cylinder::new([0.06, -0.05, 0.02], [0.0, 0.0, 1.0], 0.02, 0.4)
            .expect("COOMM's cylinder is valid")
    }

    /// The grasp of `cylinder` with the default weights (no turn term). The cylinder is
    /// checked (its own check names the field).
    pub fn new(cylinder: Cylinder) -> Result<Self, TaskError> {
        cylinder_error(cylinder.validate())?;
        Ok(Self {
            cylinder,
            mu_grasp: Self::DEFAULT_MU_GRASP,
            xi: Self::DEFAULT_XI,
            smoothing: Self::DEFAULT_SMOOTHING,
            mu_turn: 0.0,
            from_fraction: Self::DEFAULT_FROM_FRACTION,
        })
    }

    /// The default optimiser with [`Self::TOLERANCE`] and [`Self::MAX_ITERATIONS`].
    pub fn optimizer_options() -> OptimizerOptions {
        OptimizerOptions {
            tolerance: Self::TOLERANCE,
            max_iterations: Self::MAX_ITERATIONS,
            ..OptimizerOptions::default()
        }
    }

    fn radius(arm: &SpatialArm, i: usize) -> f64 {
        arm.radius_at(i as f64 * arm.element_length())
    }

    /// The first node of the grasping part (its nodes run to the tip).
    fn first_grasping_node(&self, arm: &SpatialArm) -> usize {
        let start = arm.length * self.from_fraction;
        ((start / arm.element_length()) - 1e-9).ceil().max(1.0) as usize
    }

    /// `(Φ_ε(g), Φ_ε'(g), Φ_ε''(g))`.
    fn pull(&self, g: f64) -> (f64, f64, f64) {
        let e = self.smoothing;
        let root = g.hypot(e);
        (root - e, g / root, e * e / (root * root * root))
    }

    /// `ρ`, `ρ̂` and `M = I − aaᵀ − ρ̂ρ̂ᵀ` of `position` (`None` on the axis).
    fn radial(&self, position: &Vector3<f64>) -> Option<(f64, Vector3<f64>, Matrix3<f64>)> {
        let a = self.cylinder.axis;
        let d = position - self.cylinder.center;
        let x = d - a * d.dot(&a);
        let rho = x.norm();
        (rho > 0.0).then(|| {
            let n = x / rho;
            (rho, n, Matrix3::identity() - a * a.transpose() - n * n.transpose())
        })
    }

    /// Each term's node weight: `(ℓ μ_grasp, ℓ ξ, ℓ μ_turn)` at node `i` (0 off the part).
    fn weights(&self, arm: &SpatialArm, i: usize) -> (f64, f64, f64) {
        let l = arm.element_length();
        if i == 0 {
            (0.0, 0.0, 0.0)
        } else if i >= self.first_grasping_node(arm) {
            (l * self.mu_grasp, l * self.xi, l * self.mu_turn)
        } else {
            (0.0, l * self.xi, 0.0)
        }
    }

    /// How the arm with nodal poses `poses` holds the object.
    pub fn diagnostics(&self, arm: &SpatialArm, poses: &[SpatialPose]) -> SpatialGraspDiagnostics {
        let l = arm.element_length();
        let s_from = arm.length * self.from_fraction;
        let gaps: Vec<f64> = poses
            .iter()
            .enumerate()
            .map(|(i, q)| self.cylinder.surface_gap(&q.position, Self::radius(arm, i)))
            .collect();
        let a = self.cylinder.axis;
        // Azimuth about the axis in a fixed frame (u, a × u) normal to it.
        let e = Vector3::ith(a.iamin(), 1.0);
        let u = (e - a * e.dot(&a)).normalize();
        let v = a.cross(&u);
        let azimuth = |q: &SpatialPose| {
            let d = q.position - self.cylinder.center;
            d.dot(&v).atan2(d.dot(&u))
        };
        let thr = Self::CONTACT_GAP;
        let (mut contact, mut wrap, mut first) = (0.0, 0.0, None);
        for i in 0..poses.len() - 1 {
            let (s0, s1) = (i as f64 * l, (i + 1) as f64 * l);
            let (lo, hi) = (s0.max(s_from), s1);
            if hi <= lo {
                continue;
            }
            let at = |s: f64| gaps[i] + (gaps[i + 1] - gaps[i]) * (s - s0) / l;
            let (ga, gb) = (at(lo), at(hi));
            // The length of [lo, hi] where the (linear) gap is ≤ thr, and where it starts.
            let (len, start) = match (ga <= thr, gb <= thr) {
                (true, true) => (hi - lo, lo),
                (false, false) => (0.0, hi),
                (true, false) => ((hi - lo) * (thr - ga) / (gb - ga), lo),
                (false, true) => {
                    let t = (thr - ga) / (gb - ga);
                    ((hi - lo) * (1.0 - t), lo + (hi - lo) * t)
                }
            };
            if len > 0.0 {
                contact += len;
                first.get_or_insert(start);
                let pi = std::f64::consts::PI;
                let turn =
                    (azimuth(&poses[i + 1]) - azimuth(&poses[i]) + pi).rem_euclid(2.0 * pi) - pi;
                wrap += turn * len / l;
            }
        }
        let min_gap = gaps[1..].iter().copied().fold(f64::INFINITY, f64::min);
        SpatialGraspDiagnostics {
            contact_fraction: contact / (arm.length - s_from),
            max_penetration: (-min_gap).max(0.0),
            wrap_angle: wrap.abs(),
            first_contact_s: first,
            min_gap,
        }
    }
}

/// A [`Cylinder`]'s own error as a task error naming the same field.
fn cylinder_error(
    check: Result<(), rod_kinematics::spatial::CylinderError>,
) -> Result<(), TaskError> {
    check.map_err(|e| TaskError::OutOfRange {
        name: e.field,
        value: e.value.parse().unwrap_or(f64::NAN),
        allowed: e.allowed,
    })
}

fn block(rr: Matrix3<f64>, rt: Matrix3<f64>, tr: Matrix3<f64>, tt: Matrix3<f64>) -> Matrix6<f64> {
    let mut k = Matrix6::zeros();
    k.fixed_view_mut::<3, 3>(0, 0).copy_from(&rr);
    k.fixed_view_mut::<3, 3>(0, 3).copy_from(&rt);
    k.fixed_view_mut::<3, 3>(3, 0).copy_from(&tr);
    k.fixed_view_mut::<3, 3>(3, 3).copy_from(&tt);
    k
}

impl SpatialTask for SpatialGrasp {
    /// The weights (finite, ≥ 0; `smoothing` > 0; `from_fraction` in [0, 1]), the
    /// cylinder's own check, and a cylinder clear of the clamped base.
    fn validate(&self, arm: &SpatialArm) -> Result<(), TaskError> {
        non_negative("mu_grasp", self.mu_grasp)?;
        non_negative("xi", self.xi)?;
        non_negative("mu_turn", self.mu_turn)?;
        if !(self.smoothing.is_finite() && self.smoothing > 0.0) {
            return Err(TaskError::OutOfRange {
                name: "smoothing",
                value: self.smoothing,
                allowed: "a length > 0 m",
            });
        }
        if !(0.0..=1.0).contains(&self.from_fraction) {
            return Err(TaskError::OutOfRange {
                name: "from_fraction",
                value: self.from_fraction,
                allowed: "a fraction of L0 in [0, 1]",
            });
        }
        cylinder_error(self.cylinder.validate())?;
        if self.cylinder.overlaps_base(arm) {
            return Err(TaskError::OutOfRange {
                name: "cylinder.center",
                value: self.cylinder.surface_gap(&Vector3::zeros(), arm.radius_base),
                allowed: "a cylinder clear of the clamped base: the value is the gap (m) between its surface and the base section, which must be > 0",
            });
        }
        Ok(())
    }

    fn cost(&self, arm: &SpatialArm, poses: &[SpatialPose]) -> f64 {
        let mut t = 0.0;
        for (i, q) in poses.iter().enumerate().skip(1) {
            let (pull, xi, turn) = self.weights(arm, i);
            let g = self.cylinder.surface_gap(&q.position, Self::radius(arm, i));
            let p = (-g).max(0.0);
            t += pull * self.pull(g).0 + 0.5 * xi * p * p;
            if turn > 0.0
                && let Some((_, n, _)) = self.radial(&q.position)
            {
                t += turn * (1.0 + q.director(1).dot(&n));
            }
        }
        t
    }

    fn add_gradient(&self, arm: &SpatialArm, poses: &[SpatialPose], gradient: &mut [NodeGradient]) {
        for (i, q) in poses.iter().enumerate().skip(1) {
            let (pull, xi, turn) = self.weights(arm, i);
            let (g, normal, _) =
                self.cylinder.surface_gap_derivatives(&q.position, Self::radius(arm, i));
            let p = (-g).max(0.0);
            gradient[i].position += normal * (pull * self.pull(g).1 - xi * p);
            if turn > 0.0
                && let Some((rho, n, m)) = self.radial(&q.position)
            {
                let d1 = q.director(1);
                gradient[i].position += m * d1 * (turn / rho);
                gradient[i].rotation += d1.cross(&n) * turn;
            }
        }
    }

    /// Pull and penalty: `(ℓμ Φ_ε'' + ℓξ [g < 0]) ∇g ∇gᵀ + (ℓμ Φ_ε' + ℓξ g [g < 0]) ∇²g`.
    /// Turn (`w = ℓ μ_turn`, `δρ̂ = M δr / ρ`, `δd1 = δθ × d1`):
    /// `K_rr = −w/ρ² ((ρ̂·d1) M + ρ̂ (M d1)ᵀ + (M d1) ρ̂ᵀ)`, `K_rθ = −w M [d1]× / ρ`,
    /// `K_θr = w [d1]× M / ρ`, `K_θθ = w [ρ̂]× [d1]×`.
    fn add_curvature(
        &self,
        arm: &SpatialArm,
        poses: &[SpatialPose],
        blocks: &mut Vec<NodeCurvature>,
    ) {
        for (i, q) in poses.iter().enumerate().skip(1) {
            let (pull, xi, turn) = self.weights(arm, i);
            let (g, normal, hessian) =
                self.cylinder.surface_gap_derivatives(&q.position, Self::radius(arm, i));
            let (_, slope, curvature) = self.pull(g);
            let inside = if g < 0.0 { xi } else { 0.0 };
            let rr = normal * normal.transpose() * (pull * curvature + inside)
                + hessian * (pull * slope + inside * g);
            let mut k = block(rr, Matrix3::zeros(), Matrix3::zeros(), Matrix3::zeros());
            if turn > 0.0
                && let Some((rho, n, m)) = self.radial(&q.position)
            {
                let d1 = q.director(1);
                let md = m * d1;
                let rr = (m * n.dot(&d1) + n * md.transpose() + md * n.transpose())
                    * (-turn / (rho * rho));
                let rt = m * hat(&d1) * (-turn / rho);
                let tr = hat(&d1) * m * (turn / rho);
                let tt = hat(&n) * hat(&d1) * turn;
                k += block(rr, rt, tr, tt);
            }
            if k != Matrix6::zeros() {
                blocks.push(NodeCurvature { node: i, matrix: k });
            }
        }
    }

    /// The normal `∇g` with weight `ℓμ Φ_ε'' + ℓξ [g < 0]`: the stiff direction of each
    /// node. (Adding the tangent about the axis, weight `ℓμ Φ_ε'/ρ`, doubles the rows
    /// and made each iteration 4× slower for the same iteration count.)
    fn add_rows(
        &self,
        arm: &SpatialArm,
        poses: &[SpatialPose],
        rows: &mut Vec<SpatialCurvatureRow>,
    ) {
        let row = |node: usize, c: Vector3<f64>| SpatialCurvatureRow {
            node,
            direction: Vector6::new(c.x, c.y, c.z, 0.0, 0.0, 0.0),
        };
        for (i, q) in poses.iter().enumerate().skip(1) {
            let (pull, xi, _) = self.weights(arm, i);
            let (g, normal, _) =
                self.cylinder.surface_gap_derivatives(&q.position, Self::radius(arm, i));
            let (_, _, curvature) = self.pull(g);
            let inside = if g < 0.0 { xi } else { 0.0 };
            let w = pull * curvature + inside;
            if w > 0.0 {
                rows.push(row(i, normal * w.sqrt()));
            }
        }
    }

    /// `(ξ, ε, μ_grasp and μ_turn)` scaled by `(1e-4, 300, 1e-2)`, `(1e-2, 30, 1e-1)`,
    /// `(1e-1, 3, 1)`: a soft obstacle and a gentle, nearly quadratic pull (`ε` = 9 cm)
    /// first find the contact, then both are sharpened. On COOMM's grasp at N = 100 from
    /// α = 0 this takes 186 iterations in all (127 with `ξ` = 1e8); the planar schedule (`ξ`, `ε` only, from
    /// `(1e-3, 100)`) took 386, most of them in its first stage.
    fn relaxations(&self) -> Vec<Self> {
        [(1e-4, 300.0, 1e-2), (1e-2, 30.0, 1e-1), (1e-1, 3.0, 1.0)]
            .iter()
            .map(|&(xi, eps, mu)| Self {
                xi: self.xi * xi,
                smoothing: self.smoothing * eps,
                mu_grasp: self.mu_grasp * mu,
                mu_turn: self.mu_turn * mu,
                ..*self
            })
            .collect()
    }
}

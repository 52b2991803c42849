//! Grasping a sphere (Sec. V-B.2): pull the distal arm onto the object's surface
//! without penetrating it, and the diagnostics of how well it wraps.
//!
//! - Pull: `Σ_i ℓ μ_grasp(s_i) Φ_grasp(q_i)`, `Φ_grasp = dist(∂Ω, r) = | |r − r_obj| − φ_obj |`
//!   (m), `μ_grasp = 1e5` 1/m on `s ∈ [0.4 L0, L0]` (nodes `s_i = iℓ`), else 0.
//! - Obstacle (the paper's `Ψ = (φ_obj + φ(s))² − |r_obj − r(s)|² ≤ 0`): a penalty, the
//!   paper's augmented state `ξ ∫ c(q) ds` with `c = max(0, φ_obj + φ(s) − |r_obj − r|)²`,
//!   i.e. the squared penetration depth (m²). `c = 0` exactly where `Ψ ≤ 0`; squaring makes
//!   `J` continuously differentiable. At a contact where the pull is balanced by the
//!   penalty alone the penetration is `μ_grasp / ξ` (1e-5 m for the default `ξ = 1e10`
//!   1/m²); it is reported, never hidden ([`GraspDiagnostics::max_penetration`]).

use crate::task::{CurvatureRow, Task, TaskError, finite, non_negative};
use nalgebra::{Vector2, Vector3};
use rod_kinematics::{Arm, Pose};

/// A disc (the planar section of a sphere): centre (m) and radius (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disc {
    /// Centre `r_obj`, m.
    pub center: Vector2<f64>,
    /// Radius `φ_obj`, m.
    pub radius: f64,
}

impl Disc {
    /// The disc of centre `[x, y]` (m) and radius `radius` (m, > 0).
    pub fn new(center: [f64; 2], radius: f64) -> Result<Self, TaskError> {
        finite("object_center.x", center[0])?;
        finite("object_center.y", center[1])?;
        finite("object_radius", radius)?;
        if radius <= 0.0 {
            return Err(TaskError::OutOfRange {
                name: "object_radius",
                value: radius,
                allowed: "a radius > 0 m",
            });
        }
        Ok(Self { center: Vector2::new(center[0], center[1]), radius })
    }

    fn validate(&self, arm: &Arm) -> Result<(), TaskError> {
        Self::new([self.center.x, self.center.y], self.radius)?;
        if self.center.norm() <= self.radius + arm.radius_base {
            return Err(TaskError::ObjectAtBase {
                x: self.center.x,
                y: self.center.y,
                radius: self.radius,
                base_radius: arm.radius_base,
            });
        }
        Ok(())
    }

    /// Gap between the arm's surface at node pose `q` with radius `arm_radius` (m) and
    /// the disc's surface, m (negative: penetration).
    pub fn surface_gap(&self, q: &Pose, arm_radius: f64) -> f64 {
        (q.position() - self.center).norm() - self.radius - arm_radius
    }
}

/// The obstacle `Ψ ≤ 0` of a disc, as the penalty `ξ/2 Σ_{i≥1} ℓ max(0, −gap_i)²` (m)
/// over every node but the clamped base.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Obstacle {
    /// The object.
    pub disc: Disc,
    /// Penalty weight `ξ`, 1/m².
    pub xi: f64,
}

impl Obstacle {
    /// Default `ξ`, 1/m²: penetration about `μ_grasp / ξ = 1e-5` m at a contact.
    pub const DEFAULT_XI: f64 = 1e10;
}

impl Task for Obstacle {
    fn name(&self) -> &str {
        "obstacle"
    }

    fn validate(&self, arm: &Arm) -> Result<(), TaskError> {
        non_negative("xi", self.xi)?;
        self.disc.validate(arm)
    }

    fn cost(&self, arm: &Arm, poses: &[Pose]) -> f64 {
        let l = arm.element_length();
        let radii = arm.node_radii();
        (1..poses.len())
            .map(|i| {
                let p = (-self.disc.surface_gap(&poses[i], radii[i])).max(0.0);
                0.5 * self.xi * l * p * p
            })
            .sum()
    }

    fn add_gradient(&self, arm: &Arm, poses: &[Pose], gradient: &mut [Vector3<f64>]) {
        let l = arm.element_length();
        let radii = arm.node_radii();
        for i in 1..poses.len() {
            let p = -self.disc.surface_gap(&poses[i], radii[i]);
            if p > 0.0 {
                let n = outward(&self.disc, &poses[i]);
                gradient[i] -= Vector3::new(n.x, n.y, 0.0) * (self.xi * l * p);
            }
        }
    }

    fn add_curvature(&self, arm: &Arm, poses: &[Pose], rows: &mut Vec<CurvatureRow>) {
        let l = arm.element_length();
        let radii = arm.node_radii();
        let s = (self.xi * l).sqrt();
        for i in 1..poses.len() {
            if self.disc.surface_gap(&poses[i], radii[i]) < 0.0 {
                let n = outward(&self.disc, &poses[i]);
                rows.push(CurvatureRow { node: i, direction: Vector3::new(n.x, n.y, 0.0) * s });
            }
        }
    }
}

/// The unit vector from the disc's centre to the node (along `+x` at the centre itself).
fn outward(disc: &Disc, q: &Pose) -> Vector2<f64> {
    let d = q.position() - disc.center;
    let norm = d.norm();
    if norm > 0.0 { d / norm } else { Vector2::x() }
}

/// Grasp a disc with the distal arm (Sec. V-B.2): pull plus obstacle penalty.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grasp {
    /// The object and its penalty.
    pub obstacle: Obstacle,
    /// Weight `μ_grasp` on the grasping part, 1/m (the paper: 1e5).
    pub mu_grasp: f64,
    /// Where the grasping part begins, as a fraction of `L0` (the paper: 0.4); it ends at
    /// the tip.
    pub from_fraction: f64,
}

impl Grasp {
    /// Surface gap (m) within which a point of the arm counts as in contact.
    pub const CONTACT_GAP: f64 = 2e-3;

    /// The paper's grasp of a sphere of radius `object_radius` (m) at `object_center`
    /// (m): `μ_grasp = 1e5` 1/m on `[0.4 L0, L0]`, penalty `ξ = 1e10` 1/m².
    pub fn paper(object_center: [f64; 2], object_radius: f64) -> Result<Self, TaskError> {
        Ok(Self {
            obstacle: Obstacle {
                disc: Disc::new(object_center, object_radius)?,
                xi: Obstacle::DEFAULT_XI,
            },
            mu_grasp: 1e5,
            from_fraction: 0.4,
        })
    }

    /// The paper's object (Sec. V-B.2): a sphere of radius 0.02 m centred at
    /// (0.12, 0.12) m.
    pub const PAPER_OBJECT: ([f64; 2], f64) = ([0.12, 0.12], 0.02);

    /// The disc to grasp.
    pub fn disc(&self) -> &Disc {
        &self.obstacle.disc
    }

    fn grasping_nodes(&self, arm: &Arm) -> impl Iterator<Item = usize> {
        let start = arm.length * self.from_fraction;
        let l = arm.element_length();
        // Nodes whose arc length lies in [start, L0] (with a round-off margin).
        let first = ((start / l) - 1e-9).ceil().max(1.0) as usize;
        first..=arm.elements
    }

    /// How the arm with nodal poses `poses` holds the object.
    pub fn diagnostics(&self, arm: &Arm, poses: &[Pose]) -> GraspDiagnostics {
        GraspDiagnostics::of(self.disc(), arm, poses, arm.length * self.from_fraction)
    }
}

impl Default for Grasp {
    /// The paper's grasp of the paper's object ([`Grasp::PAPER_OBJECT`]).
    fn default() -> Self {
        let (center, radius) = Self::PAPER_OBJECT;
        Self::paper(center, radius).expect("the paper's object is a valid disc")
    }
}

impl Task for Grasp {
    fn name(&self) -> &str {
        "grasp"
    }

    fn validate(&self, arm: &Arm) -> Result<(), TaskError> {
        non_negative("mu_grasp", self.mu_grasp)?;
        finite("from_fraction", self.from_fraction)?;
        if !(0.0..=1.0).contains(&self.from_fraction) {
            return Err(TaskError::OutOfRange {
                name: "from_fraction",
                value: self.from_fraction,
                allowed: "a fraction of L0 in [0, 1]",
            });
        }
        self.obstacle.validate(arm)
    }

    fn cost(&self, arm: &Arm, poses: &[Pose]) -> f64 {
        let w = self.mu_grasp * arm.element_length();
        let disc = self.disc();
        let pull: f64 = self
            .grasping_nodes(arm)
            .map(|i| ((poses[i].position() - disc.center).norm() - disc.radius).abs())
            .sum();
        w * pull + self.obstacle.cost(arm, poses)
    }

    fn add_gradient(&self, arm: &Arm, poses: &[Pose], gradient: &mut [Vector3<f64>]) {
        let w = self.mu_grasp * arm.element_length();
        let disc = self.disc();
        for i in self.grasping_nodes(arm) {
            let d = (poses[i].position() - disc.center).norm();
            let n = outward(disc, &poses[i]) * (d - disc.radius).signum();
            gradient[i] += Vector3::new(n.x, n.y, 0.0) * w;
        }
        self.obstacle.add_gradient(arm, poses, gradient);
    }

    /// The obstacle weight `ξ` scaled by 1e-3, 1e-2, 1e-1: a soft obstacle first (contact
    /// found while penetration is still cheap), then stiffer ones.
    fn relaxations(&self) -> Vec<Box<dyn Task>> {
        [1e-3, 1e-2, 1e-1]
            .iter()
            .map(|f| {
                let obstacle = Obstacle { xi: self.obstacle.xi * f, ..self.obstacle };
                Box::new(Grasp { obstacle, ..*self }) as Box<dyn Task>
            })
            .collect()
    }

    fn add_curvature(&self, arm: &Arm, poses: &[Pose], rows: &mut Vec<CurvatureRow>) {
        // Outside the disc the distance |r − c| − R has Hessian (I − n nᵀ)/|r − c|: one
        // tangential row per node. (Inside it is concave; no row.)
        let w = self.mu_grasp * arm.element_length();
        let disc = self.disc();
        for i in self.grasping_nodes(arm) {
            let d = (poses[i].position() - disc.center).norm();
            if d > disc.radius {
                let n = outward(disc, &poses[i]);
                let s = (w / d).sqrt();
                rows.push(CurvatureRow {
                    node: i,
                    direction: Vector3::new(-n.y * s, n.x * s, 0.0),
                });
            }
        }
        self.obstacle.add_curvature(arm, poses, rows);
    }
}

/// How an arm holds a disc: measured on the centreline interpolated linearly between
/// nodes, over the grasping part `s ∈ [s_from, L0]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GraspDiagnostics {
    /// Share of `s ∈ [s_from, L0]` whose arm surface lies within
    /// [`Grasp::CONTACT_GAP`] (2 mm) of the object's surface (or penetrates it), in [0, 1].
    pub contact_fraction: f64,
    /// Largest penetration of the arm's surface into the object over the whole arm, m
    /// (0 if none).
    pub max_penetration: f64,
    /// Angle the contact part subtends at the object's centre, rad.
    pub wrap_angle: f64,
    /// First arc length at which the arm is in contact, m (`None`: no contact).
    pub first_contact_s: Option<f64>,
    /// Smallest surface gap over the whole arm, m (negative: penetration).
    pub min_gap: f64,
}

impl GraspDiagnostics {
    /// The diagnostics of `poses` (N + 1 nodes of `arm`) against `disc`, grasping part
    /// from `s_from` (m) to the tip.
    pub fn of(disc: &Disc, arm: &Arm, poses: &[Pose], s_from: f64) -> Self {
        let radii = arm.node_radii();
        let gaps: Vec<f64> =
            poses.iter().zip(&radii).map(|(q, &r)| disc.surface_gap(q, r)).collect();
        let l = arm.element_length();
        let angle = |q: &Pose| {
            let d = q.position() - disc.center;
            d.y.atan2(d.x)
        };
        let thr = Grasp::CONTACT_GAP;
        let (mut contact, mut wrap, mut first) = (0.0, 0.0, None);
        for i in 0..arm.elements {
            let (s0, s1) = (i as f64 * l, (i + 1) as f64 * l);
            let (a, b) = (s0.max(s_from), s1);
            if b <= a {
                continue;
            }
            let at = |s: f64| gaps[i] + (gaps[i + 1] - gaps[i]) * (s - s0) / l;
            let (ga, gb) = (at(a), at(b));
            // Length of [a, b] where the (linear) gap is ≤ thr, and where it starts.
            let (len, start) = match (ga <= thr, gb <= thr) {
                (true, true) => (b - a, a),
                (false, false) => (0.0, b),
                (true, false) => ((b - a) * (thr - ga) / (gb - ga), a),
                (false, true) => {
                    let t = (thr - ga) / (gb - ga);
                    ((b - a) * (1.0 - t), a + (b - a) * t)
                }
            };
            if len > 0.0 {
                contact += len;
                first.get_or_insert(start);
                let mut dphi = angle(&poses[i + 1]) - angle(&poses[i]);
                dphi = (dphi + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
                    - std::f64::consts::PI;
                wrap += dphi * len / l;
            }
        }
        let min_gap = gaps[1..].iter().copied().fold(f64::INFINITY, f64::min);
        Self {
            contact_fraction: contact / (arm.length - s_from),
            max_penetration: (-min_gap).max(0.0),
            wrap_angle: wrap.abs(),
            first_contact_s: first,
            min_gap,
        }
    }
}

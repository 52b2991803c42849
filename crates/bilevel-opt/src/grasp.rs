//! Grasping a sphere (Sec. V-B.2): pull the distal arm onto the object's surface
//! without penetrating it, and the diagnostics of how well it wraps.
//!
//! - Pull: `Σ_i ℓ μ_grasp(s_i) Φ_ε(g_i)`, `μ_grasp = 1e5` 1/m on `s ∈ [0.4 L0, L0]` (nodes
//!   `s_i = iℓ`), else 0, on the surface gap `g_i = |r_i − r_obj| − φ_obj − φ(s_i)` (m)
//!   through `Φ_ε(g) = √(g² + ε²) − ε` (m), `ε = 1e-4` m by default. The paper's
//!   `Φ_grasp = dist(∂Ω, r) = | |r − r_obj| − φ_obj |` equals `g + φ(s)` wherever the arm
//!   does not penetrate (`g ≥ 0`), so on the feasible set it is `|g|` plus a constant: the
//!   same constrained optimum. `|g|` has its kink exactly at contact, where the optimum
//!   sits, and Newton cannot converge on it; `Φ_ε` is smooth, within `ε` of `|g|`, and its
//!   slope `g/√(g² + ε²)` is within 0.5 % of 1 for `g ≥ 1 mm`. The optimiser reaches it by
//!   continuation in `ε` together with `ξ` ([`Grasp::smoothing`], [`Task::relaxations`]).
//! - Obstacle (the paper's `Ψ = (φ_obj + φ(s))² − |r_obj − r(s)|² ≤ 0`): a penalty, the
//!   paper's augmented state `ξ ∫ c(q) ds` with `c = max(0, φ_obj + φ(s) − |r_obj − r|)²`,
//!   i.e. the squared penetration depth (m²). `c = 0` exactly where `Ψ ≤ 0`; squaring makes
//!   `J` continuously differentiable. At a contact where the pull is balanced by the
//!   penalty alone the penetration is `μ_grasp / ξ` (1e-5 m for the default `ξ = 1e10`
//!   1/m²); it is reported, never hidden ([`GraspDiagnostics::max_penetration`]).

use crate::optimizer::OptimizerOptions;
use crate::task::{CurvatureRow, Task, TaskError, finite, non_negative};
use nalgebra::{Matrix3, Vector2, Vector3};
pub use rod_kinematics::Disc;
use rod_kinematics::{Arm, Pose};

/// The object is a [`Disc`] of rod-kinematics, the type the simulation's contact uses
/// too: both measure the same signed surface gap. They weigh nodes differently on
/// purpose: this penalty enforces `Ψ ≤ 0` (any positive weights give the same
/// constraint as `ξ` grows; `ℓ` at every free node keeps the penetration about
/// `μ_grasp / ξ` everywhere, the tip included), while the simulation's contact is a
/// physical potential whose node weight is the node's share of arc length (`ℓ/2` at
/// the tip), so that its stiffness is per unit length of arm.
fn validate_disc(disc: &Disc, arm: &Arm) -> Result<(), TaskError> {
    disc.validate()?;
    if disc.overlaps_base(arm) {
        return Err(TaskError::ObjectAtBase {
            x: disc.center.x,
            y: disc.center.y,
            radius: disc.radius,
            base_radius: arm.radius_base,
        });
    }
    Ok(())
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
        validate_disc(&self.disc, arm)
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
                let n = self.disc.outward(&poses[i]);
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
                let n = self.disc.outward(&poses[i]);
                rows.push(CurvatureRow { node: i, direction: Vector3::new(n.x, n.y, 0.0) * s });
            }
        }
    }

    /// `ξℓ (n nᵀ − (p/d) t tᵀ)` at a node penetrating by `p` at distance `d` from the
    /// centre (`t ⊥ n`): the rows' normal part and the concave tangential one they leave out.
    fn add_pose_hessian(&self, arm: &Arm, poses: &[Pose], hessians: &mut [Matrix3<f64>]) {
        let l = arm.element_length();
        let radii = arm.node_radii();
        for i in 1..poses.len() {
            let p = -self.disc.surface_gap(&poses[i], radii[i]);
            let d = (poses[i].position() - self.disc.center).norm();
            if p > 0.0 && d > 0.0 {
                let n = self.disc.outward(&poses[i]);
                hessians[i] += planar_block(&n, self.xi * l, -self.xi * l * p / d);
            }
        }
    }
}

/// `a n nᵀ + b t tᵀ` in the `(x, y)` block of a pose-space 3 × 3, `t = (−n_y, n_x)`.
fn planar_block(n: &Vector2<f64>, a: f64, b: f64) -> Matrix3<f64> {
    let t = Vector2::new(-n.y, n.x);
    let xy = n * n.transpose() * a + t * t.transpose() * b;
    Matrix3::new(xy[(0, 0)], xy[(0, 1)], 0.0, xy[(1, 0)], xy[(1, 1)], 0.0, 0.0, 0.0, 0.0)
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
    /// Smoothing length `ε` of the pull `Φ_ε(g) = √(g² + ε²) − ε`, m (> 0; default 1e-4).
    pub smoothing: f64,
}

impl Grasp {
    /// Surface gap (m) within which a point of the arm counts as in contact.
    pub const CONTACT_GAP: f64 = 2e-3;

    /// Default smoothing length `ε` of the pull, m.
    pub const DEFAULT_SMOOTHING: f64 = 1e-4;

    /// KKT tolerance the grasp is solved to (dimensionless, a change of activation).
    /// At the optimum the pull's gradient per unit length is about 3e3 (the pull and the
    /// obstacle cancel it), so round-off in the statics and the adjoint leaves a residual
    /// of order 1e-8 that no step lowers (the optimiser's default 1e-8 is out of reach on
    /// most placements); 1e-6 is well above that floor, and the static shape it leaves is
    /// within 1e-11 m of the floor's. The last Newton steps, exact on the exact Hessian,
    /// end between 6e-9 and 9e-7 on the placements tested (tests/grasp_plan.rs).
    pub const TOLERANCE: f64 = 1e-6;

    /// Projected-Newton iterations allowed per continuation stage of a grasp: the
    /// hardest placement tried (a 3 cm sphere at (0.13, 0.09) m) needs 300 in its third
    /// stage (`ξ/10`).
    pub const MAX_ITERATIONS: usize = 400;

    /// The default optimiser with [`Grasp::TOLERANCE`] and [`Grasp::MAX_ITERATIONS`].
    pub fn optimizer_options() -> OptimizerOptions {
        OptimizerOptions {
            tolerance: Self::TOLERANCE,
            max_iterations: Self::MAX_ITERATIONS,
            ..OptimizerOptions::default()
        }
    }

    /// The paper's grasp of a sphere of radius `object_radius` (m) at `object_center`
    /// (m): `μ_grasp = 1e5` 1/m on `[0.4 L0, L0]`, penalty `ξ = 1e10` 1/m², pull smoothed
    /// over `ε = 1e-4` m.
    pub fn paper(object_center: [f64; 2], object_radius: f64) -> Result<Self, TaskError> {
        Ok(Self {
            obstacle: Obstacle {
                disc: Disc::new(object_center, object_radius)?,
                xi: Obstacle::DEFAULT_XI,
            },
            mu_grasp: 1e5,
            from_fraction: 0.4,
            smoothing: Self::DEFAULT_SMOOTHING,
        })
    }

    /// The paper's object (Sec. V-B.2): a sphere of radius 0.02 m centred at
    /// (0.12, 0.12) m.
    pub const PAPER_OBJECT: ([f64; 2], f64) = ([0.12, 0.12], 0.02);

    /// The disc to grasp.
    pub fn disc(&self) -> &Disc {
        &self.obstacle.disc
    }

    /// `(Φ_ε(g), Φ_ε'(g), Φ_ε''(g))` of the node at pose `q` with radius `arm_radius` (m).
    fn pull(&self, q: &Pose, arm_radius: f64) -> (f64, f64, f64) {
        let g = self.disc().surface_gap(q, arm_radius);
        let e = self.smoothing;
        let root = g.hypot(e);
        (root - e, g / root, e * e / (root * root * root))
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
        finite("smoothing", self.smoothing)?;
        if self.smoothing <= 0.0 {
            return Err(TaskError::OutOfRange {
                name: "smoothing",
                value: self.smoothing,
                allowed: "a length > 0 m",
            });
        }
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
        let radii = arm.node_radii();
        let pull: f64 = self.grasping_nodes(arm).map(|i| self.pull(&poses[i], radii[i]).0).sum();
        w * pull + self.obstacle.cost(arm, poses)
    }

    fn add_gradient(&self, arm: &Arm, poses: &[Pose], gradient: &mut [Vector3<f64>]) {
        let w = self.mu_grasp * arm.element_length();
        let radii = arm.node_radii();
        for i in self.grasping_nodes(arm) {
            let slope = self.pull(&poses[i], radii[i]).1;
            let n = self.disc().outward(&poses[i]) * (w * slope);
            gradient[i] += Vector3::new(n.x, n.y, 0.0);
        }
        self.obstacle.add_gradient(arm, poses, gradient);
    }

    /// `(ξ, ε)` scaled by `(1e-3, 100)`, `(1e-2, 10)`, `(1e-1, 3)`: the contact is found
    /// while the obstacle is soft and the pull gentle near the surface, then both are
    /// sharpened (each optimum lies near the next one's).
    fn relaxations(&self) -> Vec<Box<dyn Task>> {
        [(1e-3, 100.0), (1e-2, 10.0), (1e-1, 3.0)]
            .iter()
            .map(|&(xi, eps)| {
                let obstacle = Obstacle { xi: self.obstacle.xi * xi, ..self.obstacle };
                Box::new(Grasp { obstacle, smoothing: self.smoothing * eps, ..*self })
                    as Box<dyn Task>
            })
            .collect()
    }

    fn add_curvature(&self, arm: &Arm, poses: &[Pose], rows: &mut Vec<CurvatureRow>) {
        // ∇²Φ_ε(g(r)) = Φ_ε'' n nᵀ + Φ_ε' (I − n nᵀ)/|r − c|: a normal row, and a
        // tangential one where Φ_ε' > 0 (outside the contact surface; inside, that part
        // is concave and left out).
        let w = self.mu_grasp * arm.element_length();
        let radii = arm.node_radii();
        let disc = self.disc();
        for i in self.grasping_nodes(arm) {
            let (_, slope, curvature) = self.pull(&poses[i], radii[i]);
            let n = disc.outward(&poses[i]);
            let s = (w * curvature).sqrt();
            rows.push(CurvatureRow { node: i, direction: Vector3::new(n.x * s, n.y * s, 0.0) });
            let d = (poses[i].position() - disc.center).norm();
            if slope > 0.0 && d > 0.0 {
                let s = (w * slope / d).sqrt();
                rows.push(CurvatureRow {
                    node: i,
                    direction: Vector3::new(-n.y * s, n.x * s, 0.0),
                });
            }
        }
        self.obstacle.add_curvature(arm, poses, rows);
    }

    /// `∇²Φ_ε(g(r)) = Φ_ε'' n nᵀ + Φ_ε' (I − n nᵀ)/|r − c|` at every grasping node, the
    /// tangential part also where it is concave (`Φ_ε' < 0`, inside the surface).
    fn add_pose_hessian(&self, arm: &Arm, poses: &[Pose], hessians: &mut [Matrix3<f64>]) {
        let w = self.mu_grasp * arm.element_length();
        let radii = arm.node_radii();
        let disc = self.disc();
        for i in self.grasping_nodes(arm) {
            let (_, slope, curvature) = self.pull(&poses[i], radii[i]);
            let d = (poses[i].position() - disc.center).norm();
            if d > 0.0 {
                let n = disc.outward(&poses[i]);
                hessians[i] += planar_block(&n, w * curvature, w * slope / d);
            }
        }
        self.obstacle.add_pose_hessian(arm, poses, hessians);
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

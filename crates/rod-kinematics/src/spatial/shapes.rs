//! Shapes in space that the arm meets: a finite [`Cylinder`] (COOMM's grasp object), with
//! the signed gap between its surface and the arm's, its gradient and its Hessian.
//!
//! One type serves the grasp's cost (bilevel-opt) and the simulation's contact
//! (dynamics-sim): both measure the same gap `g_i = d(r_i) − φ_i` at node `i`, with `d`
//! the signed distance to the solid cylinder (positive outside, negative inside).
//!
//! In the cylinder's frame a point has the radial distance `ρ` from the axis and the axial
//! coordinate `h` from the centre; with `u = ρ − R` and `v = |h| − L/2`:
//! - side (`u ≥ v`, `v ≤ 0`): `d = u`;
//! - cap (`v > u`, `u ≤ 0`): `d = v`;
//! - rim (`u > 0`, `v > 0`): `d = √(u² + v²)`, the distance to the circular edge.
//!
//! Each region is a function `D(u, v)`; in Cartesian components, with the radial unit
//! vector `ρ̂` and `â = sign(h) a`, `∇d = D_u ρ̂ + D_v â` and
//! `∇²d = D_uu ρ̂ρ̂ᵀ + D_uv (ρ̂âᵀ + âρ̂ᵀ) + D_vv ââᵀ + (D_u/ρ)(I − aaᵀ − ρ̂ρ̂ᵀ)`.
//! Outside the cylinder `d` is C¹ (the distance to a convex set); its Hessian jumps across
//! the region boundaries. Inside, `d` has a kink on the medial surface `u = v`.

use super::geometry::SpatialArm;
use nalgebra::{Matrix3, Vector3};

/// A cylinder parameter outside what is allowed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("cylinder parameter `{field}` = {value}: {allowed}")]
pub struct CylinderError {
    /// The field's name (`center.x`, …, `axis`, `radius`, `length`).
    pub field: &'static str,
    /// The value given, printed.
    pub value: String,
    /// What is allowed.
    pub allowed: &'static str,
}

/// A solid finite circular cylinder: centre `c` (m), unit axis `a`, radius `R` (m) and
/// length `L` (m); its caps are the discs at `c ± (L/2) a`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cylinder {
    /// Centre `c`, m (the midpoint of the axis segment).
    pub center: Vector3<f64>,
    /// Unit axis `a` (dimensionless).
    pub axis: Vector3<f64>,
    /// Radius `R`, m.
    pub radius: f64,
    /// Length `L`, m.
    pub length: f64,
}

/// How far from 1 the norm of a stored axis may be.
const UNIT_TOLERANCE: f64 = 1e-12;

impl Cylinder {
    /// The cylinder of centre `center` (m, finite), axis along `axis` (finite and non-zero;
    /// normalised here, so any length is accepted), radius `radius` (m, > 0) and length
    /// `length` (m, > 0).
    pub fn new(
        center: [f64; 3],
        axis: [f64; 3],
        radius: f64,
        length: f64,
    ) -> Result<Self, CylinderError> {
        let axis = Vector3::from(axis);
        let norm = axis.norm();
        if !(axis.iter().all(|a| a.is_finite()) && norm > 0.0) {
            return Err(CylinderError {
                field: "axis",
                value: format!("[{}, {}, {}]", axis.x, axis.y, axis.z),
                allowed: "a finite, non-zero direction (it is normalised)",
            });
        }
        let cylinder = Self { center: Vector3::from(center), axis: axis / norm, radius, length };
        cylinder.validate()?;
        Ok(cylinder)
    }

    /// Checks the centre (finite), the axis (a unit vector: [`Cylinder::new`] normalises,
    /// a cylinder built field by field must give one), the radius and the length (finite,
    /// > 0).
    pub fn validate(&self) -> Result<(), CylinderError> {
        let error = |field, value: String, allowed| Err(CylinderError { field, value, allowed });
        for (field, v) in
            [("center.x", self.center.x), ("center.y", self.center.y), ("center.z", self.center.z)]
        {
            if !v.is_finite() {
                return error(field, v.to_string(), "a finite number (m)");
            }
        }
        let a = self.axis;
        if !(a.iter().all(|c| c.is_finite()) && (a.norm() - 1.0).abs() <= UNIT_TOLERANCE) {
            return error(
                "axis",
                format!("[{}, {}, {}]", a.x, a.y, a.z),
                "a unit vector (Cylinder::new normalises any finite non-zero direction)",
            );
        }
        if !(self.radius.is_finite() && self.radius > 0.0) {
            return error("radius", self.radius.to_string(), "a radius > 0 m");
        }
        if !(self.length.is_finite() && self.length > 0.0) {
            return error("length", self.length.to_string(), "a length > 0 m");
        }
        Ok(())
    }

    /// Whether the cylinder comes within `φ_base` of the clamped base's centre (the
    /// origin): then it cuts the base section, and no configuration of the arm is free of
    /// it.
    pub fn overlaps_base(&self, arm: &SpatialArm) -> bool {
        self.surface_gap(&Vector3::zeros(), arm.radius_base) <= 0.0
    }

    /// The gap between the arm's surface, a sphere of radius `arm_radius` (m) about
    /// `position` (m), and the cylinder's surface, m: the signed distance of `position` to
    /// the solid cylinder minus `arm_radius` (negative: penetration).
    pub fn surface_gap(&self, position: &Vector3<f64>, arm_radius: f64) -> f64 {
        self.local(position).distance() - arm_radius
    }

    /// `∇_r` of [`Cylinder::surface_gap`]: the outward unit normal of the nearest surface
    /// point (dimensionless). On the axis inside the side region, where `ρ̂` is undefined,
    /// a fixed direction normal to the axis is used.
    pub fn surface_gap_gradient(&self, position: &Vector3<f64>) -> Vector3<f64> {
        self.local(position).gradient()
    }

    /// The gap, its gradient (dimensionless) and its Hessian `∇²_r` (1/m) at once.
    pub fn surface_gap_derivatives(
        &self,
        position: &Vector3<f64>,
        arm_radius: f64,
    ) -> (f64, Vector3<f64>, Matrix3<f64>) {
        let p = self.local(position);
        (p.distance() - arm_radius, p.gradient(), p.hessian(&self.axis))
    }

    fn local(&self, position: &Vector3<f64>) -> Local {
        let d = position - self.center;
        let h = d.dot(&self.axis);
        let radial = d - h * self.axis;
        let rho = radial.norm();
        let rho_hat = if rho > 0.0 {
            radial / rho
        } else {
            // any unit normal of the axis: the one from the smallest axis component
            let e = Vector3::ith(self.axis.iamin(), 1.0);
            let n = e - e.dot(&self.axis) * self.axis;
            n / n.norm()
        };
        let axial = if h >= 0.0 { self.axis } else { -self.axis };
        Local { u: rho - self.radius, v: h.abs() - 0.5 * self.length, rho, rho_hat, axial }
    }
}

/// A point in the cylinder's frame.
struct Local {
    /// `ρ − R`, m.
    u: f64,
    /// `|h| − L/2`, m.
    v: f64,
    /// `ρ`, m.
    rho: f64,
    /// `ρ̂`.
    rho_hat: Vector3<f64>,
    /// `â = sign(h) a`.
    axial: Vector3<f64>,
}

enum Region {
    Side,
    Cap,
    Rim,
}

impl Local {
    fn region(&self) -> Region {
        if self.u > 0.0 && self.v > 0.0 {
            Region::Rim
        } else if self.u >= self.v {
            Region::Side
        } else {
            Region::Cap
        }
    }

    fn distance(&self) -> f64 {
        match self.region() {
            Region::Side => self.u,
            Region::Cap => self.v,
            Region::Rim => self.u.hypot(self.v),
        }
    }

    /// `(D_u, D_v)`.
    fn slopes(&self) -> (f64, f64) {
        match self.region() {
            Region::Side => (1.0, 0.0),
            Region::Cap => (0.0, 1.0),
            Region::Rim => {
                let d = self.u.hypot(self.v);
                (self.u / d, self.v / d)
            }
        }
    }

    fn gradient(&self) -> Vector3<f64> {
        let (du, dv) = self.slopes();
        du * self.rho_hat + dv * self.axial
    }

    fn hessian(&self, axis: &Vector3<f64>) -> Matrix3<f64> {
        let (du, _) = self.slopes();
        let (duu, duv, dvv) = match self.region() {
            Region::Side | Region::Cap => (0.0, 0.0, 0.0),
            Region::Rim => {
                let d = self.u.hypot(self.v);
                let d3 = d * d * d;
                (self.v * self.v / d3, -self.u * self.v / d3, self.u * self.u / d3)
            }
        };
        let (n, a) = (&self.rho_hat, &self.axial);
        let mut hessian = duu * n * n.transpose()
            + duv * (n * a.transpose() + a * n.transpose())
            + dvv * a * a.transpose();
        if du != 0.0 && self.rho > 0.0 {
            let tangential = Matrix3::identity() - axis * axis.transpose() - n * n.transpose();
            hessian += (du / self.rho) * tangential;
        }
        hessian
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// COOMM's grasp object.
    fn coomm() -> Cylinder {
        Cylinder::new([0.06, -0.05, 0.02], [0.0, 0.0, 1.0], 0.02, 0.4).unwrap()
    }

    #[test]
    fn gaps_at_hand_points_are_the_distances_to_side_cap_and_rim() {
        let c = coomm();
        let gap = |p: [f64; 3], phi: f64| c.surface_gap(&Vector3::from(p), phi);
        // side: 0.03 m from the axis at the centre's height → 0.01 m out, minus φ
        assert!((gap([0.09, -0.05, 0.02], 0.004) - 0.006).abs() < 1e-15);
        // cap: on the axis 0.05 m above the top cap at z = 0.22 m
        assert!((gap([0.06, -0.05, 0.27], 0.0) - 0.05).abs() < 1e-15);
        // rim: 0.05 m from the axis (0.03 m out), 0.04 m below the bottom cap at z = −0.18 → 0.05 m
        assert!((gap([0.06, 0.0, -0.22], 0.0) - 0.05).abs() < 1e-15);
        // inside: on the axis at the centre, nearest is the side, 0.02 m deep
        assert!((gap([0.06, -0.05, 0.02], 0.0) + 0.02).abs() < 1e-15);
        // inside near the top cap: 0.005 m below it, 0.01 m from the axis
        assert!((gap([0.07, -0.05, 0.215], 0.0) + 0.005).abs() < 1e-15);
        let normal = c.surface_gap_gradient(&Vector3::new(0.06, 0.0, -0.22));
        assert!((normal - Vector3::new(0.0, 0.6, -0.8)).norm() < 1e-15);
    }

    #[test]
    fn bad_cylinders_name_the_field() {
        let field = |r: Result<Cylinder, CylinderError>| r.unwrap_err().field;
        assert_eq!(
            field(Cylinder::new([0.0, f64::NAN, 0.0], [0.0, 0.0, 1.0], 0.02, 0.4)),
            "center.y"
        );
        assert_eq!(field(Cylinder::new([0.1, 0.0, 0.0], [0.0, 0.0, 0.0], 0.02, 0.4)), "axis");
        assert_eq!(
            field(Cylinder::new([0.1, 0.0, 0.0], [0.0, f64::INFINITY, 0.0], 0.02, 0.4)),
            "axis"
        );
        assert_eq!(field(Cylinder::new([0.1, 0.0, 0.0], [0.0, 0.0, 1.0], 0.0, 0.4)), "radius");
        assert_eq!(field(Cylinder::new([0.1, 0.0, 0.0], [0.0, 0.0, 1.0], 0.02, -1.0)), "length");
        let by_hand = Cylinder { axis: Vector3::new(0.0, 0.0, 2.0), ..coomm() };
        assert_eq!(by_hand.validate().unwrap_err().field, "axis");
        let normalised = Cylinder::new([0.1, 0.0, 0.0], [0.0, 0.0, 3.0], 0.02, 0.4).unwrap();
        assert_eq!(normalised.axis, Vector3::z());
    }

    #[test]
    fn a_cylinder_within_the_base_radius_of_the_origin_overlaps_the_base() {
        let arm = SpatialArm::coomm();
        assert!(!coomm().overlaps_base(&arm));
        let near = Cylinder::new([0.0, 0.031, 0.0], [0.0, 0.0, 1.0], 0.02, 0.4).unwrap();
        assert!(near.overlaps_base(&arm), "0.011 m from the origin, φ_base = 0.012 m");
        let clear = Cylinder::new([0.0, 0.033, 0.0], [0.0, 0.0, 1.0], 0.02, 0.4).unwrap();
        assert!(!clear.overlaps_base(&arm));
    }

    fn cylinder() -> impl Strategy<Value = Cylinder> {
        (
            prop::array::uniform3(-0.1..0.1f64),
            prop::array::uniform3(-1.0..1.0f64),
            0.005..0.05f64,
            0.01..0.4f64,
        )
            .prop_filter_map("a non-zero axis", |(c, a, r, l)| {
                (Vector3::from(a).norm() > 0.1).then(|| Cylinder::new(c, a, r, l).unwrap())
            })
    }

    /// Points whose central differences with step `step` stay in one region: a margin of
    /// `margin` from the region boundaries (`u = 0`, `v = 0`, `u = v`) and from the axis.
    fn clear_of_boundaries(c: &Cylinder, p: &Vector3<f64>, margin: f64) -> bool {
        let l = c.local(p);
        l.u.abs() > margin && l.v.abs() > margin && (l.u - l.v).abs() > margin && l.rho > margin
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: 256,
            rng_seed: proptest::test_runner::RngSeed::Fixed(2021),
            ..ProptestConfig::default()
        })]

        /// The gradient is the central difference of the gap and the Hessian the central
        /// difference of the gradient (step 1e-7 m, away from the region boundaries where
        /// the Hessian jumps). Observed errors ≲ 1e-9 (gradient) and ≲ 1e-6 (Hessian, 1/m).
        #[test]
        fn gradient_and_hessian_are_central_differences_of_the_gap(
            c in cylinder(), offset in prop::array::uniform3(-0.3..0.3f64), phi in 0.0..0.01f64
        ) {
            let p = c.center + Vector3::from(offset);
            let step = 1e-7;
            prop_assume!(clear_of_boundaries(&c, &p, 1e-4));
            let (gap, gradient, hessian) = c.surface_gap_derivatives(&p, phi);
            prop_assert_eq!(gap, c.surface_gap(&p, phi));
            prop_assert_eq!(gradient, c.surface_gap_gradient(&p));
            for k in 0..3 {
                let e = Vector3::ith(k, step);
                let dg = (c.surface_gap(&(p + e), phi) - c.surface_gap(&(p - e), phi)) / (2.0 * step);
                prop_assert!((dg - gradient[k]).abs() < 1e-7, "∂{k}: {dg} vs {}", gradient[k]);
                let dn = (c.surface_gap_gradient(&(p + e)) - c.surface_gap_gradient(&(p - e)))
                    / (2.0 * step);
                let scale = 1.0 + hessian.column(k).norm();
                prop_assert!((dn - hessian.column(k)).norm() < 1e-5 * scale,
                    "column {k}: {dn} vs {}", hessian.column(k));
            }
            prop_assert!((gradient.norm() - 1.0).abs() < 1e-14);
        }
    }
}

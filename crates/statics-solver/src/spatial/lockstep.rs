//! The spatial elements' Newton solves in lockstep, one element per SIMD lane.
//!
//! One 6×6 solve alone is latency-bound (square roots, Horner chains, the pivots of the
//! LDLᵀ); the elements are independent, so [`LANES`] of them take their Newton steps
//! together: the constitutive law is muscle-energy's [`SpatialLanes`], the factorisation
//! [`LdltLanes`] (per lane the operations of
//! [`Ldlt6::modified_upper`](super::Ldlt6::modified_upper)), and the per-lane
//! decisions (converged, full step accepted) are masks. A lane whose element is done
//! takes the next one. A lane that leaves the common path — an indefinite `Q`, or a full
//! step that does not halve the residual — is finished by the scalar solver
//! ([`solve_spatial_element_from`]) from the same iterate, with its line search.

use super::element::{SpatialElementSolution, SpatialNotConverged, solve_spatial_element_from};
use crate::element::NewtonOptions;
use muscle_energy::Activations;
use muscle_energy::spatial::{
    SpatialEnergy, SpatialLanes, SpatialStiffnessLanes, SpatialStrainLanes, SpatialStressLanes,
    symmetric, upper_index,
};
use nalgebra::Vector6;
use rod_kinematics::spatial::SpatialStrain;

/// The rest strain `(ν, κ) = (e3, 0)`.
const REST: [f64; 6] = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0];

/// Elements per lockstep round (eight f64 lanes fill an AVX-512 register).
pub const LANES: usize = 8;

/// The modified LDLᵀ factorisation of `L` symmetric 6×6 matrices, lane-wise.
#[derive(Clone, Copy, Debug)]
pub struct LdltLanes<const L: usize> {
    l: [[[f64; L]; 6]; 6],
    inverse_d: [[f64; L]; 6],
}

impl<const L: usize> LdltLanes<L> {
    /// Per lane, [`Ldlt6::modified_upper`](super::Ldlt6::modified_upper) of `q` with pivot scale `scale`, and whether the
    /// lane's matrix is positive definite.
    #[inline]
    pub fn modified(q: &SpatialStiffnessLanes<L>, scale: &[[f64; L]; 6]) -> (Self, [bool; L]) {
        let mut l = [[[0.0; L]; 6]; 6];
        let mut d = [[0.0; L]; 6];
        let mut inverse_d = [[0.0; L]; 6];
        let mut positive_definite = [true; L];
        for j in 0..6 {
            for lane in 0..L {
                let mut dj = q[upper_index(j, j)][lane];
                for k in 0..j {
                    dj -= l[j][k][lane] * l[j][k][lane] * d[k][lane];
                }
                let bad = dj.is_nan() || dj <= 0.0;
                positive_definite[lane] &= !bad;
                let dj = if bad { dj.abs().max(1e-8 * scale[j][lane]) } else { dj };
                d[j][lane] = dj;
                inverse_d[j][lane] = 1.0 / dj;
            }
            for i in j + 1..6 {
                for lane in 0..L {
                    let mut v = q[upper_index(j, i)][lane];
                    for k in 0..j {
                        v -= l[i][k][lane] * l[j][k][lane] * d[k][lane];
                    }
                    l[i][j][lane] = v * inverse_d[j][lane];
                }
            }
        }
        (Self { l, inverse_d }, positive_definite)
    }

    /// `q⁻¹ b`, lane-wise.
    #[inline]
    pub fn solve(&self, b: &SpatialStressLanes<L>) -> SpatialStressLanes<L> {
        let mut x = *b;
        for i in 1..6 {
            for k in 0..i {
                for lane in 0..L {
                    x[i][lane] -= self.l[i][k][lane] * x[k][lane];
                }
            }
        }
        for i in 0..6 {
            for lane in 0..L {
                x[i][lane] *= self.inverse_d[i][lane];
            }
        }
        for i in (0..5).rev() {
            for k in i + 1..6 {
                for lane in 0..L {
                    x[i][lane] -= self.l[k][i][lane] * x[k][lane];
                }
            }
        }
        x
    }
}

/// The lane-`l` column of `lanes`.
#[inline]
fn column<const L: usize>(lanes: &[[f64; L]; 6], l: usize) -> Vector6<f64> {
    Vector6::from_fn(|k, _| lanes[k][l])
}

/// The upper triangle of lane `l`'s `Q`.
#[inline]
fn upper<const L: usize>(q: &SpatialStiffnessLanes<L>, l: usize) -> [[f64; 6]; 6] {
    std::array::from_fn(|i| {
        std::array::from_fn(|k| if i <= k { q[upper_index(i, k)][l] } else { 0.0 })
    })
}

/// One lane's current Newton iterate.
#[derive(Clone, Copy)]
struct Current<const L: usize> {
    w: SpatialStrainLanes<L>,
    p: SpatialStressLanes<L>,
    q: SpatialStiffnessLanes<L>,
    res: [f64; L],
}

/// The lanes and what each is doing.
struct Round<'a, const L: usize> {
    energy: &'a SpatialEnergy,
    activations: &'a Activations,
    lanes: SpatialLanes<L>,
    /// The element in each lane (`None`: idle, every element taken).
    element: [Option<usize>; L],
    /// Whether the lane's element is new (its start not yet evaluated).
    fresh: [bool; L],
    /// Newton steps taken by the lane's element.
    iterations: [usize; L],
    /// The strains to evaluate next.
    trial: SpatialStrainLanes<L>,
    /// The elastic diagonal, the pivot scale of the modified factorisation.
    scale: [[f64; L]; 6],
    /// `1/EA` and `1/(EA φ)`: the residual's scales.
    inverse_force: [f64; L],
    inverse_couple: [f64; L],
    /// The next element to take.
    next: usize,
}

impl<const L: usize> Round<'_, L> {
    /// Gives lane `lane` the next element, started from rest (so that each element's
    /// solution depends on its own strain law and activations only, not on which lane
    /// finished first); idles the lane when every element is taken.
    fn refill(&mut self, lane: usize) {
        let j = self.next;
        if j == self.energy.elements() {
            self.element[lane] = None;
            return;
        }
        let el = self.energy.element(j);
        self.lanes.load(lane, &el, self.activations.element(j));
        let d = el.elastic.diagonal();
        for k in 0..6 {
            self.trial[k][lane] = REST[k];
            self.scale[k][lane] = d[k];
        }
        let ea = el.elastic.shear_stretch.z;
        self.inverse_force[lane] = 1.0 / ea;
        self.inverse_couple[lane] = 1.0 / (ea * el.section.radius);
        self.element[lane] = Some(j);
        self.fresh[lane] = true;
        self.iterations[lane] = 0;
        self.next += 1;
    }

    /// The scaled residual `max(|n_k|/EA, |m_k|/(EA φ))` of every lane.
    #[inline]
    fn residuals(&self, p: &SpatialStressLanes<L>) -> [f64; L] {
        std::array::from_fn(|l| {
            let force = p[0][l].abs().max(p[1][l].abs()).max(p[2][l].abs());
            let couple = p[3][l].abs().max(p[4][l].abs()).max(p[5][l].abs());
            (force * self.inverse_force[l]).max(couple * self.inverse_couple[l])
        })
    }

    /// Finishes lane `l`'s element from its current iterate with the scalar solver.
    fn scalar(
        &self,
        l: usize,
        current: &Current<L>,
        options: &NewtonOptions,
    ) -> Result<SpatialElementSolution, (usize, SpatialNotConverged)> {
        let j = self.element[l].expect("a busy lane");
        let done = self.iterations[l];
        let w = SpatialStrain::from_vector(&column(&current.w, l));
        solve_spatial_element_from(&self.energy.element(j), self.activations.element(j), w, options)
            .map(|s| SpatialElementSolution { iterations: s.iterations + done, ..s })
            .map_err(|e| (j, SpatialNotConverged { iterations: e.iterations + done, ..e }))
    }
}

/// Every element's equilibrium, in lockstep rounds of [`LANES`] elements; `None` if the
/// elements' fibre layout does not fit [`SpatialLanes`] (a linear-law preset), for the
/// scalar solver to do. An element whose solve fails ends it with its index.
pub fn solve_lockstep(
    energy: &SpatialEnergy,
    activations: &Activations,
    options: &NewtonOptions,
) -> Option<Result<Vec<SpatialElementSolution>, (usize, SpatialNotConverged)>> {
    const L: usize = LANES;
    let n = energy.elements();
    let mut round = Round::<L> {
        energy,
        activations,
        lanes: SpatialLanes::new(energy)?,
        element: [None; L],
        fresh: [false; L],
        iterations: [0; L],
        trial: [[0.0; L]; 6],
        scale: [[1.0; L]; 6],
        inverse_force: [1.0; L],
        inverse_couple: [1.0; L],
        next: 0,
    };
    let mut solutions: Vec<Option<SpatialElementSolution>> = vec![None; n];
    for lane in 0..L {
        round.refill(lane);
    }
    let mut current =
        Current { w: round.trial, p: [[0.0; L]; 6], q: [[0.0; L]; 21], res: [0.0; L] };
    while round.element.iter().any(Option::is_some) {
        let (p, q) = round.lanes.stress_and_upper_stiffness(&round.trial);
        let res = round.residuals(&p);
        for l in 0..L {
            let Some(j) = round.element[l] else { continue };
            // Steps are taken only where `Q` is positive definite (else the lane went to
            // the scalar solver): a full Newton step that halves the residual is taken.
            if round.fresh[l] || res[l] <= 0.5 * current.res[l] {
                for k in 0..6 {
                    current.w[k][l] = round.trial[k][l];
                    current.p[k][l] = p[k][l];
                }
                for e in 0..21 {
                    current.q[e][l] = q[e][l];
                }
                current.res[l] = res[l];
                round.fresh[l] = false;
            } else {
                solutions[j] = Some(match round.scalar(l, &current, options) {
                    Ok(s) => s,
                    Err(e) => return Some(Err(e)),
                });
                round.refill(l);
            }
        }
        let (factor, positive_definite) = LdltLanes::modified(&current.q, &round.scale);
        let step = factor.solve(&current.p);
        for l in 0..L {
            let Some(j) = round.element[l] else { continue };
            if round.fresh[l] {
                continue;
            }
            if current.res[l] <= options.tolerance {
                solutions[j] = Some(SpatialElementSolution {
                    strain: SpatialStrain::from_vector(&column(&current.w, l)),
                    residual: column(&current.p, l),
                    stiffness: symmetric(&upper(&current.q, l)),
                    iterations: round.iterations[l],
                    positive_definite: positive_definite[l],
                });
                round.refill(l);
            } else if !positive_definite[l] || round.iterations[l] == options.max_iterations {
                solutions[j] = Some(match round.scalar(l, &current, options) {
                    Ok(s) => s,
                    Err(e) => return Some(Err(e)),
                });
                round.refill(l);
            } else {
                for k in 0..6 {
                    round.trial[k][l] = current.w[k][l] - step[k][l];
                }
                round.iterations[l] += 1;
            }
        }
    }
    Some(Ok(solutions.into_iter().map(|s| s.expect("every element solved")).collect()))
}

#[cfg(test)]
mod tests {
    use super::super::Ldlt6;
    use super::*;

    #[test]
    fn lane_factorisation_is_the_scalar_one_in_every_lane() {
        let mut q = [[0.0; 4]; 21];
        let mut scalar = Vec::new();
        for lane in 0..4 {
            let a = nalgebra::Matrix6::from_fn(|i, j| ((i * 7 + j * 3 + lane) % 5) as f64 - 2.0);
            let mut m = a * a.transpose() + nalgebra::Matrix6::identity() * 0.1;
            if lane == 3 {
                m[(4, 4)] = -1.0;
            }
            for i in 0..6 {
                for k in i..6 {
                    q[upper_index(i, k)][lane] = m[(i, k)];
                }
            }
            scalar.push(Ldlt6::modified(&m, &Vector6::repeat(1.0)));
        }
        let (lanes, pd) = LdltLanes::modified(&q, &[[1.0; 4]; 6]);
        let b: [[f64; 4]; 6] = std::array::from_fn(|k| [k as f64 - 2.5, 1.0, -0.5 * k as f64, 3.0]);
        let x = lanes.solve(&b);
        for lane in 0..4 {
            assert_eq!(pd[lane], scalar[lane].1, "lane {lane}");
            assert_eq!(column(&x, lane), scalar[lane].0.solve(&column(&b, lane)), "lane {lane}");
        }
        assert!(!pd[3]);
    }
}

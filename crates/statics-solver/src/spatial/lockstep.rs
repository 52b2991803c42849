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

use super::element::{
    SpatialElementSolution, SpatialNotConverged, scaled_residual, solve_spatial_element_from,
};
use crate::element::NewtonOptions;
use muscle_energy::Activations;
use muscle_energy::spatial::{
    SpatialEnergy, SpatialLanes, SpatialStiffnessLanes, SpatialStrainLanes, SpatialStressLanes,
    symmetric, upper_index,
};
use nalgebra::Vector6;
use rod_kinematics::spatial::SpatialStrain;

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
    let mut lanes = SpatialLanes::<L>::new(energy)?;
    let rest = SpatialStrain::REST.to_vector();
    let mut solutions: Vec<Option<SpatialElementSolution>> = vec![None; n];
    let mut element: [Option<usize>; L] = [None; L];
    let mut fresh = [false; L];
    let mut iterations = [0usize; L];
    let mut trial: SpatialStrainLanes<L> = std::array::from_fn(|k| [rest[k]; L]);
    let mut scale = [[1.0; L]; 6];
    let mut current = Current { w: trial, p: [[0.0; L]; 6], q: [[0.0; L]; 21], res: [0.0; L] };
    let mut next = 0;

    let mut refill = |lane: usize,
                      lanes: &mut SpatialLanes<L>,
                      element: &mut [Option<usize>; L],
                      trial: &mut SpatialStrainLanes<L>,
                      scale: &mut [[f64; L]; 6],
                      fresh: &mut [bool; L],
                      iterations: &mut [usize; L]| {
        if next < n {
            let el = energy.element(next);
            lanes.load(lane, &el, activations.element(next));
            let d = el.elastic.diagonal();
            for k in 0..6 {
                trial[k][lane] = rest[k];
                scale[k][lane] = d[k];
            }
            element[lane] = Some(next);
            fresh[lane] = true;
            iterations[lane] = 0;
            next += 1;
        } else {
            element[lane] = None;
        }
    };
    for lane in 0..L {
        refill(lane, &mut lanes, &mut element, &mut trial, &mut scale, &mut fresh, &mut iterations);
    }

    // Finishes lane `l`'s element from its current iterate with the scalar solver.
    let scalar = |j: usize, l: usize, current: &Current<L>, done: usize| {
        let w = SpatialStrain::from_vector(&column(&current.w, l));
        solve_spatial_element_from(&energy.element(j), activations.element(j), w, options)
            .map(|s| SpatialElementSolution { iterations: s.iterations + done, ..s })
            .map_err(|e| (j, SpatialNotConverged { iterations: e.iterations + done, ..e }))
    };

    while element.iter().any(Option::is_some) {
        let (p, q) = lanes.stress_and_upper_stiffness(&trial);
        for l in 0..L {
            let Some(j) = element[l] else { continue };
            let res = scaled_residual(&energy.element(j), &column(&p, l));
            // Steps are taken only where `Q` is positive definite (else the lane went to
            // the scalar solver): a full Newton step that halves the residual is taken.
            if fresh[l] || res <= 0.5 * current.res[l] {
                for k in 0..6 {
                    current.w[k][l] = trial[k][l];
                    current.p[k][l] = p[k][l];
                }
                for e in 0..21 {
                    current.q[e][l] = q[e][l];
                }
                current.res[l] = res;
                fresh[l] = false;
            } else {
                solutions[j] = Some(match scalar(j, l, &current, iterations[l]) {
                    Ok(s) => s,
                    Err(e) => return Some(Err(e)),
                });
                refill(
                    l,
                    &mut lanes,
                    &mut element,
                    &mut trial,
                    &mut scale,
                    &mut fresh,
                    &mut iterations,
                );
            }
        }
        let (factor, positive_definite) = LdltLanes::modified(&current.q, &scale);
        let step = factor.solve(&current.p);
        for l in 0..L {
            let Some(j) = element[l] else { continue };
            if fresh[l] {
                continue;
            }
            if current.res[l] <= options.tolerance {
                solutions[j] = Some(SpatialElementSolution {
                    strain: SpatialStrain::from_vector(&column(&current.w, l)),
                    residual: column(&current.p, l),
                    stiffness: symmetric(&upper(&current.q, l)),
                    iterations: iterations[l],
                    positive_definite: positive_definite[l],
                });
                refill(
                    l,
                    &mut lanes,
                    &mut element,
                    &mut trial,
                    &mut scale,
                    &mut fresh,
                    &mut iterations,
                );
            } else if !positive_definite[l] || iterations[l] == options.max_iterations {
                solutions[j] = Some(match scalar(j, l, &current, iterations[l]) {
                    Ok(s) => s,
                    Err(e) => return Some(Err(e)),
                });
                refill(
                    l,
                    &mut lanes,
                    &mut element,
                    &mut trial,
                    &mut scale,
                    &mut fresh,
                    &mut iterations,
                );
            } else {
                for k in 0..6 {
                    trial[k][l] = current.w[k][l] - step[k][l];
                }
                iterations[l] += 1;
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

//! Several elements' Newton solves in lockstep, one element per SIMD lane.
//!
//! One element alone is latency-bound (Horner chains, then the divisions of the LDLᵀ
//! solve); the elements are independent, so `L` of them take their Newton steps and line
//! searches together, every quantity held as `[f64; L]` so that the loops over lanes
//! vectorise, and a lane whose element is done takes the next one. The arithmetic of each
//! lane is the scalar solver's, operation for operation, so the results are bit for bit
//! those of [`solve_element`]. A lane that leaves the common path — an indefinite `Q`, the
//! iteration budget spent, or the line search out of halvings — is finished by the scalar
//! iteration from the same state.

use crate::element::{
    ElementSolution, LINE_SEARCH_STEPS, NewtonOptions, NotConverged, State, newton,
    passes_energy_test, solve_element,
};
use muscle_energy::{ElementEnergy, ForceLength};
use nalgebra::{Matrix3, Vector3};
use rod_kinematics::Strain;

/// One muscle's fibres in `L` elements.
struct FibreLanes<const L: usize> {
    offset: [f64; L],
    gradient: [[f64; L]; 3],
    /// `u^m · capacity`, N.
    scale: [f64; L],
    curve: ForceLength,
}

/// `L` elements' constants, lane-major.
struct Lanes<const L: usize> {
    ea: [f64; L],
    ga: [f64; L],
    ei: [f64; L],
    /// `EA · radius`, the couple's residual scale, N·m.
    ea_radius: [f64; L],
    fibres: Vec<FibreLanes<L>>,
}

/// `P`, the upper triangle of `Q` (q00, q01, q02, q11, q12, q22) and the scaled residual.
struct Evaluation<const L: usize> {
    p: [[f64; L]; 3],
    q: [[f64; L]; 6],
    res: [f64; L],
}

impl<const L: usize> Lanes<L> {
    /// Empty lanes for elements with the muscles and curves of `template`.
    fn new(template: &ElementEnergy<'_>) -> Self {
        let fibres = template
            .fibers
            .iter()
            .map(|f| FibreLanes {
                offset: [0.0; L],
                gradient: [[0.0; L]; 3],
                scale: [0.0; L],
                curve: f.curve,
            })
            .collect();
        Self { ea: [1.0; L], ga: [1.0; L], ei: [1.0; L], ea_radius: [1.0; L], fibres }
    }

    /// Whether `el` has the muscles and curves these lanes were made for.
    fn fits(&self, el: &ElementEnergy<'_>, u: &[f64]) -> bool {
        el.fibers.len() == self.fibres.len()
            && u.len() == self.fibres.len()
            && el.fibers.iter().zip(&self.fibres).all(|(f, lane)| f.curve == lane.curve)
    }

    /// Puts element `el` with activations `u` into lane `l`.
    fn load(&mut self, l: usize, el: &ElementEnergy<'_>, u: &[f64]) {
        self.ea[l] = el.elastic.ea;
        self.ga[l] = el.elastic.ga;
        self.ei[l] = el.elastic.ei;
        self.ea_radius[l] = el.elastic.ea * el.section.radius;
        for ((lane, f), &a) in self.fibres.iter_mut().zip(el.fibers).zip(u) {
            lane.offset[l] = f.offset;
            lane.gradient[0][l] = f.gradient.x;
            lane.gradient[1][l] = f.gradient.y;
            lane.gradient[2][l] = f.gradient.z;
            lane.scale[l] = a * f.capacity;
        }
    }

    /// `ElementEnergy::stress_and_stiffness` and the scaled residual at the strains `w`.
    #[inline]
    fn evaluate(&self, w: &[[f64; L]; 3]) -> Evaluation<L> {
        let [nu1, nu2, kappa] = w;
        let mut p = [[0.0; L]; 3];
        let mut q = [[0.0; L]; 6];
        for l in 0..L {
            p[0][l] = self.ea[l] * (nu1[l] - 1.0);
            p[1][l] = self.ga[l] * nu2[l];
            p[2][l] = self.ei[l] * kappa[l];
            q[0][l] = self.ea[l];
            q[3][l] = self.ga[l];
            q[5][l] = self.ei[l];
        }
        for f in &self.fibres {
            let [gx, gy, gz] = &f.gradient;
            let mut z = [0.0; L];
            for l in 0..L {
                z[l] = f.offset[l] + gx[l] * nu1[l] + gy[l] * nu2[l] + gz[l] * kappa[l];
            }
            let (force, slope) = f.curve.force_and_slope_lanes(&z);
            for l in 0..L {
                let sf = f.scale[l] * force[l];
                p[0][l] += gx[l] * sf;
                p[1][l] += gy[l] * sf;
                p[2][l] += gz[l] * sf;
                let s = f.scale[l] * slope[l];
                q[0][l] += gx[l] * gx[l] * s;
                q[1][l] += gx[l] * gy[l] * s;
                q[2][l] += gx[l] * gz[l] * s;
                q[3][l] += gy[l] * gy[l] * s;
                q[4][l] += gy[l] * gz[l] * s;
                q[5][l] += gz[l] * gz[l] * s;
            }
        }
        let mut res = [0.0; L];
        for l in 0..L {
            res[l] = (p[0][l].abs() / self.ea[l])
                .max(p[1][l].abs() / self.ga[l])
                .max(p[2][l].abs() / self.ea_radius[l]);
        }
        Evaluation { p, q, res }
    }
}

/// `crate::solve_positive_definite` lane by lane: `Q⁻¹ P` and whether `Q` is positive
/// definite (where it is not, that lane's solution is meaningless).
#[inline]
fn solve_positive_definite_lanes<const L: usize>(e: &Evaluation<L>) -> ([[f64; L]; 3], [bool; L]) {
    let (q, b) = (&e.q, &e.p);
    let mut x = [[0.0; L]; 3];
    let mut ok = [false; L];
    for l in 0..L {
        let d0 = q[0][l];
        let (l10, l20) = (q[1][l] / d0, q[2][l] / d0);
        let d1 = q[3][l] - l10 * l10 * d0;
        let l21 = (q[4][l] - l20 * l10 * d0) / d1;
        let d2 = q[5][l] - l20 * l20 * d0 - l21 * l21 * d1;
        let y1 = b[1][l] - l10 * b[0][l];
        let y2 = b[2][l] - l20 * b[0][l] - l21 * y1;
        let x2 = y2 / d2;
        let x1 = y1 / d1 - l21 * x2;
        x[0][l] = b[0][l] / d0 - l10 * x1 - l20 * x2;
        x[1][l] = x1;
        x[2][l] = x2;
        ok[l] = (d0 > 0.0) & (d1 > 0.0) & (d2 > 0.0);
    }
    (x, ok)
}

fn state<const L: usize>(w: &[[f64; L]; 3], e: &Evaluation<L>, l: usize, it: usize) -> State {
    let q = &e.q;
    State {
        w: Strain { nu1: w[0][l], nu2: w[1][l], kappa: w[2][l] },
        p: Vector3::new(e.p[0][l], e.p[1][l], e.p[2][l]),
        q: Matrix3::new(
            q[0][l], q[1][l], q[2][l], q[1][l], q[3][l], q[4][l], q[2][l], q[4][l], q[5][l],
        ),
        res: e.res[l],
        iteration: it,
    }
}

/// [`solve_element`] for every `(element, activations)` of `jobs`, `L` at a time, bit for
/// bit the same results (module docs), in the order of `jobs`. A lane whose element is
/// done takes the next one. Elements whose muscles or curves differ from the first's are
/// solved one by one.
pub fn solve_elements<const L: usize>(
    jobs: &[(ElementEnergy<'_>, &[f64])],
    options: &NewtonOptions,
) -> Vec<Result<ElementSolution, NotConverged>> {
    let mut results: Vec<Option<Result<ElementSolution, NotConverged>>> = vec![None; jobs.len()];
    let Some((first, _)) = jobs.first() else {
        return Vec::new();
    };
    let mut lanes = Lanes::<L>::new(first);
    let mut queue = Vec::with_capacity(jobs.len());
    for (i, (el, u)) in jobs.iter().enumerate() {
        if lanes.fits(el, u) {
            queue.push(i);
        } else {
            results[i] = Some(solve_element(el, u, options));
        }
    }
    let mut next = queue.into_iter();
    // Per lane: its job, strain, Newton iteration, search direction `d = −Q⁻¹P` (None: a
    // new one is needed), step length `t` and halvings taken.
    let mut job: [Option<usize>; L] = [None; L];
    let mut w = [[1.0; L], [0.0; L], [0.0; L]];
    let mut here = Evaluation { p: [[0.0; L]; 3], q: [[0.0; L]; 6], res: [0.0; L] };
    let mut iteration = [0usize; L];
    let mut direction: [Option<[f64; 3]>; L] = [None; L];
    let mut t = [1.0; L];
    let mut halvings = [0usize; L];
    // A lane just loaded has its rest state evaluated with the next trials.
    let mut fresh = [false; L];
    loop {
        let mut finish =
            |l: usize, r: Result<ElementSolution, NotConverged>, job: &mut [Option<usize>; L]| {
                results[job[l].take().expect("an occupied lane")] = Some(r);
            };
        let deciding = |l: usize| job[l].is_some() && !fresh[l] && direction[l].is_none();
        if (0..L).any(deciding) {
            let (x, positive_definite) = solve_positive_definite_lanes(&here);
            for l in 0..L {
                let Some(i) = job[l] else { continue };
                if fresh[l] || direction[l].is_some() {
                    continue;
                }
                let (el, u) = &jobs[i];
                if here.res[l] <= options.tolerance {
                    let done = state(&w, &here, l, iteration[l]).solution(positive_definite[l]);
                    finish(l, Ok(done), &mut job);
                } else if iteration[l] == options.max_iterations || !positive_definite[l] {
                    let r = newton(el, u, options, state(&w, &here, l, iteration[l]));
                    finish(l, r, &mut job);
                } else {
                    direction[l] = Some([-x[0][l], -x[1][l], -x[2][l]]);
                    (t[l], halvings[l]) = (1.0, 0);
                }
            }
        }
        for l in 0..L {
            if job[l].is_none() {
                if let Some(i) = next.next() {
                    let (el, u) = &jobs[i];
                    lanes.load(l, el, u);
                    job[l] = Some(i);
                    (w[0][l], w[1][l], w[2][l]) = (1.0, 0.0, 0.0);
                    (iteration[l], direction[l], fresh[l]) = (0, None, true);
                }
            }
        }
        if job.iter().all(Option::is_none) {
            break;
        }
        let mut to = w;
        for l in 0..L {
            if let (Some(_), Some(d)) = (job[l], &direction[l]) {
                for k in 0..3 {
                    to[k][l] = w[k][l] + d[k] * t[l];
                }
            }
        }
        let trial = lanes.evaluate(&to);
        for l in 0..L {
            if fresh[l] {
                copy_lane(&mut here, &trial, l);
                fresh[l] = false;
            }
        }
        for l in 0..L {
            let (Some(i), Some(d)) = (job[l], direction[l]) else {
                continue;
            };
            let (el, u) = &jobs[i];
            // The scalar iteration's tests: the full step is taken if it halves the
            // residual; any step if it passes the line search's energy test.
            let accept = (t[l] == 1.0 && trial.res[l] <= 0.5 * here.res[l]) || {
                let at = state(&w, &here, l, iteration[l]);
                let target = Strain { nu1: to[0][l], nu2: to[1][l], kappa: to[2][l] };
                passes_energy_test(el, u, &at, &target, &Vector3::from(d), t[l], trial.res[l])
            };
            if accept {
                for k in 0..3 {
                    w[k][l] = to[k][l];
                }
                copy_lane(&mut here, &trial, l);
                iteration[l] += 1;
                direction[l] = None;
            } else if halvings[l] + 1 == LINE_SEARCH_STEPS {
                // Out of halvings: the scalar solver reports it.
                let r = newton(el, u, options, state(&w, &here, l, iteration[l]));
                finish(l, r, &mut job);
                direction[l] = None;
            } else {
                t[l] *= 0.5;
                halvings[l] += 1;
            }
        }
    }
    results.into_iter().map(|r| r.expect("every job ends converged or failed")).collect()
}

fn copy_lane<const L: usize>(to: &mut Evaluation<L>, from: &Evaluation<L>, l: usize) {
    for k in 0..3 {
        to.p[k][l] = from.p[k][l];
    }
    for k in 0..6 {
        to.q[k][l] = from.q[k][l];
    }
    to.res[l] = from.res[l];
}

//! Several elements' Newton solves in lockstep, one element per SIMD lane.
//!
//! One element alone is latency-bound (Horner chains, then the divisions of the LDLᵀ
//! solve); the elements are independent, so `L` of them take their Newton steps and line
//! searches together: the constitutive law is muscle-energy's [`ElementLanes`], the
//! factorisation the crate's one lane-generic LDLᵀ, and the per-lane decisions (converged,
//! step accepted, step halved) are masks, so that a round — one trial evaluation of every
//! lane — is straight-line vector code. A lane whose element is done takes the next one.
//! The arithmetic of each lane is the scalar solver's, operation for operation, so the
//! results are bit for bit those of [`solve_element`]. A lane that leaves the common path
//! — an indefinite `Q`, the iteration budget spent, or the line search out of halvings —
//! is finished by the scalar iteration from the same state.

use crate::element::{
    ElementSolution, LINE_SEARCH_STEPS, NewtonOptions, NotConverged, START_SHORTENING, State,
    newton, residual_weights, solve_element, start_from,
};
use crate::ldlt::Ldlt;
use muscle_energy::{ElementEnergy, ElementLanes, StiffnessLanes, StrainLanes, StressLanes};
use nalgebra::{Matrix3, Vector3};
use rod_kinematics::Strain;

/// `P` and the upper triangle of `Q` of every lane at one strain each, with the scaled
/// residual `max(|n1|/EA, |n2|/GA, |m|/(EA φ))`.
#[derive(Clone, Copy)]
struct Evaluation<const L: usize> {
    p: StressLanes<L>,
    q: StiffnessLanes<L>,
    res: [f64; L],
}

impl<const L: usize> Evaluation<L> {
    /// Takes lane `l` of `from` where `take[l]`.
    #[inline(always)]
    fn take_where(&mut self, from: &Self, take: &[bool; L]) {
        let select = |to: &mut [f64; L], from: &[f64; L]| {
            for ((x, &y), &t) in to.iter_mut().zip(from).zip(take) {
                *x = if t { y } else { *x };
            }
        };
        for k in 0..3 {
            select(&mut self.p[k], &from.p[k]);
        }
        for k in 0..6 {
            select(&mut self.q[k], &from.q[k]);
        }
        select(&mut self.res, &from.res);
    }

    /// Lane `l` as the scalar solver's state at strain `w`, iteration `iteration`.
    fn state(&self, w: &StrainLanes<L>, l: usize, iteration: usize) -> State {
        let q = &self.q;
        State {
            w: Strain { nu1: w[0][l], nu2: w[1][l], kappa: w[2][l] },
            p: Vector3::new(self.p[0][l], self.p[1][l], self.p[2][l]),
            q: Matrix3::new(
                q[0][l], q[1][l], q[2][l], q[1][l], q[3][l], q[4][l], q[2][l], q[4][l], q[5][l],
            ),
            res: self.res[l],
            iteration,
        }
    }
}

/// The elements in the lanes with the reciprocal residual scales `1/EA`, `1/GA`,
/// `1/(EA φ)` of each.
struct Lanes<const L: usize> {
    law: ElementLanes<L>,
    weights: [[f64; L]; 3],
}

impl<const L: usize> Lanes<L> {
    fn load(&mut self, l: usize, el: &ElementEnergy<'_>, u: &[f64]) {
        self.law.load(l, el, u);
        let w = residual_weights(el);
        (self.weights[0][l], self.weights[1][l], self.weights[2][l]) = (w[0], w[1], w[2]);
    }

    /// `P`, `Q` and the scaled residual of every lane at the strains `w`.
    #[inline(always)]
    fn evaluate(&self, w: &StrainLanes<L>) -> Evaluation<L> {
        let (p, q) = self.law.stress_and_stiffness(w);
        let [a, b, c] = &self.weights;
        let mut res = [0.0; L];
        for l in 0..L {
            res[l] = (p[0][l].abs() * a[l]).max(p[1][l].abs() * b[l]).max(p[2][l].abs() * c[l]);
        }
        Evaluation { p, q, res }
    }
}

#[inline(always)]
fn any<const L: usize>(mask: &[bool; L]) -> bool {
    mask.iter().fold(false, |a, &b| a | b)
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
    solve_elements_into::<L>(jobs, options, &mut |i, r| results[i] = Some(r));
    results.into_iter().map(|r| r.expect("every job ends converged or failed")).collect()
}

/// [`solve_elements`], handing each job's index and result to `done` as it finishes.
pub(crate) fn solve_elements_into<const L: usize>(
    jobs: &[(ElementEnergy<'_>, &[f64])],
    options: &NewtonOptions,
    done: &mut dyn FnMut(usize, Result<ElementSolution, NotConverged>),
) {
    let Some((first, _)) = jobs.first() else {
        return;
    };
    let mut lanes = Lanes { law: ElementLanes::<L>::new(first), weights: [[1.0; L]; 3] };
    let mut queue = Vec::with_capacity(jobs.len());
    for (i, (el, u)) in jobs.iter().enumerate() {
        if lanes.law.fits(el, u) {
            queue.push(i);
        } else {
            done(i, solve_element(el, u, options));
        }
    }
    // Every queued element's start, L at a time (`Q̃` is positive definite).
    let mut starts = Vec::with_capacity(queue.len());
    let mut secant = lanes.law.clone();
    for chunk in queue.chunks(L) {
        for (l, &i) in chunk.iter().enumerate() {
            secant.load(l, &jobs[i].0, jobs[i].1);
        }
        let (q, p) = secant.secant_system(START_SHORTENING);
        let (factor, _) = Ldlt::factor(&q);
        let x = factor.solve(&p);
        starts.extend((0..chunk.len()).map(|l| start_from([x[0][l], x[1][l], x[2][l]])));
    }
    let mut next = queue.into_iter().zip(starts);
    // Per lane: its job (`occupied`), strain `w` with its evaluation `here`, Newton
    // iteration, and, while `searching`, the direction `d = −Q⁻¹P`, the step length `t`
    // and the halvings taken. A lane just loaded (`fresh`) has its start evaluated
    // together with the other lanes' trial steps.
    let mut job = [0usize; L];
    let mut occupied = [false; L];
    let mut w: StrainLanes<L> = [[1.0; L], [0.0; L], [0.0; L]];
    let mut here = Evaluation { p: [[0.0; L]; 3], q: [[0.0; L]; 6], res: [0.0; L] };
    let mut iteration = [0usize; L];
    let mut searching = [false; L];
    let mut d = [[0.0; L]; 3];
    let mut t = [1.0; L];
    let mut halvings = [0usize; L];
    let mut fresh = [false; L];
    // `W` at `w`, where `energy_known`.
    let mut energy = [0.0; L];
    let mut energy_known = [false; L];
    let mut finish = |l: usize, r: Result<ElementSolution, NotConverged>, job: &[usize; L]| {
        done(job[l], r);
    };
    loop {
        // Lanes at a new iterate: converged, handed to the scalar solver, or a new
        // Newton direction.
        let mut deciding = [false; L];
        for l in 0..L {
            deciding[l] = occupied[l] & !fresh[l] & !searching[l];
        }
        if any(&deciding) {
            let (factor, positive_definite) = Ldlt::factor(&here.q);
            let x = factor.solve(&here.p);
            let mut leaving = [false; L];
            for l in 0..L {
                let converged = here.res[l] <= options.tolerance;
                let scalar = iteration[l] == options.max_iterations || !positive_definite[l];
                leaving[l] = deciding[l] & (converged | scalar);
                let start = deciding[l] & !leaving[l];
                for k in 0..3 {
                    d[k][l] = if start { -x[k][l] } else { d[k][l] };
                }
                t[l] = if start { 1.0 } else { t[l] };
                halvings[l] = if start { 0 } else { halvings[l] };
                searching[l] |= start;
            }
            if any(&leaving) {
                for l in (0..L).filter(|&l| leaving[l]) {
                    let (el, u) = &jobs[job[l]];
                    let at = here.state(&w, l, iteration[l]);
                    let r = if here.res[l] <= options.tolerance {
                        Ok(at.solution(positive_definite[l]))
                    } else {
                        newton(el, u, options, at)
                    };
                    finish(l, r, &job);
                    occupied[l] = false;
                }
            }
        }
        for l in 0..L {
            if !occupied[l]
                && let Some((i, w0)) = next.next()
            {
                let (el, u) = &jobs[i];
                lanes.load(l, el, u);
                (job[l], occupied[l], fresh[l]) = (i, true, true);
                (w[0][l], w[1][l], w[2][l]) = (w0.nu1, w0.nu2, w0.kappa);
                (iteration[l], energy_known[l]) = (0, false);
            }
        }
        if !any(&occupied) {
            break;
        }
        let mut to = w;
        for k in 0..3 {
            for l in 0..L {
                let step = w[k][l] + d[k][l] * t[l];
                to[k][l] = if searching[l] { step } else { w[k][l] };
            }
        }
        let trial = lanes.evaluate(&to);
        here.take_where(&trial, &fresh);
        fresh = [false; L];
        // The scalar iteration's tests: the full step is taken if it halves the residual;
        // any step if it passes the line search's energy test (Armijo on `W`, or, once
        // energy differences are at round-off, a lower residual).
        let mut accept = [false; L];
        let mut test_energy = [false; L];
        let mut known_after = [false; L];
        for l in 0..L {
            let full = (t[l] == 1.0) & (trial.res[l] <= 0.5 * here.res[l]);
            accept[l] = searching[l] & full;
            test_energy[l] = searching[l] & !full;
        }
        if any(&test_energy) {
            // `W` here is known where the last step was accepted by this test.
            let mut unknown = [false; L];
            for l in 0..L {
                unknown[l] = test_energy[l] & !energy_known[l];
            }
            if any(&unknown) {
                let e = lanes.law.energy(&w);
                for l in 0..L {
                    energy[l] = if unknown[l] { e[l] } else { energy[l] };
                    energy_known[l] |= unknown[l];
                }
            }
            let e_trial = lanes.law.energy(&to);
            for l in 0..L {
                let slope =
                    here.p[0][l] * d[0][l] + here.p[1][l] * d[1][l] + here.p[2][l] * d[2][l];
                let roundoff = 8.0 * f64::EPSILON * (energy[l].abs() + e_trial[l].abs());
                let armijo = e_trial[l] - energy[l] <= 1e-4 * t[l] * slope;
                let flat = (e_trial[l] - energy[l] <= roundoff) & (trial.res[l] < here.res[l]);
                let passes = test_energy[l] & (armijo | flat);
                accept[l] |= passes;
                energy[l] = if passes { e_trial[l] } else { energy[l] };
                known_after[l] = passes;
            }
        }
        let mut exhausted = [false; L];
        for l in 0..L {
            let a = accept[l];
            energy_known[l] = if a { known_after[l] } else { energy_known[l] };
            for k in 0..3 {
                w[k][l] = if a { to[k][l] } else { w[k][l] };
            }
            iteration[l] += a as usize;
            let rejected = searching[l] & !a;
            exhausted[l] = rejected & (halvings[l] + 1 == LINE_SEARCH_STEPS);
            let halve = rejected & !exhausted[l];
            t[l] = if halve { 0.5 * t[l] } else { t[l] };
            halvings[l] += halve as usize;
            searching[l] = halve;
        }
        here.take_where(&trial, &accept);
        if any(&exhausted) {
            // Out of halvings: the scalar solver reports it.
            for l in (0..L).filter(|&l| exhausted[l]) {
                let (el, u) = &jobs[job[l]];
                finish(l, newton(el, u, options, here.state(&w, l, iteration[l])), &job);
                occupied[l] = false;
            }
        }
    }
}

//! `(H_FF + νI)⁻¹` by a Riccati sweep along the arm: the exact Newton step in O(N M³).
//!
//! Every term of `∇²J = ℓI + D + K + (task)` ([`crate::hessian`]) is a sum, over elements
//! and nodes, of quadratics in one element's activation change `v_j` and the linearised pose
//! change `δq_j = (δx, δy, δθ)` of its proximal node, and the kinematics (eq. (1)) carry
//! `δq` from node to node: `δq_{j+1} = A_j δq_j + B_j v_j`, `δq_0 = 0` (the clamped base),
//! `A_j = [[1, 0, −Δy_j], [0, 1, Δx_j], [0, 0, 1]]` (`Δr_j` the element's chord, m),
//! `B_j = C_j S_j` with `S_j = ∂w_j/∂α_j` and `C_j = ∂Δq_j/∂w_j`
//! (the matrix `B_j` of the adjoint sweep, [`crate::adjoint`]):
//!
//! - `ℓI + D + νI`: `½ v_jᵀ ((ℓ + ν)I + D_j) v_j`;
//! - `K`: `½ b_j φ_j² + φ_j u_jᵀ v_j`, with `φ_j = δθ_j + ½ ℓ δκ_j` the change of the
//!   midpoint angle `θ̄_j`, `b_j = −Λ_j·Δr_j` and `u_j` the cross terms;
//! - the task: `½ δq_iᵀ W_i δq_i`, `W_i = ∂²T/∂q_i²` of [`crate::Task::add_pose_hessian`]
//!   (for a grasp exact, its concave parts at penetrating nodes included; the operator's
//!   `GᵀG` keeps only the positive semidefinite model `Σ c cᵀ` of the curvature rows).
//!
//! So minimising `½ vᵀ(H_FF + νI)v + gᵀv` is a discrete linear–quadratic regulator problem,
//! which the backward Riccati recursion solves exactly (dynamic programming: block
//! elimination of one element at a time, from the tip). The free block is positive definite
//! exactly when every stage's pivot `Q_vv` is; at the first one that is not, the sweep stops
//! with a direction of non-positive curvature (the pivot's lowest eigenvector, carried to the
//! tip by the stages already eliminated).

use crate::hessian::HessianOperator;
use crate::problem::{Evaluation, Problem};
use nalgebra::{DMatrix, Matrix3, Vector3};
use std::cell::RefCell;

/// The stage data of `∇²J` at one evaluation, for any free set and damping.
pub(super) struct Chain {
    muscles: usize,
    elements: usize,
    /// Chord `(Δx_j, Δy_j)` of each element, m.
    chords: Vec<(f64, f64)>,
    /// `b_j = −Λ_j·Δr_j`, the midpoint angle's curvature in `K`.
    bend: Vec<f64>,
    /// Per element and muscle (index `j M + m`): column `m` of `B_j = C_j S_j`, ...
    inputs: Vec<Vector3<f64>>,
    /// ... `½ ℓ ∂κ_j/∂α_mj`, the midpoint angle's change per unit activation, ...
    half: Vec<f64>,
    /// ... and the cross term `u_jm` of `K`.
    cross: Vec<f64>,
    /// `ℓI + D_j`, element-major `M × M` blocks.
    blocks: Vec<f64>,
    /// `W_i` per node (N + 1), `None` where it is zero.
    weights: Vec<Option<Matrix3<f64>>>,
    /// [`Self::apply`]'s work: the linearised poses and midpoint-angle changes.
    work: RefCell<(Vec<Vector3<f64>>, Vec<f64>)>,
}

impl Chain {
    /// The chain of `∇²J` of `problem` at `eval` (the element terms of
    /// [`Problem::hessian_operator`], the task's pose-space Hessian as node weights).
    pub(super) fn new(problem: &Problem, eval: &Evaluation) -> Self {
        let l = problem.arm().element_length();
        let eq = &eval.equilibrium;
        let (muscles, elements) = (problem.muscles(), problem.energy().elements());
        let op: HessianOperator = problem.hessian_element_terms(eval);
        let trig = &eval.midpoint_trig;
        let mut chords = Vec::with_capacity(elements);
        let mut inputs = Vec::with_capacity(elements * muscles);
        for j in 0..elements {
            let (sn, cs) = trig[j];
            let (from, to) = (&eq.poses[j], &eq.poses[j + 1]);
            let (dx, dy) = (to.x - from.x, to.y - from.y);
            chords.push((dx, dy));
            for s in eval.sensitivity.element(j) {
                inputs.push(Vector3::new(
                    l * cs * s.x - l * sn * s.y - 0.5 * l * dy * s.z,
                    l * sn * s.x + l * cs * s.y + 0.5 * l * dx * s.z,
                    l * s.z,
                ));
            }
        }
        let mut hessians = vec![Matrix3::zeros(); elements + 1];
        problem.task().add_pose_hessian(problem.arm(), &eq.poses, &mut hessians);
        let weights = hessians.into_iter().map(|w| (w != Matrix3::zeros()).then_some(w)).collect();
        let half = op.curvature_rows.iter().map(|k| 0.5 * l * k).collect();
        let mut blocks = op.blocks;
        for (i, d) in blocks.iter_mut().enumerate() {
            if i % (muscles * muscles) % (muscles + 1) == 0 {
                *d += l;
            }
        }
        let (bend, cross) = (op.bend, op.cross);
        let work = RefCell::new((Vec::with_capacity(elements + 1), Vec::with_capacity(elements)));
        Self { muscles, elements, chords, bend, inputs, half, cross, blocks, weights, work }
    }

    /// `∇²J v` in O(N M²): the linearised poses forward from the base, the node weights,
    /// then their pull-back to the activations (where [`HessianOperator::apply`]'s `GᵀG`
    /// costs O(K M N) for `K` curvature rows).
    pub(super) fn apply(&self, v: &[f64]) -> Vec<f64> {
        let (mm, ne) = (self.muscles, self.elements);
        // Forward: δq_j and the midpoint angle's change φ_j.
        let (states, phi) = &mut *self.work.borrow_mut();
        states.clear();
        phi.clear();
        let mut x = Vector3::zeros();
        states.push(x);
        for j in 0..ne {
            let (dx, dy) = self.chords[j];
            let vj = &v[j * mm..(j + 1) * mm];
            let mut next = Vector3::new(x.x - dy * x.z, x.y + dx * x.z, x.z);
            let mut f = x.z;
            for ((&vm, b), h) in vj.iter().zip(&self.inputs[j * mm..]).zip(&self.half[j * mm..]) {
                f += h * vm;
                next += b * vm;
            }
            phi.push(f);
            x = next;
            states.push(x);
        }
        // Backward: the costate λ_j of the quadratic form's pose part.
        let mut out = vec![0.0; v.len()];
        let mut lambda = self.weighted(ne, &states[ne]);
        for j in (0..ne).rev() {
            let (dx, dy) = self.chords[j];
            let at = j * mm..(j + 1) * mm;
            let (vj, cross, half) =
                (&v[at.clone()], &self.cross[at.clone()], &self.half[at.clone()]);
            let uv: f64 = cross.iter().zip(vj).map(|(u, v)| u * v).sum();
            let z = self.bend[j] * phi[j] + uv;
            let blocks = self.blocks[j * mm * mm..(j + 1) * mm * mm].chunks_exact(mm);
            let columns = out[at.clone()].iter_mut().zip(blocks).zip(&self.inputs[at]);
            for (m, ((o, block), b)) in columns.enumerate() {
                let dv: f64 = block.iter().zip(vj).map(|(d, v)| d * v).sum();
                *o = dv + z * half[m] + phi[j] * cross[m] + b.dot(&lambda);
            }
            lambda = self.weighted(j, &states[j])
                + Vector3::new(lambda.x, lambda.y, -dy * lambda.x + dx * lambda.y + lambda.z + z);
        }
        out
    }

    /// `W_i x`.
    fn weighted(&self, i: usize, x: &Vector3<f64>) -> Vector3<f64> {
        self.weights[i].map_or_else(Vector3::zeros, |w| w * x)
    }

    /// The pivot `Q_vv` of element `j` given the cost-to-go `p` of the next node:
    /// `(ℓ + ν)I + D + b h hᵀ + h uᵀ + u hᵀ + Bᵀ P B` on the element's free muscles
    /// `muscles`, lower triangle into `pivot` (row-major, stride M), with `P B`'s columns
    /// into `pb`.
    fn pivot(
        &self,
        j: usize,
        muscles: &[usize],
        p: &Matrix3<f64>,
        nu: f64,
        pivot: &mut [f64],
        pb: &mut [Vector3<f64>],
    ) {
        let mm = self.muscles;
        let bend = self.bend[j];
        for (c, &mc) in muscles.iter().enumerate() {
            let (bc, hc, uc) =
                (self.inputs[j * mm + mc], self.half[j * mm + mc], self.cross[j * mm + mc]);
            pb[c] = p * bc;
            for (d, &md) in muscles[..=c].iter().enumerate() {
                let (hd, ud) = (self.half[j * mm + md], self.cross[j * mm + md]);
                pivot[c * mm + d] = self.blocks[(j * mm + mc) * mm + md]
                    + hc * (bend * hd + ud)
                    + uc * hd
                    + self.inputs[j * mm + md].dot(&pb[c])
                    + if c == d { nu } else { 0.0 };
            }
        }
    }
}

/// `Aᵀ v` for the element with chord `(dx, dy)`.
fn a_transpose(v: &Vector3<f64>, (dx, dy): (f64, f64)) -> Vector3<f64> {
    Vector3::new(v.x, v.y, -dy * v.x + dx * v.y + v.z)
}

/// The damped free block `H_FF + νI` is not positive definite.
#[derive(Clone, Copy, Debug)]
pub(super) struct Indefinite {
    /// `pᵀ(H_FF + νI)p / pᵀp` (≤ 0) of the direction `p` the sweep found (NaN when the
    /// arithmetic broke down).
    pub(super) curvature: f64,
}

/// The Riccati factorisation of `H_FF + νI` on a free set.
pub(super) struct Factor<'c> {
    chain: &'c Chain,
    /// The free variables, ascending (element-major indices).
    pub(super) free: Vec<usize>,
    /// Per element, the first index into `free` of its free muscles and their count.
    spans: Vec<(usize, usize)>,
    /// Per element, the Cholesky factor of its pivot `Q_vv` (lower, row-major `M × M`).
    pivots: Vec<f64>,
    /// Per element, the feedback gain `K_j = −Q_vv⁻¹ Q_xvᵀ`, one row per free muscle.
    gains: Vec<Vector3<f64>>,
}

impl<'c> Factor<'c> {
    /// Factorises `H_FF + νI` for the free set `free` (ascending), or finds it indefinite.
    pub(super) fn new(chain: &'c Chain, free: &[usize], nu: f64) -> Result<Self, Indefinite> {
        let (mm, ne) = (chain.muscles, chain.elements);
        let mut spans = vec![(0, 0); ne];
        for (f, &i) in free.iter().enumerate() {
            let span = &mut spans[i / mm];
            if span.1 == 0 {
                span.0 = f;
            }
            span.1 += 1;
        }
        let mut pivots = vec![0.0; ne * mm * mm];
        let mut gains = vec![Vector3::zeros(); ne * mm];
        let mut pb = vec![Vector3::zeros(); mm];
        let mut muscles = Vec::with_capacity(mm);
        let mut p = chain.weights[ne].unwrap_or_else(Matrix3::zeros);
        for j in (0..ne).rev() {
            let (dx, dy) = chain.chords[j];
            // Q_xx = W_j + b e3 e3ᵀ + Aᵀ P A, with A = I + c e3ᵀ, c = (−Δy, Δx, 0).
            let pc = p.column(0) * -dy + p.column(1) * dx;
            let mut qxx = chain.weights[j].map_or(p, |w| p + w);
            for r in 0..3 {
                qxx[(2, r)] += pc[r];
                qxx[(r, 2)] += pc[r];
            }
            qxx[(2, 2)] += -dy * pc.x + dx * pc.y + chain.bend[j];
            let (start, m) = spans[j];
            if m == 0 {
                p = qxx;
                continue;
            }
            muscles.clear();
            muscles.extend(free[start..start + m].iter().map(|&i| i - j * mm));
            let pivot = &mut pivots[j * mm * mm..(j + 1) * mm * mm];
            chain.pivot(j, &muscles, &p, nu, pivot, &mut pb);
            // Q_xv's columns: Aᵀ P b_c + e3 (b h_c + u_c), into `pb`.
            for (c, &mc) in muscles.iter().enumerate() {
                let i = j * mm + mc;
                pb[c] = a_transpose(&pb[c], (dx, dy));
                pb[c].z += chain.bend[j] * chain.half[i] + chain.cross[i];
            }
            if !cholesky(pivot, m, mm) {
                let curvature = negative_curvature(chain, &spans, &gains, free, j, &p, nu);
                return Err(Indefinite { curvature });
            }
            // K_j solves Q_vv K = −Q_xvᵀ (its rows are the free muscles').
            let gain = &mut gains[j * mm..j * mm + m];
            for c in 0..m {
                gain[c] = -pb[c];
            }
            cholesky_solve(pivot, m, mm, gain);
            // P_j = Q_xx + Q_xv K_j, kept symmetric.
            let mut next = qxx;
            for c in 0..m {
                next += pb[c] * gain[c].transpose();
            }
            p = 0.5 * (next + next.transpose());
        }
        Ok(Self { chain, free: free.to_vec(), spans, pivots, gains })
    }

    /// `p_F = −(H_FF + νI)⁻¹ g_F` (indexed like [`Self::free`]) for `g` indexed by variable.
    pub(super) fn solve(&self, g: &[f64]) -> Vec<f64> {
        let chain = self.chain;
        let (mm, ne) = (chain.muscles, chain.elements);
        // Backward: the costate p_j of the cost-to-go's linear part, and the feedforward
        // k_j = −Q_vv⁻¹ q_v with q_v = g_j + Bᵀ p_{j+1}.
        let mut out = vec![0.0; self.free.len()];
        let mut p = Vector3::zeros();
        for j in (0..ne).rev() {
            let (start, m) = self.spans[j];
            let mut next = a_transpose(&p, chain.chords[j]);
            let gain = &self.gains[j * mm..j * mm + m];
            for c in 0..m {
                let i = self.free[start + c];
                let q = g[i] + chain.inputs[i].dot(&p);
                next += gain[c] * q;
                out[start + c] = -q;
            }
            let pivot = &self.pivots[j * mm * mm..(j + 1) * mm * mm];
            cholesky_solve(pivot, m, mm, &mut out[start..start + m]);
            p = next;
        }
        // Forward: v_j = K_j δq_j + k_j, δq_{j+1} = A_j δq_j + B_j v_j from δq_0 = 0.
        let mut x = Vector3::zeros();
        for j in 0..ne {
            let (dx, dy) = chain.chords[j];
            let (start, m) = self.spans[j];
            let gain = &self.gains[j * mm..j * mm + m];
            let mut next = Vector3::new(x.x - dy * x.z, x.y + dx * x.z, x.z);
            for c in 0..m {
                let v = &mut out[start + c];
                *v += gain[c].dot(&x);
                next += chain.inputs[self.free[start + c]] * *v;
            }
            x = next;
        }
        out
    }
}

/// The curvature `pᵀ(H_FF + νI)p / pᵀp` of the direction that takes the lowest eigenvector
/// `z` of the failed pivot at element `j` (`p` the next node's cost-to-go), and then,
/// from element `j + 1` to the tip, the feedback of the stages already eliminated: along
/// it the quadratic form is `zᵀ Q_vv z`, as the tail is optimal given its state.
fn negative_curvature(
    chain: &Chain,
    spans: &[(usize, usize)],
    gains: &[Vector3<f64>],
    free: &[usize],
    j: usize,
    p: &Matrix3<f64>,
    nu: f64,
) -> f64 {
    let (mm, ne) = (chain.muscles, chain.elements);
    let (start, m) = spans[j];
    let muscles: Vec<usize> = free[start..start + m].iter().map(|&i| i - j * mm).collect();
    let mut lower = vec![0.0; mm * mm];
    let mut pb = vec![Vector3::zeros(); m];
    chain.pivot(j, &muscles, p, nu, &mut lower, &mut pb);
    let pivot = DMatrix::from_fn(m, m, |c, d| lower[c.max(d) * mm + c.min(d)]);
    if !pivot.iter().all(|q| q.is_finite()) {
        return f64::NAN;
    }
    let eigen = pivot.symmetric_eigen();
    let (lowest, &value) = eigen
        .eigenvalues
        .iter()
        .enumerate()
        .min_by(|x, y| x.1.total_cmp(y.1))
        .expect("a pivot has at least one row");
    let z = eigen.eigenvectors.column(lowest);
    let mut norm = z.norm_squared();
    let mut x = Vector3::zeros();
    for (c, &mc) in muscles.iter().enumerate() {
        x += chain.inputs[j * mm + mc] * z[c];
    }
    for i in j + 1..ne {
        let (dx, dy) = chain.chords[i];
        let (start, m) = spans[i];
        let mut next = Vector3::new(x.x - dy * x.z, x.y + dx * x.z, x.z);
        for c in 0..m {
            let v = gains[i * mm + c].dot(&x);
            norm += v * v;
            next += chain.inputs[free[start + c]] * v;
        }
        x = next;
    }
    value * z.norm_squared() / norm
}

/// In-place Cholesky `A = L Lᵀ` of the `m × m` matrix in `a` (row-major, stride `stride`,
/// lower triangle read and written); false unless every pivot is positive.
fn cholesky(a: &mut [f64], m: usize, stride: usize) -> bool {
    for c in 0..m {
        for d in 0..=c {
            let mut s = a[c * stride + d];
            for k in 0..d {
                s -= a[c * stride + k] * a[d * stride + k];
            }
            if c == d {
                if !(s > 0.0) {
                    return false;
                }
                a[c * stride + c] = s.sqrt();
            } else {
                a[c * stride + d] = s / a[d * stride + d];
            }
        }
    }
    true
}

/// `y ← (L Lᵀ)⁻¹ y` with the factor of [`cholesky`], for `y` of numbers or of rows.
fn cholesky_solve<T>(l: &[f64], m: usize, stride: usize, y: &mut [T])
where
    T: Copy + std::ops::SubAssign + std::ops::Mul<f64, Output = T> + std::ops::Div<f64, Output = T>,
{
    for c in 0..m {
        let mut s = y[c];
        for k in 0..c {
            s -= y[k] * l[c * stride + k];
        }
        y[c] = s / l[c * stride + c];
    }
    for c in (0..m).rev() {
        let mut s = y[c];
        for k in c + 1..m {
            s -= y[k] * l[k * stride + c];
        }
        y[c] = s / l[c * stride + c];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Grasp, Reach};
    use muscle_energy::Activations;
    use nalgebra::DVector;
    use proptest::prelude::*;

    /// Activations of an `n`-element arm away from the bounds.
    fn interior(n: usize) -> impl Strategy<Value = Vec<f64>> {
        prop::collection::vec(0.05..0.55f64, 3 * n)
    }

    /// The reach of (0.12, 0.1) m on an `n`-element arm, or a grasp (ξ = 1e7 1/m², ε =
    /// 1e-2 m: the optimiser's softest relaxation, whose derivatives central differences
    /// resolve) of a 2 cm disc that node `node` of the arm at `alpha` penetrates by
    /// `depth` (m) from the direction `angle` (rad); `None` if that disc overlaps the base.
    fn problem(
        n: usize,
        alpha: &Activations,
        touch: Option<(usize, f64, f64)>,
    ) -> Option<(Problem, Evaluation, Option<crate::Disc>)> {
        let energy = test_support::energy(n);
        let (problem, disc) = match touch {
            None => (Problem::new(energy, Reach::paper([0.12, 0.1]).unwrap()).unwrap(), None),
            Some((node, angle, depth)) => {
                let eq = statics_solver::solve(&energy, alpha).unwrap();
                let reach = energy.arm().radius_at(energy.arm().node_s(node)) + 0.02 - depth;
                let q = eq.poses[node];
                let center = [q.x + reach * angle.cos(), q.y + reach * angle.sin()];
                let mut grasp = Grasp::paper(center, 0.02).unwrap();
                grasp.obstacle.xi = 1e7;
                grasp.smoothing = 1e-2;
                (Problem::new(energy, grasp).ok()?, Some(*grasp.disc()))
            }
        };
        let eval = problem.evaluate(alpha).ok()?;
        Some((problem, eval, disc))
    }

    /// `H_FF` as a dense matrix, column by column of the chain's `∇²J v`.
    fn dense_free(chain: &Chain, n: usize, free: &[usize]) -> DMatrix<f64> {
        let columns: Vec<Vec<f64>> = free
            .iter()
            .map(|&i| {
                let mut e = vec![0.0; n];
                e[i] = 1.0;
                chain.apply(&e)
            })
            .collect();
        DMatrix::from_fn(free.len(), free.len(), |a, b| columns[b][free[a]])
    }

    fn max_abs(v: impl IntoIterator<Item = f64>) -> f64 {
        v.into_iter().fold(0.0, |m, x| m.max(x.abs()))
    }

    proptest! {
        #![proptest_config(test_support::config(64))]

        /// The chain's `∇²J v` is the central difference of the adjoint gradient along `v`
        /// (fresh evaluations at `α ± h v`), for a reach and for a grasp with a penetrating
        /// node: the pose-space Hessian's concave parts included.
        #[test]
        fn chain_applies_central_differences_of_the_gradient(
            alpha in interior(8),
            v in prop::collection::vec(-1.0..1.0f64, 24),
            node in 4usize..=8, angle in 0.0..std::f64::consts::TAU, depth in 2e-4..2e-3f64,
            grasp in any::<bool>(),
        ) {
            let alpha = Activations::from_element_major(3, alpha).unwrap();
            let touch = grasp.then_some((node, angle, depth));
            let Some((problem, eval, disc)) = problem(8, &alpha, touch) else {
                return Err(TestCaseError::reject("the disc overlaps the base"));
            };
            let h = 1e-5;
            let at = |sign: f64| {
                let a: Vec<f64> = alpha.as_slice().iter().zip(&v).map(|(a, v)| a + sign * h * v).collect();
                problem.evaluate(&Activations::from_element_major(3, a).unwrap()).unwrap()
            };
            let (plus, minus) = (at(1.0), at(-1.0));
            // No node may cross the surface between α − hv and α + hv (the penalty's
            // curvature jumps there).
            let radii = problem.arm().node_radii();
            let inside = |e: &Evaluation| -> Vec<bool> {
                let poses = e.equilibrium.poses.iter().zip(&radii);
                disc.map(|d| poses.map(|(q, &r)| d.surface_gap(q, r) < 0.0).collect()).unwrap_or_default()
            };
            prop_assume!(inside(&plus) == inside(&eval) && inside(&minus) == inside(&eval));
            prop_assert!(!grasp || inside(&eval).contains(&true), "no node penetrates");
            let fd: Vec<f64> = plus.gradient.iter().zip(&minus.gradient).map(|(p, m)| (p - m) / (2.0 * h)).collect();
            let ours = Chain::new(&problem, &eval).apply(&v);
            let scale = max_abs(fd.iter().copied());
            let error = max_abs(ours.iter().zip(&fd).map(|(a, b)| a - b));
            println!("observed: {} relative error {:.1e}", if grasp { "grasp" } else { "reach" }, error / scale);
            prop_assert!(error <= 1e-6 * scale, "error {error:e}, scale {scale:e}");
        }

        /// On a random free set and damping, the factorisation exists exactly when the
        /// dense `H_FF + νI` is positive definite; then `(H_FF + νI) p = −g_F` for its
        /// solve; else the curvature it reports is ≤ 0 and at least the lowest eigenvalue.
        #[test]
        fn riccati_factor_inverts_the_free_block_or_finds_its_negative_curvature(
            alpha in interior(20),
            g in prop::collection::vec(-1.0..1.0f64, 60),
            keep in prop::collection::vec(0.0..1.0f64, 60),
            node in 10usize..=20, angle in 0.0..std::f64::consts::TAU,
            shift in 0.05..1.0f64,
            definite in any::<bool>(),
            grasp in any::<bool>(),
        ) {
            let alpha = Activations::from_element_major(3, alpha).unwrap();
            let touch = grasp.then_some((node, angle, 1e-4));
            let Some((problem, eval, _)) = problem(20, &alpha, touch) else {
                return Err(TestCaseError::reject("the disc overlaps the base"));
            };
            let chain = Chain::new(&problem, &eval);
            let free: Vec<usize> = (0..60).filter(|&i| keep[i] < 0.8).collect();
            let h = dense_free(&chain, 60, &free);
            let lowest = h.clone().symmetric_eigen().eigenvalues.min();
            // A damping that puts the lowest eigenvalue of H_FF + νI at ±(0.5 % to 10 %)
            // of the block's norm.
            let spread = h.norm();
            let nu = -lowest + if definite { 0.1 } else { -0.1 } * shift * spread;
            let n = free.len();
            match Factor::new(&chain, &free, nu) {
                Ok(factor) => {
                    prop_assert!(lowest + nu > 0.0, "factored an indefinite block: λ_min + ν = {:e}", lowest + nu);
                    let p = DVector::from_vec(factor.solve(&g));
                    let shifted = &h + DMatrix::identity(n, n) * nu;
                    let residual = &shifted * &p + DVector::from_fn(n, |a, _| g[free[a]]);
                    let scale = shifted.norm() * p.norm() + max_abs(g.iter().copied());
                    // Observed ≤ 1e-16 of the scale.
                    prop_assert!(residual.norm() <= 1e-15 * scale, "residual {:e}, scale {scale:e}", residual.norm());
                }
                Err(Indefinite { curvature }) => {
                    prop_assert!(lowest + nu <= 0.0, "refused a definite block: λ_min + ν = {:e}", lowest + nu);
                    let slack = 1e-12 * spread;
                    prop_assert!(curvature <= slack && curvature >= lowest + nu - slack,
                        "curvature {curvature:e}, λ_min + ν {:e}", lowest + nu);
                }
            }
        }
    }
}

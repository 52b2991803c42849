//! Nodal forces and couples `−∂V_h/∂q`, `V_h = Σ_j ℓ W(w_j; u_j)` (docs/model.md, Discretisation).
//!
//! Element `j` joins nodes `j` and `j + 1`, with `θ̄ = (θ_j + θ_{j+1})/2`,
//! `(ν1, ν2) = R(θ̄)ᵀ (r_{j+1} − r_j)/ℓ`, `κ = (θ_{j+1} − θ_j)/ℓ` and `P = (n1, n2, m)`
//! from muscle-energy. Differentiating `ℓ W(w_j)`:
//!
//! - `∂/∂r_{j+1} = −∂/∂r_j = R(θ̄)(n1, n2) =: F_j` (the internal force in the lab frame),
//! - `∂/∂θ_{j+1} = τ_j + m_j`, `∂/∂θ_j = τ_j − m_j`, with `τ_j = ℓ/2 (n1 ν2 − n2 ν1)`
//!   (since `∂ν1/∂θ̄ = ν2`, `∂ν2/∂θ̄ = −ν1`),
//!
//! so node `i` feels the force `F_i − F_{i−1}` and the couple
//! `(m_i − τ_i) − (m_{i−1} + τ_{i−1})`, with the terms of the non-existent element `N`
//! zero.

use crate::contact::Contact;
use crate::fma::mul_add;
use crate::trig::sin_cos;
use muscle_energy::{StoredEnergy, StrainColumns, StressBatch, StressColumns};
use rod_kinematics::Strain;

/// The element loop's inputs, outputs and scratch columns.
#[derive(Clone, Debug)]
pub(crate) struct Forces {
    pub(crate) batch: StressBatch,
    length: f64,
    inv_length: f64,
    pub(crate) strains: StrainColumns,
    pub(crate) stress: StressColumns,
    pub(crate) sin: Vec<f64>,
    pub(crate) cos: Vec<f64>,
    /// `F_j` along `x` and `y` (N), entry `N` zero.
    pub(crate) fx: Vec<f64>,
    pub(crate) fy: Vec<f64>,
    /// `m_j − τ_j` (N), entry `N` zero.
    pub(crate) couple_tail: Vec<f64>,
    /// `m_j + τ_j` (N·m).
    pub(crate) couple_head: Vec<f64>,
    /// The obstacle, if any, and its nodal forces.
    pub(crate) contact: Option<Contact>,
    /// `V_c` at the last evaluation, J.
    pub(crate) contact_energy: f64,
}

impl Forces {
    pub(crate) fn new(batch: StressBatch, element_length: f64) -> Self {
        let n = batch.elements();
        Self {
            batch,
            length: element_length,
            inv_length: 1.0 / element_length,
            strains: StrainColumns::rest(n),
            stress: StressColumns::zeros(n),
            sin: vec![0.0; n],
            cos: vec![1.0; n],
            fx: vec![0.0; n + 1],
            fy: vec![0.0; n + 1],
            couple_tail: vec![0.0; n + 1],
            couple_head: vec![0.0; n],
            contact: None,
            contact_energy: 0.0,
        }
    }

    /// Strains of the nodal columns `ux` (`x_i − iℓ`), `y`, `theta` (N + 1 each).
    pub(crate) fn strains_of(&mut self, ux: &[f64], y: &[f64], theta: &[f64]) {
        self.strains::<false>([ux, y, theta], [ux, y, theta], 0.0);
    }

    /// The strains at the nodal positions `q + half · v`, `q = [ux, y, theta]` and
    /// `v = [vx, vy, omega]` (N + 1 each), drifted inside the element loop, without
    /// writing them anywhere (`DRIFT`); else at `q` (`v` and `half` unused).
    #[inline(always)]
    fn strains<const DRIFT: bool>(&mut self, q: [&[f64]; 3], v: [&[f64]; 3], half: f64) {
        let n = self.sin.len();
        let inv_l = self.inv_length;
        let (ux0, ux1) = (&q[0][..n], &q[0][1..=n]);
        let (y0, y1) = (&q[1][..n], &q[1][1..=n]);
        let (t0, t1) = (&q[2][..n], &q[2][1..=n]);
        let (vx0, vx1) = (&v[0][..n], &v[0][1..=n]);
        let (vy0, vy1) = (&v[1][..n], &v[1][1..=n]);
        let (w0, w1) = (&v[2][..n], &v[2][1..=n]);
        let at = |q: f64, v: f64| if DRIFT { mul_add(half, v, q) } else { q };
        let (nu1, nu2, kappa) =
            (&mut self.strains.nu1[..n], &mut self.strains.nu2[..n], &mut self.strains.kappa[..n]);
        let (sin, cos) = (&mut self.sin[..n], &mut self.cos[..n]);
        for j in 0..n {
            let (x0, x1) = (at(ux0[j], vx0[j]), at(ux1[j], vx1[j]));
            let (y0, y1) = (at(y0[j], vy0[j]), at(y1[j], vy1[j]));
            let (t0, t1) = (at(t0[j], w0[j]), at(t1[j], w1[j]));
            let (s, c) = sin_cos(0.5 * (t0 + t1));
            let ex = mul_add(x1 - x0, inv_l, 1.0);
            let ey = (y1 - y0) * inv_l;
            nu1[j] = mul_add(c, ex, s * ey);
            nu2[j] = mul_add(c, ey, -(s * ex));
            kappa[j] = (t1 - t0) * inv_l;
            sin[j] = s;
            cos[j] = c;
        }
    }

    /// Evaluates every element's strain, stress and nodal resultants at the given nodal
    /// columns; read the nodal forces with [`Forces::node`].
    pub(crate) fn evaluate(&mut self, ux: &[f64], y: &[f64], theta: &[f64]) {
        self.strains::<false>([ux, y, theta], [ux, y, theta], 0.0);
        self.stresses_and_resultants();
        if let Some(c) = &mut self.contact {
            let l = self.length;
            self.contact_energy = c.evaluate(|i| i as f64 * l + ux[i], y);
        }
    }

    /// [`Forces::evaluate`] at the positions `q + half · v` of the nodal columns
    /// `q = [ux, y, theta]` and velocities `v = [vx, vy, omega]`, which are not stored;
    /// the obstacle (which needs them) is not evaluated.
    pub(crate) fn evaluate_drifted(&mut self, q: [&[f64]; 3], v: [&[f64]; 3], half: f64) {
        self.strains::<true>(q, v, half);
        self.stresses_and_resultants();
    }

    fn stresses_and_resultants(&mut self) {
        let n = self.sin.len();
        // The columns are built here with the batch's length, so this cannot fail.
        let _ = self.batch.stress_into(&self.strains, &mut self.stress);
        let half_l = 0.5 * self.length;
        let (n1, n2, m) = (&self.stress.n1[..n], &self.stress.n2[..n], &self.stress.m[..n]);
        let (nu1, nu2) = (&self.strains.nu1[..n], &self.strains.nu2[..n]);
        let (sin, cos) = (&self.sin[..n], &self.cos[..n]);
        let (fx, fy) = (&mut self.fx[..n], &mut self.fy[..n]);
        let (tail, head) = (&mut self.couple_tail[..n], &mut self.couple_head[..n]);
        for j in 0..n {
            fx[j] = mul_add(cos[j], n1[j], -(sin[j] * n2[j]));
            fy[j] = mul_add(sin[j], n1[j], cos[j] * n2[j]);
            let tau = half_l * mul_add(n1[j], nu2[j], -(n2[j] * nu1[j]));
            tail[j] = m[j] - tau;
            head[j] = m[j] + tau;
        }
    }

    /// The force (N, N) and couple (N·m) on node `i ≥ 1` after [`Forces::evaluate`].
    #[inline]
    pub(crate) fn node(&self, i: usize) -> [f64; 3] {
        let (cx, cy) = self.contact.as_ref().map_or((0.0, 0.0), |c| (c.fx[i], c.fy[i]));
        [
            self.fx[i] - self.fx[i - 1] + cx,
            self.fy[i] - self.fy[i - 1] + cy,
            self.couple_tail[i] - self.couple_head[i - 1],
        ]
    }

    /// `V_c` (J) at the nodal columns `ux`, `y` (0 without an obstacle).
    pub(crate) fn contact_energy_at(&mut self, ux: &[f64], y: &[f64]) -> f64 {
        let l = self.length;
        self.contact.as_mut().map_or(0.0, |c| c.evaluate(|i| i as f64 * l + ux[i], y))
    }

    /// `V_h` (J) and its elastic part `V^e_h` (J) at the strains of the last
    /// [`Forces::strains_of`] or [`Forces::evaluate`], with element-major activations
    /// `activations`.
    pub(crate) fn potential(&self, energy: &StoredEnergy, activations: &[f64]) -> (f64, f64) {
        let muscles = energy.muscle_count();
        let mut total = 0.0;
        let mut elastic = 0.0;
        for j in 0..self.sin.len() {
            let w = Strain::new(self.strains.nu1[j], self.strains.nu2[j], self.strains.kappa[j]);
            let el = energy.element(j);
            total += self.length * el.energy(&w, &activations[j * muscles..(j + 1) * muscles]);
            elastic += self.length * el.elastic.energy(w.nu1, w.nu2, w.kappa);
        }
        (total, elastic)
    }

    /// The first element whose strain or stress is not finite, and which.
    pub(crate) fn first_non_finite(&self) -> Option<(usize, &'static str)> {
        let finite = |c: [&Vec<f64>; 3], j: usize| c.iter().all(|v| v[j].is_finite());
        (0..self.sin.len()).find_map(|j| {
            if !finite([&self.strains.nu1, &self.strains.nu2, &self.strains.kappa], j) {
                Some((j, "strain"))
            } else if !finite([&self.stress.n1, &self.stress.n2, &self.stress.m], j) {
                Some((j, "stress"))
            } else {
                None
            }
        })
    }
}

//! The LDLᵀ factorisation of symmetric 3×3 matrices (element stiffnesses `Q`), `L` at a
//! time, one matrix per lane; `L = 1` is the one-matrix case. One implementation serves
//! the one-element solver, the lockstep solver and the sensitivities, so all of them do
//! the same operations and agree bit for bit.

use muscle_energy::StiffnessLanes;
use nalgebra::{Matrix3, Vector3};

/// `L` factorisations `Q = L D Lᵀ`, lane-major, with the inverse pivots `1/D` (three
/// divisions per matrix, in the factorisation; the solves only multiply).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Ldlt<const L: usize> {
    inverse_d: [[f64; L]; 3],
    l10: [f64; L],
    l20: [f64; L],
    l21: [f64; L],
}

impl<const L: usize> Ldlt<L> {
    /// Factors the matrices whose upper triangles are `q` (`[q00, q01, q02, q11, q12,
    /// q22]`), and says which are positive definite; the factors of the others are
    /// meaningless (possibly NaN).
    #[inline(always)]
    pub(crate) fn factor(q: &StiffnessLanes<L>) -> (Self, [bool; L]) {
        let mut f = Self { inverse_d: [[0.0; L]; 3], l10: [0.0; L], l20: [0.0; L], l21: [0.0; L] };
        let mut positive_definite = [false; L];
        for l in 0..L {
            let d0 = q[0][l];
            let r0 = 1.0 / d0;
            let (l10, l20) = (q[1][l] * r0, q[2][l] * r0);
            let d1 = q[3][l] - l10 * l10 * d0;
            let r1 = 1.0 / d1;
            let l21 = (q[4][l] - l20 * l10 * d0) * r1;
            let d2 = q[5][l] - l20 * l20 * d0 - l21 * l21 * d1;
            (f.inverse_d[0][l], f.inverse_d[1][l], f.inverse_d[2][l]) = (r0, r1, 1.0 / d2);
            (f.l10[l], f.l20[l], f.l21[l]) = (l10, l20, l21);
            positive_definite[l] = (d0 > 0.0) & (d1 > 0.0) & (d2 > 0.0);
        }
        (f, positive_definite)
    }

    /// `Q⁻¹ b` in every lane.
    #[inline(always)]
    pub(crate) fn solve(&self, b: &[[f64; L]; 3]) -> [[f64; L]; 3] {
        let mut x = [[0.0; L]; 3];
        for l in 0..L {
            let [r0, r1, r2] = [self.inverse_d[0][l], self.inverse_d[1][l], self.inverse_d[2][l]];
            let (l10, l20, l21) = (self.l10[l], self.l20[l], self.l21[l]);
            let y1 = b[1][l] - l10 * b[0][l];
            let y2 = b[2][l] - l20 * b[0][l] - l21 * y1;
            let x2 = y2 * r2;
            let x1 = y1 * r1 - l21 * x2;
            x[0][l] = b[0][l] * r0 - l10 * x1 - l20 * x2;
            x[1][l] = x1;
            x[2][l] = x2;
        }
        x
    }
}

impl Ldlt<1> {
    /// The factorisation of the symmetric `q` (its upper triangle is read), or `None` if
    /// `q` is not positive definite.
    #[inline]
    pub(crate) fn of(q: &Matrix3<f64>) -> Option<Self> {
        let upper = [q[(0, 0)], q[(0, 1)], q[(0, 2)], q[(1, 1)], q[(1, 2)], q[(2, 2)]].map(|v| [v]);
        let (f, [positive_definite]) = Self::factor(&upper);
        positive_definite.then_some(f)
    }

    /// `q⁻¹ b`.
    #[inline]
    pub(crate) fn solve_vector(&self, b: &Vector3<f64>) -> Vector3<f64> {
        let [[x0], [x1], [x2]] = self.solve(&[[b.x], [b.y], [b.z]]);
        Vector3::new(x0, x1, x2)
    }
}

/// `Q⁻¹ b` for a symmetric 3×3 `Q`, or `None` if `Q` is not positive definite.
#[inline]
pub(crate) fn solve_positive_definite(q: &Matrix3<f64>, b: &Vector3<f64>) -> Option<Vector3<f64>> {
    Ldlt::of(q).map(|f| f.solve_vector(b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ldlt_solve_inverts_positive_definite_matrices_and_refuses_indefinite_ones() {
        let q = Matrix3::new(4.0, 1.0, 0.5, 1.0, 3.0, -0.2, 0.5, -0.2, 2.0);
        let b = Vector3::new(1.0, -2.0, 0.3);
        let x = solve_positive_definite(&q, &b).unwrap();
        assert!((q * x - b).norm() < 1e-14);
        let indefinite = Matrix3::new(1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        assert!(solve_positive_definite(&indefinite, &b).is_none());
        let nan = Matrix3::new(f64::NAN, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        assert!(solve_positive_definite(&nan, &b).is_none());
    }

    #[test]
    fn every_lane_is_the_one_matrix_factorisation_bit_for_bit() {
        let qs = [
            Matrix3::new(4.0, 1.0, 0.5, 1.0, 3.0, -0.2, 0.5, -0.2, 2.0),
            Matrix3::new(2.5e4, 3.0, -7.0, 3.0, 8.0e3, 0.1, -7.0, 0.1, 0.3),
            Matrix3::new(1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        ];
        let b = [Vector3::new(1.0, -2.0, 0.3), Vector3::new(-4.0, 0.5, 1e-3), Vector3::zeros()];
        let mut q = [[0.0; 3]; 6];
        let mut rhs = [[0.0; 3]; 3];
        for (l, m) in qs.iter().enumerate() {
            let upper = [m[(0, 0)], m[(0, 1)], m[(0, 2)], m[(1, 1)], m[(1, 2)], m[(2, 2)]];
            (0..6).for_each(|k| q[k][l] = upper[k]);
            (0..3).for_each(|k| rhs[k][l] = b[l][k]);
        }
        let (f, positive_definite) = Ldlt::<3>::factor(&q);
        let x = f.solve(&rhs);
        assert_eq!(positive_definite, [true, true, false]);
        for l in 0..2 {
            let one = solve_positive_definite(&qs[l], &b[l]).unwrap();
            assert_eq!(
                [x[0][l], x[1][l], x[2][l]].map(f64::to_bits),
                one.data.0[0].map(f64::to_bits)
            );
        }
    }
}

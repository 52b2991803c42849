//! Muscle activations `u^m_j ∈ [0, 1]`, one per muscle per element.

/// Activations of `muscles` muscles in each of `elements` elements, stored element by
/// element (`values[j * muscles + m]`), every value in `[0, 1]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Activations {
    muscles: usize,
    values: Vec<f64>,
}

/// An activation outside `[0, 1]`, or profiles of the wrong shape.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ActivationError {
    /// A value is NaN, infinite or outside `[0, 1]`.
    #[error(
        "activation of muscle {muscle} in element {element} is {value}; allowed: a number in [0, 1]"
    )]
    OutOfRange {
        /// Muscle index.
        muscle: usize,
        /// Element index.
        element: usize,
        /// The value given.
        value: f64,
    },
    /// Profiles of unequal length, or no muscles.
    #[error("activation profiles: {0}")]
    Shape(String),
}

impl Activations {
    /// All muscles at rest.
    pub fn zeros(muscles: usize, elements: usize) -> Self {
        Self { muscles, values: vec![0.0; muscles * elements] }
    }

    /// The same activations `per_muscle` in every element.
    pub fn uniform(per_muscle: &[f64], elements: usize) -> Result<Self, ActivationError> {
        let profiles: Vec<Vec<f64>> = per_muscle.iter().map(|&a| vec![a; elements]).collect();
        Self::from_profiles(&profiles)
    }

    /// From one profile per muscle (each of length N, base first).
    pub fn from_profiles<P: AsRef<[f64]>>(profiles: &[P]) -> Result<Self, ActivationError> {
        let muscles = profiles.len();
        if muscles == 0 {
            return Err(ActivationError::Shape("no muscles".into()));
        }
        let n = profiles[0].as_ref().len();
        if profiles.iter().any(|p| p.as_ref().len() != n) {
            return Err(ActivationError::Shape("profiles of unequal length".into()));
        }
        let mut a = Self::zeros(muscles, n);
        for (m, p) in profiles.iter().enumerate() {
            for (j, &v) in p.as_ref().iter().enumerate() {
                a.set(m, j, v)?;
            }
        }
        Ok(a)
    }

    /// From the flat element-major vector `values` (length `muscles · N`).
    pub fn from_element_major(muscles: usize, values: Vec<f64>) -> Result<Self, ActivationError> {
        if muscles == 0 || values.len() % muscles != 0 {
            return Err(ActivationError::Shape(format!(
                "{} values are not a whole number of elements of {muscles} muscles",
                values.len()
            )));
        }
        let a = Self { muscles, values };
        a.check()?;
        Ok(a)
    }

    fn check(&self) -> Result<(), ActivationError> {
        for (i, &value) in self.values.iter().enumerate() {
            if !(0.0..=1.0).contains(&value) {
                return Err(ActivationError::OutOfRange {
                    muscle: i % self.muscles,
                    element: i / self.muscles,
                    value,
                });
            }
        }
        Ok(())
    }

    /// Number of muscles.
    pub fn muscles(&self) -> usize {
        self.muscles
    }

    /// Number of elements.
    pub fn elements(&self) -> usize {
        self.values.len() / self.muscles
    }

    /// The activations of every muscle in element `j`.
    #[inline]
    pub fn element(&self, j: usize) -> &[f64] {
        &self.values[j * self.muscles..(j + 1) * self.muscles]
    }

    /// Activation of muscle `m` in element `j`.
    #[inline]
    pub fn get(&self, m: usize, j: usize) -> f64 {
        self.values[j * self.muscles + m]
    }

    /// Sets muscle `m` in element `j` to `value` (must lie in `[0, 1]`).
    pub fn set(&mut self, m: usize, j: usize, value: f64) -> Result<(), ActivationError> {
        if !(0.0..=1.0).contains(&value) {
            return Err(ActivationError::OutOfRange { muscle: m, element: j, value });
        }
        self.values[j * self.muscles + m] = value;
        Ok(())
    }

    /// Muscle `m`'s profile along the arm, base first.
    pub fn profile(&self, m: usize) -> Vec<f64> {
        (0..self.elements()).map(|j| self.get(m, j)).collect()
    }

    /// All values, element-major.
    pub fn as_slice(&self) -> &[f64] {
        &self.values
    }

    /// These activations on a mesh of `elements` elements of the same arm, interpolated
    /// linearly along the arm between this mesh's element midpoints and constant beyond the
    /// first and last of them: element `j` takes the value at its midpoint
    /// `s_j = (j + ½) L / elements`. Second-order accurate for a smooth profile (the
    /// element-midpoint values of a smooth optimum are), where taking the value of the
    /// element over `s_j` is first-order. Each value lies between two values of this mesh,
    /// so within `[0, 1]`. Activations on no element prolong to zeros.
    pub fn prolonged(&self, elements: usize) -> Self {
        let (m, from) = (self.muscles, self.elements());
        if from == 0 {
            return Self::zeros(m, elements);
        }
        let mut values = Vec::with_capacity(m * elements);
        for j in 0..elements {
            // `s_j` in units of this mesh's elements, from its first midpoint.
            let t = (j as f64 + 0.5) * from as f64 / elements as f64 - 0.5;
            if t <= 0.0 {
                values.extend_from_slice(self.element(0));
            } else if t >= (from - 1) as f64 {
                values.extend_from_slice(self.element(from - 1));
            } else {
                let c = t.floor() as usize;
                let w = t - c as f64;
                let (a, b) = (self.element(c), self.element(c + 1));
                // The clamp only keeps round-off from stepping past the two ends.
                values.extend(
                    a.iter().zip(b).map(|(&a, &b)| (a + w * (b - a)).clamp(a.min(b), a.max(b))),
                );
            }
        }
        Self { muscles: m, values }
    }

    /// The activations a fraction `f ∈ [0, 1]` of the way from these to `to` (same shape),
    /// `α + f (α_to − α)` value by value: a point of a linear ramp.
    pub fn toward(&self, to: &Activations, f: f64) -> Self {
        assert_eq!(
            (self.muscles, self.values.len()),
            (to.muscles, to.values.len()),
            "activations of one shape"
        );
        assert!((0.0..=1.0).contains(&f), "a fraction in [0, 1], got {f}");
        let values = self.values.iter().zip(&to.values).map(|(a, b)| a + f * (b - a)).collect();
        Self { muscles: self.muscles, values }
    }

    /// A copy with muscles `a` and `b` swapped (e.g. LM_t ↔ LM_b for mirror images).
    pub fn swapped(&self, a: usize, b: usize) -> Self {
        let mut out = self.clone();
        for j in 0..self.elements() {
            out.values.swap(j * self.muscles + a, j * self.muscles + b);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The identity on the same mesh; a profile linear along the arm is reproduced exactly
    /// wherever the fine midpoint lies between two coarse midpoints (20 → 100 elements) and
    /// is constant beyond them; on meshes that do not nest (3 → 6) the values at the fine
    /// midpoints are those of the broken line through the coarse midpoints.
    #[test]
    fn prolonged_activations_interpolate_linearly_between_element_midpoints() {
        let coarse = Activations::from_profiles(&[
            (0..20).map(|c| c as f64 / 20.0).collect::<Vec<_>>(),
            (0..20).map(|c| 1.0 - c as f64 / 40.0).collect(),
        ])
        .unwrap();
        assert_eq!(coarse.prolonged(20), coarse);
        let fine = coarse.prolonged(100);
        assert_eq!(fine.elements(), 100);
        for j in 0..100 {
            // Midpoint of fine element j in coarse-midpoint units, within the coarse range.
            let t = ((j as f64 + 0.5) / 5.0 - 0.5).clamp(0.0, 19.0);
            let expected = [t / 20.0, 1.0 - t / 40.0];
            for (m, e) in expected.iter().enumerate() {
                assert!((fine.get(m, j) - e).abs() < 1e-15, "element {j}, muscle {m}");
            }
        }
        let three = Activations::from_profiles(&[vec![0.1, 0.2, 0.4]]).unwrap();
        let six = three.prolonged(6).profile(0);
        for (v, e) in six.iter().zip([0.1, 0.125, 0.175, 0.25, 0.35, 0.4]) {
            assert!((v - e).abs() < 1e-15, "{six:?}");
        }
        assert_eq!(Activations::zeros(3, 0).prolonged(2), Activations::zeros(3, 2));
    }

    #[test]
    fn toward_is_the_linear_ramp_between_its_ends() {
        let a = Activations::from_profiles(&[vec![0.0, 1.0], vec![0.5, 0.2]]).unwrap();
        let b = Activations::from_profiles(&[vec![1.0, 0.0], vec![0.5, 0.6]]).unwrap();
        assert_eq!(a.toward(&b, 0.0), a);
        assert_eq!(a.toward(&b, 1.0), b);
        assert_eq!(a.toward(&b, 0.25).profile(0), vec![0.25, 0.75]);
        assert!((a.toward(&b, 0.25).get(1, 1) - 0.3).abs() < 1e-15);
    }

    #[test]
    fn out_of_range_and_nan_are_refused_with_their_place() {
        let err = Activations::from_profiles(&[vec![0.0, 1.2], vec![0.0, 0.0]]).unwrap_err();
        assert_eq!(err, ActivationError::OutOfRange { muscle: 0, element: 1, value: 1.2 });
        assert!(Activations::uniform(&[f64::NAN], 3).is_err());
        assert!(Activations::from_profiles(&[vec![0.0], vec![0.0, 0.0]]).is_err());
        assert!(Activations::from_element_major(3, vec![0.5; 7]).is_err());
    }

    #[test]
    fn layout_is_element_major() {
        let a = Activations::from_profiles(&[vec![0.1, 0.2], vec![0.3, 0.4]]).unwrap();
        assert_eq!(a.element(1), &[0.2, 0.4]);
        assert_eq!(a.profile(1), vec![0.3, 0.4]);
        assert_eq!(a.swapped(0, 1).profile(0), vec![0.3, 0.4]);
    }
}

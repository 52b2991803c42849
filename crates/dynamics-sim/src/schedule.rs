//! Activations over time: constant pieces, optionally joined by linear ramps.

use crate::error::SimError;
use muscle_energy::Activations;

/// One constant piece of a [`Schedule`].
#[derive(Clone, Debug, PartialEq)]
pub struct Piece {
    /// When the change to these activations begins, s.
    pub start: f64,
    /// Duration of the linear ramp from the previous piece's activations, s (0: a jump).
    pub ramp: f64,
    /// The activations held from `start + ramp` until the next piece starts.
    pub activations: Activations,
}

/// Where a time falls in a schedule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Segment {
    /// Piece `k`'s activations are held.
    Hold(usize),
    /// Ramping from piece `to − 1` to piece `to`, `fraction ∈ [0, 1)` of the way.
    Ramp {
        /// Index of the piece being ramped to.
        to: usize,
        /// How far along the ramp, in `[0, 1)`.
        fraction: f64,
    },
}

/// Activations `u(s, t)` piecewise constant in time, with optional linear ramps: the
/// energy-shaping control of Proposition 2 applied one target after another.
#[derive(Clone, Debug, PartialEq)]
pub struct Schedule {
    pieces: Vec<Piece>,
}

impl Schedule {
    /// `activations` held from `t = 0` on.
    pub fn constant(activations: Activations) -> Self {
        Self { pieces: vec![Piece { start: 0.0, ramp: 0.0, activations }] }
    }

    /// Switches to `activations` at time `at` (s), ramping linearly over `ramp` seconds
    /// (0 for a jump). `at` must not precede the end of the previous ramp.
    pub fn switch_to(
        &mut self,
        at: f64,
        activations: Activations,
        ramp: f64,
    ) -> Result<&mut Self, SimError> {
        let last = self.pieces.last().expect("a schedule has at least one piece");
        if activations.muscles() != last.activations.muscles()
            || activations.elements() != last.activations.elements()
        {
            return Err(SimError::Shape {
                what: "scheduled activations (muscles × elements)",
                expected: last.activations.as_slice().len(),
                got: activations.as_slice().len(),
            });
        }
        if !(ramp.is_finite() && ramp >= 0.0) {
            return Err(SimError::Parameter {
                field: "schedule.ramp",
                value: ramp.to_string(),
                allowed: "a finite duration ≥ 0 s",
            });
        }
        if !(at.is_finite() && at >= last.start + last.ramp) {
            return Err(SimError::Parameter {
                field: "schedule.switch_time",
                value: at.to_string(),
                allowed: "a finite time no earlier than the end of the previous ramp",
            });
        }
        self.pieces.push(Piece { start: at, ramp, activations });
        Ok(self)
    }

    /// A schedule of `pieces` `(start time s, ramp duration s, activations)`, the first
    /// starting at 0 with no ramp.
    pub fn from_pieces(pieces: Vec<(f64, f64, Activations)>) -> Result<Self, SimError> {
        let mut it = pieces.into_iter();
        let Some((start, ramp, first)) = it.next() else {
            return Err(SimError::Parameter {
                field: "schedule",
                value: "no pieces".into(),
                allowed: "at least one piece",
            });
        };
        if start != 0.0 || ramp != 0.0 {
            return Err(SimError::Parameter {
                field: "schedule.first_piece",
                value: format!("start {start} s, ramp {ramp} s"),
                allowed: "the first piece starts at 0 s without a ramp",
            });
        }
        let mut s = Self::constant(first);
        for (at, ramp, a) in it {
            s.switch_to(at, a, ramp)?;
        }
        Ok(s)
    }

    /// The pieces, in time order.
    pub fn pieces(&self) -> &[Piece] {
        &self.pieces
    }

    /// The times at which each piece after the first starts, s.
    pub fn switch_times(&self) -> Vec<f64> {
        self.pieces.iter().skip(1).map(|p| p.start).collect()
    }

    /// Number of muscles M.
    pub fn muscles(&self) -> usize {
        self.pieces[0].activations.muscles()
    }

    /// Number of elements N.
    pub fn elements(&self) -> usize {
        self.pieces[0].activations.elements()
    }

    /// Which piece or ramp holds at time `t` (s).
    pub fn segment(&self, t: f64) -> Segment {
        let k = self.pieces.partition_point(|p| p.start <= t).saturating_sub(1);
        let p = &self.pieces[k];
        if k > 0 && t < p.start + p.ramp {
            Segment::Ramp { to: k, fraction: (t - p.start) / p.ramp }
        } else {
            Segment::Hold(k)
        }
    }

    /// The activations at time `t` (s), element-major, into `out`.
    pub fn values_into(&self, t: f64, out: &mut Vec<f64>) {
        out.clear();
        match self.segment(t) {
            Segment::Hold(k) => out.extend_from_slice(self.pieces[k].activations.as_slice()),
            Segment::Ramp { to, fraction } => {
                let a = self.pieces[to - 1].activations.as_slice();
                let b = self.pieces[to].activations.as_slice();
                out.extend(a.iter().zip(b).map(|(&a, &b)| a + fraction * (b - a)));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn uniform(v: f64) -> Activations {
        Activations::uniform(&[v, 0.0, 0.0], 4).unwrap()
    }

    #[test]
    fn pieces_hold_and_ramps_interpolate() {
        let mut s = Schedule::constant(uniform(0.0));
        s.switch_to(1.0, uniform(1.0), 0.5).unwrap().switch_to(2.0, uniform(0.2), 0.0).unwrap();
        assert_eq!(s.segment(0.5), Segment::Hold(0));
        assert_eq!(s.segment(1.25), Segment::Ramp { to: 1, fraction: 0.5 });
        assert_eq!(s.segment(1.75), Segment::Hold(1));
        assert_eq!(s.segment(2.0), Segment::Hold(2));
        let mut v = Vec::new();
        s.values_into(1.25, &mut v);
        assert_eq!(v[0], 0.5);
        s.values_into(3.0, &mut v);
        assert_eq!(v[0], 0.2);
        assert_eq!(s.switch_times(), vec![1.0, 2.0]);
    }

    #[test]
    fn overlapping_or_misshapen_pieces_are_refused() {
        let mut s = Schedule::constant(uniform(0.0));
        s.switch_to(1.0, uniform(1.0), 0.5).unwrap();
        assert!(s.switch_to(1.2, uniform(0.0), 0.0).is_err());
        assert!(s.switch_to(2.0, uniform(0.0), -1.0).is_err());
        assert!(s.switch_to(f64::NAN, uniform(0.0), 0.0).is_err());
        assert!(s.switch_to(2.0, Activations::zeros(3, 5), 0.0).is_err());
        assert!(Schedule::from_pieces(vec![]).is_err());
        assert!(Schedule::from_pieces(vec![(1.0, 0.0, uniform(0.0))]).is_err());
    }
}

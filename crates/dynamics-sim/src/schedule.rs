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

impl Segment {
    /// The piece held, or ramped to.
    pub fn piece(&self) -> usize {
        match *self {
            Segment::Hold(k) | Segment::Ramp { to: k, .. } => k,
        }
    }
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

    /// The step at which piece `k` takes over, `round(start_k / h)` for steps of `h`
    /// seconds (the step a run to `start_k` stops at).
    pub fn start_step(&self, k: usize, h: f64) -> u64 {
        (self.pieces[k].start / h).round() as u64
    }

    /// The first step after piece `k`'s ramp, `round((start_k + ramp_k) / h)`.
    fn ramp_end_step(&self, k: usize, h: f64) -> u64 {
        let p = &self.pieces[k];
        ((p.start + p.ramp) / h).round() as u64
    }

    /// What step `n` of length `h` (s) holds: piece `k` from its
    /// [`start step`](Schedule::start_step) on, after a ramp over the steps before
    /// `round((start_k + ramp_k) / h)`, each of which holds the linear interpolation at its
    /// midpoint time `(n + ½) h`.
    pub fn segment(&self, n: u64, h: f64) -> Segment {
        let k =
            self.pieces.partition_point(|p| (p.start / h).round() as u64 <= n).saturating_sub(1);
        self.segment_of(k, n, h)
    }

    /// [`Schedule::segment`] of step `n` when piece `from` has started by then: a scan
    /// forward from `from` (one step for a simulator that goes on from the last step).
    pub(crate) fn segment_after(&self, from: usize, n: u64, h: f64) -> Segment {
        let mut k = from;
        while k + 1 < self.pieces.len() && self.start_step(k + 1, h) <= n {
            k += 1;
        }
        self.segment_of(k, n, h)
    }

    /// Step `n` once piece `k` is known to be the last one started.
    fn segment_of(&self, k: usize, n: u64, h: f64) -> Segment {
        if k > 0 && n < self.ramp_end_step(k, h) {
            let p = &self.pieces[k];
            let fraction = ((n as f64 + 0.5) * h - p.start) / p.ramp;
            Segment::Ramp { to: k, fraction: fraction.clamp(0.0, 1.0) }
        } else {
            Segment::Hold(k)
        }
    }

    /// The step after `n`, which holds `segment`, at which the schedule next changes
    /// (`u64::MAX`: never).
    pub fn next_change(&self, segment: Segment, n: u64, h: f64) -> u64 {
        match segment {
            Segment::Ramp { .. } => n + 1,
            Segment::Hold(k) if k + 1 < self.pieces.len() => self.start_step(k + 1, h),
            Segment::Hold(_) => u64::MAX,
        }
    }

    /// The activations of `segment`, element-major, into `out` (its length `M · N`).
    pub fn values_into(&self, segment: Segment, out: &mut [f64]) {
        match segment {
            Segment::Hold(k) => out.copy_from_slice(self.pieces[k].activations.as_slice()),
            Segment::Ramp { to, fraction } => {
                let a = self.pieces[to - 1].activations.as_slice();
                let b = self.pieces[to].activations.as_slice();
                for ((o, &a), &b) in out.iter_mut().zip(a).zip(b) {
                    *o = a + fraction * (b - a);
                }
            }
        }
    }

    /// Drops the pieces after piece `k`.
    pub(crate) fn truncate_after(&mut self, k: usize) {
        self.pieces.truncate(k + 1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn uniform(v: f64) -> Activations {
        Activations::uniform(&[v, 0.0, 0.0], 4).unwrap()
    }

    #[test]
    fn pieces_hold_and_ramps_interpolate_at_step_midpoints() {
        let mut s = Schedule::constant(uniform(0.0));
        s.switch_to(1.0, uniform(1.0), 0.5).unwrap().switch_to(2.0, uniform(0.2), 0.0).unwrap();
        let h = 0.1;
        assert_eq!(s.segment(9, h), Segment::Hold(0));
        // Step 12 spans [1.2, 1.3] s: its midpoint is 0.25 s into the 0.5 s ramp.
        let Segment::Ramp { to: 1, fraction } = s.segment(12, h) else { panic!() };
        assert!((fraction - 0.5).abs() < 1e-12);
        let Segment::Ramp { to: 1, fraction } = s.segment(14, h) else { panic!() };
        assert!((fraction - 0.9).abs() < 1e-12);
        assert_eq!(s.segment(15, h), Segment::Hold(1));
        assert_eq!(s.segment(20, h), Segment::Hold(2));
        let next = [9, 10, 14, 15, 20].map(|n| s.next_change(s.segment(n, h), n, h));
        assert_eq!(next, [10, 11, 15, 20, u64::MAX]);
        assert!((0..30).all(|n| s.segment_after(0, n, h) == s.segment(n, h)));
        let mut v = vec![0.0; 12];
        s.values_into(s.segment(12, h), &mut v);
        assert!((v[0] - 0.5).abs() < 1e-12 && v[1] == 0.0);
        s.values_into(s.segment(30, h), &mut v);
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

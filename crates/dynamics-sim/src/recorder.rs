//! What a run keeps: energy, tip and (optionally) shape at a fixed rate, and the state
//! at requested times. Memory grows with the samples only, never with the steps.

use rod_kinematics::Pose;

/// The Hamiltonian `H = T + V_h(α) + V_c` and its parts at one instant, J.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energy {
    /// `½ Σ m_i |ṙ_i|²`, J.
    pub translational_kinetic: f64,
    /// `½ Σ J_i θ̇_i²`, J.
    pub rotational_kinetic: f64,
    /// `V_h = Σ_j ℓ W(w_j; α_j)`, J.
    pub potential: f64,
    /// Its elastic part `Σ_j ℓ W^e(w_j)`, J (the muscles store the rest).
    pub elastic_potential: f64,
    /// The obstacle's penalty potential `V_c`, J (0 without one).
    pub contact_potential: f64,
}

impl Energy {
    /// `T`, J.
    pub fn kinetic(&self) -> f64 {
        self.translational_kinetic + self.rotational_kinetic
    }

    /// `H = T + V_h + V_c`, J.
    pub fn total(&self) -> f64 {
        self.kinetic() + self.potential + self.contact_potential
    }
}

/// How often to sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Sampling {
    /// Every this many steps (≥ 1).
    EverySteps(u64),
    /// At this rate, Hz (frames per second of simulated time), rounded to whole steps.
    Rate(f64),
}

/// What to record.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordOptions {
    /// Sampling of energy and tip (and shape).
    pub sampling: Sampling,
    /// Whether to keep every node's pose at each sample.
    pub shape: bool,
    /// Times (s) at which to keep the state as a [`Probe`] (taken at the nearest step),
    /// e.g. just before each activation switch.
    pub probe_times: Vec<f64>,
}

impl RecordOptions {
    /// Steps between samples at time step `time_step` (s), as a run takes them (`None`
    /// for a sampling a run refuses).
    pub fn sample_interval(&self, time_step: f64) -> Option<u64> {
        match self.sampling {
            Sampling::EverySteps(k) if k >= 1 => Some(k),
            Sampling::Rate(hz) if hz.is_finite() && hz > 0.0 => {
                Some(((1.0 / (hz * time_step)).round() as u64).max(1))
            }
            _ => None,
        }
    }

    /// Samples a run from rest to `final_time` (s) at `time_step` (s) keeps.
    pub fn samples(&self, final_time: f64, time_step: f64) -> u64 {
        let steps = (final_time / time_step).round() as u64;
        self.sample_interval(time_step).map_or(0, |every| steps / every + 1)
    }

    /// Memory such a run records for an arm of `nodes` nodes, bytes: per sample a
    /// [`Sample`] and, with `shape`, every node's [`Pose`] (probes are not counted: a few).
    pub fn estimated_bytes(&self, final_time: f64, time_step: f64, nodes: usize) -> u64 {
        let shape = if self.shape { nodes * std::mem::size_of::<Pose>() } else { 0 };
        self.samples(final_time, time_step) * (std::mem::size_of::<Sample>() + shape) as u64
    }
}

impl Default for RecordOptions {
    fn default() -> Self {
        Self { sampling: Sampling::Rate(100.0), shape: true, probe_times: Vec::new() }
    }
}

/// One sample of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Steps taken.
    pub step: u64,
    /// Time, s.
    pub time: f64,
    /// The constant interval whose activations the last step held: the schedule piece,
    /// or one more per [`Simulator::set_activations`](crate::Simulator::set_activations)
    /// after it (`None` on a ramp).
    pub piece: Option<usize>,
    /// `H` and its parts, J (with those activations).
    pub energy: Energy,
    /// Tip pose (m, m, rad).
    pub tip: Pose,
}

/// The state at a requested time.
#[derive(Clone, Debug, PartialEq)]
pub struct Probe {
    /// The time asked for, s.
    pub requested_time: f64,
    /// The step it was taken at (`round(t / Δt)`), and its time, s.
    pub step: u64,
    /// Time of that step, s.
    pub time: f64,
    /// Tip pose (m, m, rad).
    pub tip: Pose,
    /// `H` and its parts, J.
    pub energy: Energy,
    /// Every node's pose, base first.
    pub poses: Vec<Pose>,
}

/// The largest rise of `H` between consecutive samples within one held piece.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PieceMonotonicity {
    /// Schedule piece index.
    pub piece: usize,
    /// Pairs of consecutive samples compared.
    pub pairs: usize,
    /// Largest `H_{k+1} − H_k` (J); ≤ 0 when `H` never rose.
    pub max_rise: f64,
    /// `max_rise` relative to the largest `|H|` met in the piece.
    pub relative_rise: f64,
}

impl PieceMonotonicity {
    /// Largest relative rise of `H` between samples of one held piece still counted as
    /// non-increasing: position Verlet's bounded energy error (docs/verification.md).
    pub const RELATIVE_TOLERANCE: f64 = 1e-9;

    /// Whether `H` did not rise in the piece beyond [`Self::RELATIVE_TOLERANCE`].
    pub fn non_increasing(&self) -> bool {
        self.relative_rise <= Self::RELATIVE_TOLERANCE
    }
}

/// Samples and probes of one or more consecutive runs of a simulator.
#[derive(Clone, Debug, PartialEq)]
pub struct Recording {
    pub(crate) options: RecordOptions,
    pub(crate) every: Option<u64>,
    /// Energy and tip at each sample, in time order.
    pub samples: Vec<Sample>,
    /// Node poses at each sample (when `shape` is on): `N + 1` per sample, base first.
    pub shapes: Vec<Pose>,
    /// States at the requested times, in time order.
    pub probes: Vec<Probe>,
    /// Node radii `φ(s_i)`, m (N + 1, base first; the sections do not change in time).
    pub radii: Vec<f64>,
    pub(crate) pending: Vec<(f64, u64)>,
}

impl Recording {
    /// An empty recording with `options`.
    pub fn new(options: RecordOptions) -> Self {
        Self {
            options,
            every: None,
            samples: Vec::new(),
            shapes: Vec::new(),
            probes: Vec::new(),
            radii: Vec::new(),
            pending: Vec::new(),
        }
    }

    /// The options it records with.
    pub fn options(&self) -> &RecordOptions {
        &self.options
    }

    /// Steps between samples (known once a run has started).
    pub fn sample_interval(&self) -> Option<u64> {
        self.every
    }

    /// Sample times, s.
    pub fn times(&self) -> Vec<f64> {
        self.samples.iter().map(|s| s.time).collect()
    }

    /// `H` at each sample, J.
    pub fn hamiltonian(&self) -> Vec<f64> {
        self.samples.iter().map(|s| s.energy.total()).collect()
    }

    /// The node poses of sample `k` (empty if shapes are off).
    pub fn shape(&self, k: usize) -> &[Pose] {
        let per = self.radii.len();
        self.shapes.get(k * per..(k + 1) * per).unwrap_or(&[])
    }

    /// Node positions in PyElastica's `position_collection` layout for one rod:
    /// `(n_t, 3, N + 1)` flattened, `z = 0` (empty if shapes are off).
    pub fn position_collection(&self) -> Vec<f64> {
        let per = self.radii.len();
        let mut out = Vec::with_capacity(self.shapes.len() * 3);
        for sample in self.shapes.chunks(per.max(1)) {
            out.extend(sample.iter().map(|p| p.x));
            out.extend(sample.iter().map(|p| p.y));
            out.extend(std::iter::repeat_n(0.0, sample.len()));
        }
        out
    }

    /// Node radii in PyElastica's `radius_collection` layout for one rod:
    /// `(n_t, N + 1)` flattened.
    pub fn radius_collection(&self) -> Vec<f64> {
        let n_t = if self.radii.is_empty() { 0 } else { self.shapes.len() / self.radii.len() };
        (0..n_t).flat_map(|_| self.radii.iter().copied()).collect()
    }

    /// The time after `from` (s) from which the tip stays within `radius` (m) of
    /// `target` `[x, y]` (m) over the samples of `(from, to]`, measured from `from`, s;
    /// `None` if it is still outside at the last of them (or there are none).
    pub fn settling_time(&self, from: f64, to: f64, target: [f64; 2], radius: f64) -> Option<f64> {
        let within: Vec<&Sample> =
            self.samples.iter().filter(|x| x.time > from && x.time <= to).collect();
        let outside = |x: &Sample| (x.tip.x - target[0]).hypot(x.tip.y - target[1]) > radius;
        match within.iter().rposition(|x| outside(x)) {
            None => within.first().map(|x| x.time - from),
            Some(k) if k + 1 < within.len() => Some(within[k + 1].time - from),
            Some(_) => None,
        }
    }

    /// Drops every sample from the first one holding a non-finite number on (in its tip,
    /// energies or shape), and every probe with a non-finite tip: a diverging run may have
    /// sampled the arm on its way to infinity.
    pub fn truncate_to_finite(&mut self) {
        let finite = |x: &Sample| {
            let e = &x.energy;
            [x.tip.x, x.tip.y, x.tip.theta, e.total(), e.kinetic(), e.potential]
                .iter()
                .all(|v| v.is_finite())
        };
        let per = self.radii.len();
        let valid = (0..self.samples.len())
            .take_while(|&k| {
                finite(&self.samples[k])
                    && self.shape(k).iter().all(|p| p.x.is_finite() && p.y.is_finite())
            })
            .count();
        self.samples.truncate(valid);
        self.shapes.truncate(valid * per);
        self.probes.retain(|p| p.tip.x.is_finite() && p.tip.y.is_finite());
    }

    /// Per held piece (constant interval), in time order, how much `H` rose at most
    /// between consecutive samples (pairs on or across a ramp or a change are not
    /// compared). Linear in the samples.
    pub fn monotonicity(&self) -> Vec<PieceMonotonicity> {
        let mut out: Vec<PieceMonotonicity> = Vec::new();
        let mut scale: Vec<f64> = Vec::new();
        for pair in self.samples.windows(2) {
            let (a, b) = (&pair[0], &pair[1]);
            let (Some(pa), Some(pb)) = (a.piece, b.piece) else {
                continue;
            };
            if pa != pb {
                continue;
            }
            let rise = b.energy.total() - a.energy.total();
            let h = a.energy.total().abs().max(b.energy.total().abs());
            // A piece's samples are consecutive: it continues the last entry or starts one.
            match out.last_mut().filter(|m| m.piece == pa) {
                Some(m) => {
                    m.pairs += 1;
                    m.max_rise = m.max_rise.max(rise);
                    let k = scale.len() - 1;
                    scale[k] = scale[k].max(h);
                }
                None => {
                    out.push(PieceMonotonicity {
                        piece: pa,
                        pairs: 1,
                        max_rise: rise,
                        relative_rise: 0.0,
                    });
                    scale.push(h);
                }
            }
        }
        for (m, s) in out.iter_mut().zip(scale) {
            m.relative_rise = if s > 0.0 { m.max_rise / s } else { 0.0 };
        }
        out
    }
}

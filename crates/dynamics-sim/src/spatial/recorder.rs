//! What a spatial run keeps: `H` and its parts, the tip and (optionally) every node's pose at
//! a fixed rate, and the state at requested times.

use crate::recorder::{Energy, PieceMonotonicity, RecordOptions};
use rod_kinematics::spatial::SpatialPose;

/// One sample of a spatial run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialSample {
    /// Steps taken.
    pub step: u64,
    /// Time, s.
    pub time: f64,
    /// The constant interval whose activations the last step held (`None` on a ramp).
    pub piece: Option<usize>,
    /// `H` and its parts, J (`contact_potential` is 0: the spatial arm has no obstacle).
    pub energy: Energy,
    /// Tip pose.
    pub tip: SpatialPose,
}

/// The state at a requested time.
#[derive(Clone, Debug, PartialEq)]
pub struct SpatialProbe {
    /// The time asked for, s.
    pub requested_time: f64,
    /// The step it was taken at (`round(t / Δt)`).
    pub step: u64,
    /// Time of that step, s.
    pub time: f64,
    /// `H` and its parts, J.
    pub energy: Energy,
    /// Every node's pose, base first.
    pub poses: Vec<SpatialPose>,
}

/// Samples and probes of a spatial run; memory grows with the samples, not the steps.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SpatialRecording {
    /// What to record.
    pub options: RecordOptions,
    /// The samples, in time order.
    pub samples: Vec<SpatialSample>,
    /// With `options.shape`: every sample's nodal poses (N + 1 per sample, base first).
    pub shapes: Vec<SpatialPose>,
    /// The probes, in the order taken.
    pub probes: Vec<SpatialProbe>,
    /// Node radii (N + 1), m, filled by the run.
    pub radii: Vec<f64>,
    pub(crate) every: Option<u64>,
    /// `(time, step)` of probes not yet taken, latest first.
    pub(crate) pending: Vec<(f64, u64)>,
}

impl SpatialRecording {
    /// An empty recording of what `options` ask for.
    pub fn new(options: RecordOptions) -> Self {
        Self { options, ..Self::default() }
    }

    /// `H` at each sample, J.
    pub fn hamiltonian(&self) -> Vec<f64> {
        self.samples.iter().map(|s| s.energy.total()).collect()
    }

    /// The nodal poses of sample `k`, if shapes were recorded.
    pub fn shape(&self, k: usize) -> Option<&[SpatialPose]> {
        let n = self.radii.len();
        (n > 0 && (k + 1) * n <= self.shapes.len()).then(|| &self.shapes[k * n..(k + 1) * n])
    }

    /// Within each constant interval, the largest rise of `H` between consecutive samples
    /// (Proposition 2: none beyond round-off).
    pub fn monotonicity(&self) -> Vec<PieceMonotonicity> {
        let mut out: Vec<PieceMonotonicity> = Vec::new();
        let mut scale: Vec<f64> = Vec::new();
        for pair in self.samples.windows(2) {
            let (a, b) = (&pair[0], &pair[1]);
            let (Some(pa), Some(pb)) = (a.piece, b.piece) else { continue };
            if pa != pb {
                continue;
            }
            let rise = b.energy.total() - a.energy.total();
            let h = a.energy.total().abs().max(b.energy.total().abs());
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

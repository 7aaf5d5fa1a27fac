//! Wall-clock timers of the passes of a step, for benchmarks.

/// The passes of a step, by the names of [`super::Sph::pipeline`], for the timers of [`PassTimes`].
pub const PASSES: [&str; 15] = [
    "predictor",
    "neighbours",
    "free-surface",
    "pressure",
    "wall-velocity",
    "stress",
    "expanded-divergence",
    "momentum",
    "helmholtz",
    "projection",
    "inflow-buffer",
    "continuity+xsph",
    "corrector",
    "open-boundaries",
    "reorder",
];

/// Wall time spent in each pass of [`PASSES`] over all steps so far \[s\] (`momentum` includes
/// the velocity update, `corrector` the second half drift and the run guard), for benchmarks. Timing does not
/// touch the state: the results are the same with or without it.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PassTimes {
    seconds: [f64; PASSES.len()],
}

impl PassTimes {
    pub(super) fn add(&mut self, pass: &str, since: std::time::Instant) {
        let k = PASSES
            .iter()
            .position(|&p| p == pass)
            .expect("a pass of PASSES");
        self.seconds[k] += since.elapsed().as_secs_f64();
    }

    /// `(pass, seconds)` for every pass that took any time, in step order.
    pub fn nonzero(&self) -> Vec<(&'static str, f64)> {
        PASSES
            .iter()
            .zip(self.seconds)
            .filter(|(_, s)| *s > 0.0)
            .map(|(&p, s)| (p, s))
            .collect()
    }

    /// Sum over the passes \[s\].
    pub fn total(&self) -> f64 {
        self.seconds.iter().sum()
    }
}

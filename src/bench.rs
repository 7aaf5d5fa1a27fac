//! Whole-step benchmarks: a scene's own time loop run for a fixed number of steps, with the
//! cost per particle and step, the pair-interaction rate and the time share of each pass.
//!
//! The loop is the one `swellsph run` uses ([`crate::run::run`]), so the figures include what a
//! real run pays (observers, the start-up controller of a die, open boundaries), with the
//! outputs reduced to the final ones (no VTK, no intermediate output times). Numbers:
//! - `ns_per_particle_step = 10⁹ · wall / (steps · N)`, N all particles at the start (fluid,
//!   wall and dummy, as the PySPH anchor counts them);
//! - `pair_visits_per_second`: neighbour-list entries visited by the passes (see
//!   [`crate::solver::Sph::pair_visits`]) per second of the loop;
//! - the share of each pass of [`crate::solver::PASSES`] in the loop's wall time, and the rest
//!   (observers, controller, output) as `other`.

use crate::run::{run, Counts, RunError, RunOptions, Summary};
use crate::scene::Scene;
use serde::Serialize;
use std::path::Path;

/// Most steps a benchmark may ask for.
pub const MAX_STEPS: usize = 10_000_000;

/// One pass's share of a benchmark's loop.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct PassShare {
    /// Pass name (as in the pipeline), or `other` for the rest of the loop.
    pub pass: String,
    /// Wall time \[s\].
    pub seconds: f64,
    /// Fraction of the loop's wall time \[–\].
    pub share: f64,
}

/// What a benchmark measured (`bench.json`).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct BenchReport {
    /// Scene name.
    pub scene: String,
    /// `wsph` or `isph`.
    pub solver: String,
    /// Rayon threads.
    pub threads: usize,
    /// Steps taken.
    pub steps: usize,
    /// Particles at the start.
    pub particles: Counts,
    /// All particles at the start (the N of the per-particle cost).
    pub particles_total: usize,
    /// Wall time of the time loop \[s\].
    pub wall_seconds: f64,
    /// Cost per particle and step \[ns\].
    pub ns_per_particle_step: f64,
    /// Pair interactions per second of the loop \[1/s\].
    pub pair_visits_per_second: f64,
    /// Time per pass, in step order, then `other`.
    pub passes: Vec<PassShare>,
    /// Run status (`ok`, or `unstable` with the benchmark cut short).
    pub status: String,
}

/// Why a benchmark could not run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// `steps` outside `1..=MAX_STEPS`.
    #[error("`--steps` = {0}: must be in 1 ..= {MAX_STEPS}")]
    Steps(usize),
    /// The run failed (unstable, or an output could not be written).
    #[error(transparent)]
    Run(#[from] RunError),
}

/// The scene as a benchmark runs it: `steps` steps of its time step (`time.t_end = steps · dt`),
/// no VTK, no intermediate outputs.
pub fn bench_scene(scene: &Scene, steps: usize) -> Result<Scene, BenchError> {
    if !(1..=MAX_STEPS).contains(&steps) {
        return Err(BenchError::Steps(steps));
    }
    let mut s = scene.clone();
    let dt = s.derived().dt;
    s.time.t_end = steps as f64 * dt;
    s.time.t_max = s.time.t_max.max(s.time.t_end);
    s.output.times.clear();
    s.output.vtk = false;
    Ok(s)
}

/// Runs `scene` for `steps` steps into `out_dir` on the current thread pool and reports.
pub fn bench(scene: &Scene, steps: usize, out_dir: &Path) -> Result<BenchReport, BenchError> {
    let s = bench_scene(scene, steps)?;
    let opts = RunOptions::quiet(out_dir);
    let summary = run(&s, &opts)?;
    Ok(report(&summary))
}

/// The benchmark numbers of a run's summary.
pub fn report(s: &Summary) -> BenchReport {
    let n = s.particles.fluid + s.particles.wall + s.particles.dummy;
    let wall = s.wall_seconds;
    let share = |t: f64| if wall > 0.0 { t / wall } else { 0.0 };
    let mut passes: Vec<PassShare> = s
        .pass_seconds
        .iter()
        .map(|p| PassShare {
            pass: p.pass.clone(),
            seconds: p.seconds,
            share: share(p.seconds),
        })
        .collect();
    let other = (wall - s.pass_seconds.iter().map(|p| p.seconds).sum::<f64>()).max(0.0);
    passes.push(PassShare {
        pass: "other".into(),
        seconds: other,
        share: share(other),
    });
    BenchReport {
        scene: s.scene.clone(),
        solver: s.solver.clone(),
        threads: s.threads,
        steps: s.steps,
        particles: s.particles.clone(),
        particles_total: n,
        wall_seconds: wall,
        ns_per_particle_step: 1e9 * wall / (s.steps.max(1) as f64 * n.max(1) as f64),
        pair_visits_per_second: if wall > 0.0 {
            s.pair_visits as f64 / wall
        } else {
            0.0
        },
        passes,
        status: s.status.clone(),
    }
}

impl BenchReport {
    /// The report as text: one line of totals, then one line per pass.
    pub fn render(&self) -> String {
        let p = &self.particles;
        let mut out = format!(
            "{} ({}): {} steps, {} particles (fluid {}, wall {}, dummy {}), {} thread(s)\n",
            self.scene,
            self.solver,
            self.steps,
            self.particles_total,
            p.fluid,
            p.wall,
            p.dummy,
            self.threads
        );
        out += &format!(
            "  wall {:.3} s; {:.0} ns per particle-step; {:.3e} pair interactions/s; status {}\n",
            self.wall_seconds, self.ns_per_particle_step, self.pair_visits_per_second, self.status
        );
        for s in &self.passes {
            out += &format!(
                "  {:<20} {:>9.3} s {:>6.1} %\n",
                s.pass,
                s.seconds,
                100.0 * s.share
            );
        }
        out
    }
}

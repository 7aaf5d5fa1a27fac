//! What a run reports: `summary.json` ([`Summary`], with the scene family's results and the
//! failure record of an unstable stop) and why a run did not complete ([`RunError`]). Shared by
//! the time loop, the scene cases and the front ends (cache, sweeps, benchmarks).

use crate::checkpoint::{nan_as_null, CheckpointError};
use crate::particles::Particles;
use crate::scene::{Derived, PpeMethod, PpePreconditioner, Scene, SolverKind};
use crate::solver::ProjectionStep;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Particle counts.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Counts {
    /// Fluid particles.
    pub fluid: usize,
    /// Wall particles.
    pub wall: usize,
    /// Dummy particles.
    pub dummy: usize,
}

/// Channel-flow results: analytic references and measured values at the final time.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ChannelResults {
    /// Analytic centreline velocity ρFH²/(8μ) \[m/s\].
    pub v_max_analytic: f64,
    /// Largest vx in the final mid-length profile \[m/s\].
    pub centerline_velocity: f64,
    /// Analytic wall shear stress ρFH/2 \[Pa\].
    pub wall_txy_analytic: f64,
    /// Analytic wall first normal-stress difference −2Ψ1 γ̇_w² (form Ab) \[Pa\].
    pub wall_n1_analytic: f64,
    /// Error of the last mid-length profile: `max |vx − v_series(y, t)| / v_max` over its
    /// particles, `v_series` the start-up series (4.3) at the time reached (400 terms) \[–\]. Exact
    /// reference for a Newtonian fluid; for the second-order fluid its steady profile, once
    /// `t ≫ H²/(π²ν)` (the elastic terms change the start-up, not the steady profile). `null`
    /// (NaN) before the first profile.
    #[serde(default, with = "nan_as_null")]
    pub profile_error: f64,
}

/// Where and how a run stopped: the run guard's diagnosis ([`crate::solver::Instability`]) as
/// data, in `summary.json` next to its one-line `message`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Failure {
    /// What stopped the run: "field" (a value out of its bounds), "neighbours" (the neighbour
    /// search refused the positions), "pressure" (the ISPH pressure solve failed) or
    /// "helmholtz" (the semi-implicit velocity solve failed).
    pub what: String,
    /// The step (1-based) that failed.
    pub step: usize,
    /// Time \[s\]: after the failed step ("field"), at its start ("pressure"); absent for
    /// "neighbours".
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time: Option<f64>,
    /// Index of the offending particle ("field").
    #[serde(skip_serializing_if = "Option::is_none")]
    pub particle: Option<usize>,
    /// Its kind: "Fluid", "Wall", "Dummy" or "Inflow".
    #[serde(skip_serializing_if = "Option::is_none")]
    pub particle_kind: Option<String>,
    /// Its position x \[m\] (absent when not finite).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub x: Option<f64>,
    /// Its position y \[m\] (absent when not finite).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub y: Option<f64>,
    /// The field that broke its bound, e.g. "density", "velocity", "Courant number".
    #[serde(skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
    /// Its value (absent when not finite), in the field's SI unit.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub value: Option<f64>,
    /// Which bound, in words.
    pub why: String,
}

impl Failure {
    /// A failure (`what`) at `step` and `time` that names no particle.
    pub(super) fn of_step(what: &str, step: usize, time: Option<f64>, why: String) -> Failure {
        Failure {
            what: what.into(),
            step,
            time,
            particle: None,
            particle_kind: None,
            x: None,
            y: None,
            field: None,
            value: None,
            why,
        }
    }

    /// A linear solve (`what`) that failed at `step`, starting at `time`.
    fn of_solve(what: &str, step: usize, time: f64, source: &crate::ppe::SolveError) -> Failure {
        Failure::of_step(what, step, Some(time), source.to_string())
    }

    /// The diagnosis of `e`.
    pub fn of(e: &crate::solver::Instability) -> Failure {
        use crate::solver::Instability as I;
        let finite = |v: f64| v.is_finite().then_some(v);
        match e {
            I::Field {
                step,
                time,
                particle,
                kind,
                x,
                y,
                field,
                value,
                why,
            } => Failure {
                what: "field".into(),
                step: *step,
                time: Some(*time),
                particle: Some(*particle),
                particle_kind: Some(format!("{kind:?}")),
                x: finite(*x),
                y: finite(*y),
                field: Some(field.to_string()),
                value: finite(*value),
                why: why.to_string(),
            },
            I::Neighbours { step, source } => {
                Failure::of_step("neighbours", *step, None, source.to_string())
            }
            I::Helmholtz {
                step, time, source, ..
            } => Failure::of_solve("helmholtz", *step, *time, source),
            I::Pressure {
                step, time, source, ..
            } => Failure::of_solve("pressure", *step, *time, source),
        }
    }
}

/// `summary.json`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Summary {
    /// Scene name.
    pub scene: String,
    /// Solver kind.
    pub solver: String,
    /// "ok" or "unstable".
    pub status: String,
    /// Diagnostic of an unstable run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
    /// Where and how an unstable run stopped, field by field (the same as `message`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<Failure>,
    /// Steps taken.
    pub steps: usize,
    /// Time reached \[s\].
    pub t_end: f64,
    /// Wall-clock time of the time loop \[s\].
    pub wall_seconds: f64,
    /// Rayon threads.
    pub threads: usize,
    /// Particle counts.
    pub particles: Counts,
    /// Time step \[s\].
    pub dt: f64,
    /// Bound that sets dt.
    pub dt_bound: String,
    /// Sound speed \[m/s\].
    pub sound_speed: f64,
    /// Reynolds number (thesis definition).
    pub reynolds: f64,
    /// Deborah number (thesis definition).
    pub deborah: f64,
    /// Largest |ρ − ρ0|/ρ0 over fluid particles and all steps.
    pub max_density_deviation: f64,
    /// Pair interactions evaluated.
    pub pair_visits: u64,
    /// Wall time of each pass of the step, summed over the run (passes that ran, in step order).
    #[serde(default)]
    pub pass_seconds: Vec<PassSeconds>,
    /// The passes of one step.
    pub pipeline: Vec<String>,
    /// Centreline velocity \[m/s\]: channel, the largest vx of the final mid-length profile;
    /// die, the mean over the last `observers.steady_window` at the profile station (see
    /// [`crate::observe::centerline_velocity`]). `null` (NaN) when the station held no
    /// particle.
    #[serde(with = "nan_as_null")]
    pub centerline_velocity: f64,
    /// Channel results.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub channel: Option<ChannelResults>,
    /// Die: swell ratios at the stations and their mean, averaged over the last
    /// `observers.steady_window` of the run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub swell_ratio: Option<SwellRatios>,
    /// Die results.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub die: Option<DieResults>,
    /// ISPH: the pressure solves over the run (per step in `ppe.csv`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ppe: Option<PpeSummary>,
    /// The Helmholtz velocity solves over the run (the semi-implicit `DA/Dt` term or the
    /// implicit viscous step; [`crate::helmholtz`]), where the step has them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub helmholtz: Option<HelmholtzSummary>,
}

/// The Helmholtz velocity solves of a run (two component solves per step).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct HelmholtzSummary {
    /// `solver.helmholtz_method`: `"lu"`, `"bicgstab"` or `"cg"`.
    pub method: String,
    /// Steps that solved it.
    pub solves: usize,
    /// Mean iterations per step, both components together.
    pub iterations_mean: f64,
    /// Most iterations of one step, both components together.
    pub iterations_max: usize,
    /// Largest final relative residual of any component solve.
    pub residual_max: f64,
    /// BiCGSTAB or CG: component solves that broke down and were done by sparse LU instead.
    pub fallbacks: usize,
    /// BiCGSTAB or CG: component solves whose warm start reached the iteration limit and were
    /// solved again from zero (their iterations count both attempts).
    pub restarts: usize,
    /// Most unknowns of one system.
    pub unknowns_max: usize,
}

impl HelmholtzSummary {
    pub(super) fn new(method: crate::scene::HelmholtzMethod) -> Self {
        HelmholtzSummary {
            method: method.name().into(),
            solves: 0,
            iterations_mean: 0.0,
            iterations_max: 0,
            residual_max: 0.0,
            fallbacks: 0,
            restarts: 0,
            unknowns_max: 0,
        }
    }

    pub(super) fn add(&mut self, s: &crate::helmholtz::HelmholtzInfo) {
        let n = self.solves as f64;
        self.iterations_mean = (self.iterations_mean * n + s.iterations as f64) / (n + 1.0);
        self.solves += 1;
        self.iterations_max = self.iterations_max.max(s.iterations);
        self.residual_max = self.residual_max.max(s.residual);
        self.fallbacks += s.fallbacks;
        self.restarts += s.restarts;
        self.unknowns_max = self.unknowns_max.max(s.unknowns);
    }
}

/// The name of a linear-solver choice as the scene spells it.
fn method_name(ppe: &crate::scene::Ppe) -> &'static str {
    match (ppe.method, ppe.preconditioner) {
        (PpeMethod::Bicgstab, PpePreconditioner::Jacobi) => "bicgstab",
        (PpeMethod::Bicgstab, PpePreconditioner::Amg) => "bicgstab-amg",
        (PpeMethod::Lu, _) => "lu",
    }
}

/// The wall time of one pass, summed over a run.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct PassSeconds {
    /// Pass name (as in `pipeline`).
    pub pass: String,
    /// Wall time \[s\].
    pub seconds: f64,
}

/// The pressure solves of an ISPH run.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct PpeSummary {
    /// `"bicgstab"` (Jacobi-preconditioned), `"bicgstab-amg"` (multigrid-preconditioned) or
    /// `"lu"`.
    pub method: String,
    /// Solves (one per step).
    pub solves: usize,
    /// Mean iterations per solve.
    pub iterations_mean: f64,
    /// Most iterations of one solve.
    pub iterations_max: usize,
    /// Largest final relative residual ‖A p − b‖/‖b‖ of any solve.
    pub residual_max: f64,
    /// Sparse LU: solves that reused the symbolic factorisation.
    pub symbolic_reused: usize,
    /// BiCGSTAB: solves that broke down and were done by sparse LU instead.
    pub fallbacks: usize,
    /// BiCGSTAB: solves whose warm start (the previous step's pressure) reached
    /// `solver.ppe.max_iterations` and were solved again from zero (their iterations count both
    /// attempts).
    pub restarts: usize,
    /// Most unknowns of one system.
    pub unknowns_max: usize,
    /// Largest `|∇·v| Δt` after a projection (fluid off the free surface) \[–\].
    pub max_divergence_dt: f64,
    /// Largest number-density drift `|n/n0 − 1|` where the support is full \[–\].
    pub max_number_density_drift: f64,
    /// Wall time spent assembling the PPE, summed over the run \[s\].
    pub assemble_seconds: f64,
    /// Wall time spent in the pressure solver, summed over the run \[s\].
    pub solve_seconds: f64,
    /// `solve_seconds` as a fraction of the run's wall time \[–\].
    pub solve_share: f64,
}

impl PpeSummary {
    pub(super) fn new(method: &str) -> Self {
        PpeSummary {
            method: method.into(),
            solves: 0,
            iterations_mean: 0.0,
            iterations_max: 0,
            residual_max: 0.0,
            symbolic_reused: 0,
            fallbacks: 0,
            restarts: 0,
            unknowns_max: 0,
            max_divergence_dt: 0.0,
            max_number_density_drift: 0.0,
            assemble_seconds: 0.0,
            solve_seconds: 0.0,
            solve_share: 0.0,
        }
    }

    pub(super) fn add(&mut self, s: &ProjectionStep) {
        let n = self.solves as f64;
        self.iterations_mean = (self.iterations_mean * n + s.solve.iterations as f64) / (n + 1.0);
        self.solves += 1;
        self.iterations_max = self.iterations_max.max(s.solve.iterations);
        self.residual_max = self.residual_max.max(s.solve.residual);
        self.symbolic_reused += s.solve.symbolic_reused as usize;
        self.fallbacks += s.solve.fallback as usize;
        self.restarts += s.solve.restarted as usize;
        self.unknowns_max = self.unknowns_max.max(s.ppe.unknowns);
        self.max_divergence_dt = self.max_divergence_dt.max(s.max_divergence_dt);
        self.max_number_density_drift = self
            .max_number_density_drift
            .max(s.max_number_density_drift);
        self.assemble_seconds += s.assemble_seconds;
        self.solve_seconds += s.solve_seconds;
    }
}

/// Swell ratios (module [`crate::observe`] conventions).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SwellRatios {
    /// Station positions \[m\].
    pub x: Vec<f64>,
    /// Swell ratio at each station \[–\].
    pub ratio: Vec<f64>,
    /// Mean of the station ratios \[–\].
    pub mean: f64,
    /// Smoothed swell ratio at each station \[–\]: the distance between the crossings of the
    /// 1/2 level of the fluid's colour function across the station, over H
    /// ([`crate::observe::interface_extent`]), averaged like `ratio`; NaN where there was none.
    #[serde(default)]
    pub smoothed: Vec<f64>,
    /// The final swell ratio: the smoothed ratios averaged over the stations (for the benchmark
    /// die, the far-field plateau `observers.plateau`), with their spread.
    #[serde(default, rename = "final", skip_serializing_if = "Option::is_none")]
    pub final_swell: Option<FinalSwell>,
    /// The volume swell \[–\]: the fluid's volume per unit length between the first and the last
    /// station over H ([`crate::observe::window_thickness`]), averaged like `ratio`; beside
    /// `final` a second measure of the same thickness that does not use the surface. Given
    /// with `final` only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub volume: Option<f64>,
}

/// The final swell ratio of a die run (`swell_ratio.final` in `summary.json`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct FinalSwell {
    /// Mean of the smoothed station ratios over the stations \[–\].
    pub mean: f64,
    /// Largest minus smallest smoothed station ratio \[–\]: how flat the plateau is.
    pub spread: f64,
    /// Stations averaged.
    pub stations: usize,
}

/// Die-swell results.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct DieResults {
    /// Body force at the end of the run \[N/kg\] (with a target velocity: the force the
    /// controller found).
    pub body_force: f64,
    /// Target centreline velocity \[m/s\] (0: none).
    pub target_velocity: f64,
    /// Time at which the controller locked the force \[s\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub controller_locked_at: Option<f64>,
    /// Whether the steady-state criterion was met.
    pub steady: bool,
    /// Time at which it was met \[s\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub steady_at: Option<f64>,
    /// Relative change of the mean swell between the last two steady windows.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub swell_change: Option<f64>,
    /// Mass flux through the die inlet: the average of `m v̂_x` (the transport velocity) over a
    /// slab one die width wide centred on x = 0 (cut at the inflow buffer's upstream end where
    /// the buffer is shorter than half the width), mean over the last two windows \[kg/(m s)\].
    pub mass_flux_inlet: f64,
    /// Mass flux through the die exit: the same slab average centred on x = L, mean over the
    /// last two windows \[kg/(m s)\].
    pub mass_flux_exit: f64,
    /// Mass rate of buffer particles converted to fluid over the last two windows \[kg/(m s)\].
    pub mass_flux_inserted: f64,
    /// Buffer particles converted to fluid over the run.
    pub inserted: usize,
    /// Particles removed past the outflow limit over the run.
    pub removed: usize,
    /// Moving particles (fluid and buffer) at the end.
    pub moving_particles: usize,
    /// Largest number of particles at any time.
    pub max_particles: usize,
}

impl Summary {
    /// The summary of a run at its start: status "ok", nothing measured yet, no results.
    pub(super) fn start(
        scene: &Scene,
        d: &Derived,
        particles: &Particles,
        pipeline: Vec<&str>,
    ) -> Summary {
        let (fluid, wall, dummy) = particles.counts();
        Summary {
            scene: scene.name.clone(),
            solver: match scene.solver.kind {
                SolverKind::Wsph => "wsph".into(),
                SolverKind::Isph => "isph".into(),
            },
            status: "ok".into(),
            message: None,
            failure: None,
            steps: 0,
            t_end: 0.0,
            wall_seconds: 0.0,
            threads: rayon::current_num_threads(),
            particles: Counts { fluid, wall, dummy },
            dt: d.dt,
            dt_bound: d.dt_bound.clone(),
            sound_speed: d.sound_speed,
            reynolds: d.reynolds,
            deborah: d.deborah,
            max_density_deviation: 0.0,
            pair_visits: 0,
            pass_seconds: Vec::new(),
            pipeline: pipeline.iter().map(|s| s.to_string()).collect(),
            centerline_velocity: 0.0,
            channel: None,
            swell_ratio: None,
            die: None,
            ppe: (scene.solver.kind == SolverKind::Isph)
                .then(|| PpeSummary::new(method_name(&scene.solver.ppe))),
            helmholtz: None,
        }
    }
}

/// Why a run did not complete.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The run went unstable; its summary (status "unstable") and earlier outputs were written.
    #[error("run unstable: {0}")]
    Unstable(String, Box<Summary>),
    /// A checkpoint could not be resumed (missing, unreadable, of another build, inconsistent).
    #[error(transparent)]
    Resume(#[from] CheckpointError),
    /// An output could not be written.
    #[error("cannot write {path}: {source}")]
    Io {
        /// File.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
}

/// The error of a failed write of `path`.
pub(super) fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> RunError + '_ {
    move |source| RunError::Io {
        path: path.to_path_buf(),
        source,
    }
}

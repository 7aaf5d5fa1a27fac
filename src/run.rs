//! Running a scene: the script that assembles geometry, material, particles, neighbours, methods
//! and observers from a validated [`Scene`] and drives the time loop.

use crate::checkpoint::{self, nan_as_null, CheckpointError};
use crate::constitutive::{ConstitutiveLaw, Lagged, Newtonian};
use crate::control::VelocityController;
use crate::kernel::{CubicSpline, Kernel, KernelChoice, QuinticSpline, WendlandC2};
use crate::neighbours::Domain;
use crate::observe;
use crate::output::{write_atomic, Csv, Frame, VtkSeries};
use crate::particles::{Kind, Particles};
use crate::ppe::{Bicgstab, PressureSolver, SparseLu};
use crate::scene::{Derived, Model, PpeMethod, Scene, SolverKind};
use crate::solver::{
    OpenBoundary, PassTimes, Projection, ProjectionStep, SolverState, Sph, SphParams,
};
use nalgebra::{Matrix2, Vector2};
use serde::{Deserialize, Serialize};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How to run (not part of the physics).
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Output directory.
    pub out_dir: PathBuf,
    /// Show a progress bar (only honoured on a terminal).
    pub progress: bool,
    /// Wall-clock time between checkpoints (`<out_dir>/checkpoint.json`, written atomically;
    /// [`resume`] continues from it); `None`: no checkpoints. The file is removed when the run
    /// ends normally and kept when it stops unstable or is killed.
    pub checkpoint_every: Option<std::time::Duration>,
}

impl RunOptions {
    /// Outputs into `out_dir`, no progress bar, no checkpoints.
    pub fn quiet(out_dir: impl Into<PathBuf>) -> Self {
        RunOptions {
            out_dir: out_dir.into(),
            progress: false,
            checkpoint_every: None,
        }
    }
}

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
    fn of_step(what: &str, step: usize, time: Option<f64>, why: String) -> Failure {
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
    /// `"bicgstab"` or `"lu"`.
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
    fn new(method: &str) -> Self {
        PpeSummary {
            method: method.into(),
            solves: 0,
            iterations_mean: 0.0,
            iterations_max: 0,
            residual_max: 0.0,
            symbolic_reused: 0,
            fallbacks: 0,
            unknowns_max: 0,
            max_divergence_dt: 0.0,
            max_number_density_drift: 0.0,
            assemble_seconds: 0.0,
            solve_seconds: 0.0,
            solve_share: 0.0,
        }
    }

    fn add(&mut self, s: &ProjectionStep) {
        let n = self.solves as f64;
        self.iterations_mean = (self.iterations_mean * n + s.solve.iterations as f64) / (n + 1.0);
        self.solves += 1;
        self.iterations_max = self.iterations_max.max(s.solve.iterations);
        self.residual_max = self.residual_max.max(s.solve.residual);
        self.symbolic_reused += s.solve.symbolic_reused as usize;
        self.fallbacks += s.solve.fallback as usize;
        self.unknowns_max = self.unknowns_max.max(s.ppe.unknowns);
        self.max_divergence_dt = self.max_divergence_dt.max(s.max_divergence_dt);
        self.max_number_density_drift = self
            .max_number_density_drift
            .max(s.max_number_density_drift);
        self.assemble_seconds += s.assemble_seconds;
        self.solve_seconds += s.solve_seconds;
    }
}

/// The wall clock of a time loop, counting the time before a checkpoint it continues from.
struct LoopClock {
    start: Instant,
    before: f64,
}

impl LoopClock {
    fn new(before: f64) -> Self {
        LoopClock {
            start: Instant::now(),
            before,
        }
    }

    /// Wall time of the loop so far \[s\].
    fn seconds(&self) -> f64 {
        self.before + self.start.elapsed().as_secs_f64()
    }
}

/// Records the run's wall time so far, the pressure solve's share of it, and the time of each
/// pass.
fn stop_clock(clock: &LoopClock, summary: &mut Summary, passes: &PassTimes) {
    let wall_seconds = clock.seconds();
    summary.wall_seconds = wall_seconds;
    if let Some(ppe) = summary.ppe.as_mut() {
        ppe.solve_share = if wall_seconds > 0.0 {
            ppe.solve_seconds / wall_seconds
        } else {
            0.0
        };
    }
    summary.pass_seconds = passes
        .nonzero()
        .into_iter()
        .map(|(pass, seconds)| PassSeconds {
            pass: pass.into(),
            seconds,
        })
        .collect();
}

/// `ppe.csv`, one row per ISPH step: `step,t,unknowns,nonzeros,dirichlet,pinned,iterations,
/// residual,symbolic_reused,max_divergence_dt,max_number_density_drift` (`pinned`: the pinned
/// particle, −1 for none; `symbolic_reused` 0/1). Written at every output time and on failure.
struct PpeLog {
    csv: Option<Csv>,
    path: PathBuf,
}

impl PpeLog {
    fn new(out: &Path, isph: bool) -> Self {
        PpeLog {
            csv: isph.then(|| {
                Csv::new(&[
                    "step",
                    "t",
                    "unknowns",
                    "nonzeros",
                    "dirichlet",
                    "pinned",
                    "iterations",
                    "residual",
                    "symbolic_reused",
                    "max_divergence_dt",
                    "max_number_density_drift",
                ])
            }),
            path: out.join("ppe.csv"),
        }
    }

    fn record(&mut self, step: usize, t: f64, s: &ProjectionStep) {
        if let Some(csv) = self.csv.as_mut() {
            csv.row(&[
                step as f64,
                t,
                s.ppe.unknowns as f64,
                s.ppe.nonzeros as f64,
                s.ppe.dirichlet as f64,
                s.ppe.pinned.map_or(-1.0, |i| i as f64),
                s.solve.iterations as f64,
                s.solve.residual,
                s.solve.symbolic_reused as u8 as f64,
                s.max_divergence_dt,
                s.max_number_density_drift,
            ]);
        }
    }

    fn write(&self) -> Result<(), RunError> {
        match &self.csv {
            Some(csv) => csv.write(&self.path).map_err(io_err(&self.path)),
            None => Ok(()),
        }
    }
}

/// A run's state at a checkpoint: with it, [`resume`] continues the run to the same bits as
/// if it had not stopped (the wall times excepted).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RunState {
    /// The resolved scene.
    scene: Scene,
    /// Wall time of the time loop before the checkpoint \[s\].
    wall_seconds: f64,
    /// Wall time of each pass before the checkpoint.
    pass_times: PassTimes,
    /// The solver.
    solver: SolverState,
    /// The summary so far.
    summary: Summary,
    /// Index of the next output time in [`output_times`].
    next: usize,
    /// ParaView frames written so far (time, file).
    vtk_frames: Option<Vec<(f64, String)>>,
    /// `ppe.csv` so far (ISPH).
    ppe_log: Option<Csv>,
    /// The scene script's own state.
    script: Script,
}

/// The state of a scene script beyond what every run has.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
enum Script {
    /// A channel: its profile table.
    Channel {
        /// `profiles.csv` so far.
        profiles: Csv,
    },
    /// A die.
    Die(Box<DieState>),
}

/// The die script's loop state (the variables of [`run_die`]).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct DieState {
    controller: Option<VelocityController>,
    samples: Vec<DieSample>,
    steady_series: Vec<(f64, f64)>,
    next_sample: f64,
    inserted: usize,
    removed: usize,
    inserted_since: usize,
    max_particles: usize,
    last_sample_t: f64,
    swell_csv: Csv,
    history_csv: Csv,
}

/// What every run keeps besides its script's state, handed to and from the checkpoint.
struct Common<'a, K: Kernel, C: ConstitutiveLaw> {
    solver: &'a mut Sph<K, C, Lagged>,
    summary: &'a mut Summary,
    vtk: &'a mut Option<VtkSeries>,
    ppe_log: &'a mut PpeLog,
    next: &'a mut usize,
}

impl<K: Kernel, C: ConstitutiveLaw> Common<'_, K, C> {
    /// The checkpoint of the current state.
    fn capture(&self, scene: &Scene, clock: &LoopClock, script: Script) -> RunState {
        RunState {
            scene: scene.clone(),
            wall_seconds: clock.seconds(),
            pass_times: self.solver.pass_times.clone(),
            solver: self.solver.state(),
            summary: self.summary.clone(),
            next: *self.next,
            vtk_frames: self.vtk.as_ref().map(|v| v.frames().to_vec()),
            ppe_log: self.ppe_log.csv.clone(),
            script,
        }
    }

    /// Puts a checkpoint's state in place; returns the loop's wall time before it and the
    /// script's state.
    fn restore(&mut self, state: RunState, out: &Path) -> Result<(f64, Script), RunError> {
        let path = out.join(checkpoint::FILE);
        let inconsistent = |reason: String| {
            RunError::Resume(CheckpointError::Inconsistent {
                path: path.clone(),
                reason,
            })
        };
        self.solver
            .restore(state.solver)
            .map_err(|e| inconsistent(e.to_string()))?;
        self.solver.pass_times = state.pass_times;
        *self.summary = Summary {
            threads: rayon::current_num_threads(),
            ..state.summary
        };
        *self.next = state.next;
        match (self.vtk.as_mut(), state.vtk_frames) {
            (Some(_), Some(frames)) => *self.vtk = Some(VtkSeries::with_frames(out, frames)),
            (None, None) => {}
            _ => {
                return Err(inconsistent(
                    "ParaView frames do not match output.vtk".into(),
                ))
            }
        }
        if self.ppe_log.csv.is_some() != state.ppe_log.is_some() {
            return Err(inconsistent(
                "the PPE log does not match the solver kind".into(),
            ));
        }
        self.ppe_log.csv = state.ppe_log;
        Ok((state.wall_seconds, state.script))
    }
}

/// Writes `state` as the checkpoint of `out`.
fn write_checkpoint(out: &Path, state: &RunState) -> Result<(), RunError> {
    let path = out.join(checkpoint::FILE);
    checkpoint::write(&path, state).map_err(io_err(&path))
}

/// Removes the checkpoint of a run that ended normally.
fn remove_checkpoint(out: &Path) -> Result<(), RunError> {
    let path = out.join(checkpoint::FILE);
    match std::fs::remove_file(&path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(io_err(&path)(e)),
        _ => Ok(()),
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
    /// slab one die width wide centred on x = 0, mean over the last two windows \[kg/(m s)\].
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
    fn start(scene: &Scene, d: &Derived, particles: &Particles, pipeline: Vec<&str>) -> Summary {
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
            ppe: (scene.solver.kind == SolverKind::Isph).then(|| {
                PpeSummary::new(match scene.solver.ppe.method {
                    PpeMethod::Bicgstab => "bicgstab",
                    PpeMethod::Lu => "lu",
                })
            }),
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

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> RunError + '_ {
    move |source| RunError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Runs a validated scene, writing its outputs into `opts.out_dir`.
pub fn run(scene: &Scene, opts: &RunOptions) -> Result<Summary, RunError> {
    dispatch(scene, opts, None)
}

/// Continues the run whose checkpoint is in `opts.out_dir` (written by a run with
/// `opts.checkpoint_every`), to the same outputs, bit for bit, as the run would have written
/// without the interruption (`summary.json`'s wall times and thread count excepted; with
/// `solver.ppe.method = "lu"` the `symbolic_reused` flag of the first solve after the resume
/// reads 0, the symbolic factorisation being redone, not saved). Returns the scene and the
/// summary.
pub fn resume(opts: &RunOptions) -> Result<(Scene, Summary), RunError> {
    let path = opts.out_dir.join(checkpoint::FILE);
    let state: RunState = checkpoint::read(&path)?;
    state.scene.validate().map_err(|e| {
        RunError::Resume(CheckpointError::Inconsistent {
            path: path.clone(),
            reason: format!("its scene is invalid: {e}"),
        })
    })?;
    let scene = state.scene.clone();
    let summary = dispatch(&scene, opts, Some(state))?;
    Ok((scene, summary))
}

/// Runs `scene`, from rest or from a checkpoint's state.
fn dispatch(
    scene: &Scene,
    opts: &RunOptions,
    state: Option<RunState>,
) -> Result<Summary, RunError> {
    let law_so = scene.second_order_fluid();
    let newt = Newtonian {
        mu: scene.fluid.viscosity,
    };
    // Monomorphise the hot loops for the chosen kernel and law.
    macro_rules! go {
        ($k:expr) => {
            match (scene.is_die(), scene.fluid.model) {
                (false, Model::Newtonian) => run_channel(scene, $k, newt, opts, state),
                (false, Model::SecondOrder) => run_channel(scene, $k, law_so, opts, state),
                (true, Model::Newtonian) => run_die(scene, $k, newt, opts, state),
                (true, Model::SecondOrder) => run_die(scene, $k, law_so, opts, state),
            }
        };
    }
    match scene.resolution.kernel {
        KernelChoice::Quintic => go!(QuinticSpline),
        KernelChoice::Cubic => go!(CubicSpline),
        KernelChoice::WendlandC2 => go!(WendlandC2),
    }
}

/// The times at which outputs are written: the scene's, plus the final time (`t_end`, or
/// `t_max` for a run until steady), without repeats.
pub fn output_times(scene: &Scene) -> Vec<f64> {
    let mut t: Vec<f64> = scene.output.times.clone();
    let end = scene.time_limit();
    if t.last().is_none_or(|&l| l < end) {
        t.push(end);
    }
    t.dedup();
    t
}

/// A profile across the flow at x = `x_s`: one row `(y, vx, Txx, Tyy, Txy, N1)` per fluid
/// particle within half a spacing of the station (minimum image), sorted by y. `T = μA + ε`.
fn station_rows<K: Kernel, C: ConstitutiveLaw, R: crate::constitutive::RateScheme>(
    solver: &Sph<K, C, R>,
    mu: f64,
    x_s: f64,
    dx: f64,
) -> Vec<[f64; 6]> {
    let p = &solver.particles;
    let station = Vector2::new(x_s, 0.0);
    let idx = observe::station_particles(&p.x, &p.kind, 0.5 * dx, |x| {
        solver.domain.x_ij(x, station).x
    });
    idx.into_iter()
        .map(|i| {
            let l = solver.velocity_gradient_at(i);
            let t = (l + l.transpose()) * mu + solver.elastic_stress()[i];
            [
                p.x[i].y,
                p.v[i].x,
                t[(0, 0)],
                t[(1, 1)],
                t[(0, 1)],
                t[(0, 0)] - t[(1, 1)],
            ]
        })
        .collect()
}

/// Sampled across the channel at mid-length (x = L/2).
fn channel_profile<K: Kernel, C: ConstitutiveLaw, R: crate::constitutive::RateScheme>(
    solver: &Sph<K, C, R>,
    scene: &Scene,
    d: &Derived,
) -> Vec<[f64; 6]> {
    station_rows(
        solver,
        scene.fluid.viscosity,
        0.5 * scene.geometry.length,
        d.dx,
    )
}

fn run_channel<K: Kernel, C: ConstitutiveLaw>(
    scene: &Scene,
    kernel: K,
    law: C,
    opts: &RunOptions,
    resume: Option<RunState>,
) -> Result<Summary, RunError> {
    let d = scene.derived();
    let out = &opts.out_dir;
    std::fs::create_dir_all(out).map_err(io_err(out))?;

    // 1. Geometry: a channel periodic in x, walls at y = 0 and y = H.
    let domain = Domain::periodic_x(0.0, scene.geometry.length);
    // 2. Material: `law` (chosen by the caller from `[fluid]`).
    // 3. Particles: fluid at rest filling the channel, wall + dummy rows covering the support.
    let particles = channel_particles(scene, &d);
    // 4. Methods: WSPH with the lagged DA/Dt; neighbours by the cell list inside each step.
    let params = solver_params(scene, &d);
    let mut solver = new_solver(scene, kernel, law, params, domain, particles);
    // 5. Observers: mid-length profiles and ParaView frames at the output times.
    let mut profiles = Csv::new(&["t", "y", "vx", "txx", "tyy", "txy", "n1"]);
    let mut vtk = scene.output.vtk.then(|| VtkSeries::new(out));
    let times = output_times(scene);

    let h_w = scene.geometry.width;
    let rho = scene.fluid.density;
    let f = scene.forcing.body_force;
    let gamma_w = rho * f * h_w / (2.0 * scene.fluid.viscosity);
    let psi1 = if scene.fluid.model == Model::Newtonian {
        0.0
    } else {
        scene.fluid.psi1
    };
    let mut summary = Summary {
        channel: Some(ChannelResults {
            v_max_analytic: rho * f * h_w * h_w / (8.0 * scene.fluid.viscosity),
            centerline_velocity: 0.0,
            wall_txy_analytic: rho * f * h_w / 2.0,
            wall_n1_analytic: -2.0 * psi1 * gamma_w * gamma_w + 0.0,
            profile_error: f64::NAN,
        }),
        ..Summary::start(scene, &d, &solver.particles, solver.pipeline())
    };

    let bar = progress_bar(opts);

    // 6. Loop.
    let write_outputs = |solver: &mut Sph<K, C, Lagged>,
                         profiles: &mut Csv,
                         vtk: &mut Option<VtkSeries>,
                         summary: &mut Summary|
     -> Result<(), RunError> {
        solver
            .update_neighbours()
            .map_err(|e| RunError::Unstable(e.to_string(), Box::new(summary.clone())))?;
        let rows = channel_profile(solver, scene, &d);
        for r in &rows {
            profiles.row(&[solver.time, r[0], r[1], r[2], r[3], r[4], r[5]]);
        }
        let v_c = rows.iter().map(|r| r[1]).fold(f64::NEG_INFINITY, f64::max);
        summary.centerline_velocity = v_c;
        if let Some(c) = summary.channel.as_mut() {
            c.centerline_velocity = v_c;
            c.profile_error = crate::analytic::poiseuille_profile_error(
                rows.iter().map(|r| (r[0], r[1])),
                solver.time,
                scene.forcing.body_force,
                scene.fluid.viscosity / rho,
                h_w,
            );
        }
        let path = out.join("profiles.csv");
        profiles.write(&path).map_err(io_err(&path))?;
        if let Some(vtk) = vtk.as_mut() {
            write_frame(solver, scene.fluid.viscosity, vtk, out)?;
        }
        Ok(())
    };
    let write_summary = |s: &Summary| write_summary(out, s);

    let mut ppe_log = PpeLog::new(out, scene.solver.kind == SolverKind::Isph);
    let mut next = 0;
    let clock = match resume {
        Some(state) => {
            let mut common = Common {
                solver: &mut solver,
                summary: &mut summary,
                vtk: &mut vtk,
                ppe_log: &mut ppe_log,
                next: &mut next,
            };
            let (before, script) = common.restore(state, out)?;
            let Script::Channel { profiles: p } = script else {
                return Err(RunError::Resume(CheckpointError::Inconsistent {
                    path: out.join(checkpoint::FILE),
                    reason: "a die's state for a channel scene".into(),
                }));
            };
            profiles = p;
            LoopClock::new(before)
        }
        None => {
            // The profile table exists from the start, so an early instability still leaves
            // its header.
            let profiles_path = out.join("profiles.csv");
            profiles
                .write(&profiles_path)
                .map_err(io_err(&profiles_path))?;
            if times.first() == Some(&0.0) {
                write_outputs(&mut solver, &mut profiles, &mut vtk, &mut summary)?;
                next = 1;
            }
            LoopClock::new(0.0)
        }
    };
    let mut schedule = checkpoint::Schedule::new(opts.checkpoint_every);
    while next < times.len() {
        let target = times[next];
        let (dt, remaining, stepped) =
            step_towards(&mut solver, target, d.dt, &mut summary, &mut ppe_log);
        if let Err(e) = stepped {
            summary.status = "unstable".into();
            summary.message = Some(e.to_string());
            summary.failure = Some(Failure::of(&e));
            stop_clock(&clock, &mut summary, &solver.pass_times);
            write_summary(&summary)?;
            ppe_log.write()?;
            if let Some(b) = &bar {
                b.abandon();
            }
            return Err(RunError::Unstable(e.to_string(), Box::new(summary)));
        }
        if dt == remaining {
            solver.time = target;
            write_outputs(&mut solver, &mut profiles, &mut vtk, &mut summary)?;
            ppe_log.write()?;
            next += 1;
        }
        if let Some(b) = &bar {
            b.set_position((1000.0 * solver.time / scene.time_limit()) as u64);
            b.set_message(format!("t = {:.4e} s, step {}", solver.time, solver.steps));
        }
        if schedule.due() && next < times.len() {
            let common = Common {
                solver: &mut solver,
                summary: &mut summary,
                vtk: &mut vtk,
                ppe_log: &mut ppe_log,
                next: &mut next,
            };
            let script = Script::Channel {
                profiles: profiles.clone(),
            };
            write_checkpoint(out, &common.capture(scene, &clock, script))?;
            schedule.done();
        }
    }
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    stop_clock(&clock, &mut summary, &solver.pass_times);
    write_summary(&summary)?;
    ppe_log.write()?;
    remove_checkpoint(out)?;
    Ok(summary)
}

/// Solver parameters from a validated scene and its derived numbers (channel: no free surface, no
/// open boundaries).
fn solver_params(scene: &Scene, d: &Derived) -> SphParams {
    let die = scene.is_die();
    SphParams {
        h: d.h,
        c: d.sound_speed,
        rho0: scene.fluid.density,
        p0: scene.solver.p0,
        body_force: Vector2::new(scene.initial_body_force(), 0.0),
        xsph_epsilon: scene.solver.xsph_epsilon,
        wall_velocity: scene.solver.wall_velocity,
        case: scene.solver.stress_divergence,
        max_density_deviation: scene.solver.max_density_deviation,
        deviatoric_gradient: scene.solver.deviatoric_gradient,
        body_force_x_max: if die {
            scene.geometry.length
        } else {
            f64::INFINITY
        },
        free_surface: die.then_some(crate::free_surface::DEFAULT_THRESHOLD),
        pressure_gradient: scene.solver.pressure_gradient,
        wall_pressure: scene.solver.wall_pressure,
        surface_pressure: scene.solver.surface_pressure,
        open: die.then(|| OpenBoundary {
            inlet_x: 0.0,
            buffer_length: scene.inflow_columns() as f64 * d.dx,
            probe_distance: scene.profile_station_x(),
            outlet_x: scene.geometry.length + scene.geometry.outflow_length,
            width: scene.geometry.width,
            slab: (
                scene.profile_station_x() - d.support_radius,
                scene.profile_station_x() + d.support_radius,
            ),
            profile: scene.solver.inflow,
        }),
        psi1_treatment: scene.solver.psi1_treatment,
    }
}

/// A channel scene's particles at rest: fluid filling the channel, wall + dummy rows covering the
/// support.
fn channel_particles(scene: &Scene, d: &Derived) -> Particles {
    let r = &scene.resolution;
    Particles::channel(r.nx, r.ny, d.dx, d.dy, d.wall_layers, scene.fluid.density)
}

/// A die scene's particles at rest: fluid filling the die, the inflow buffer, wall + dummy rows.
fn die_particles(scene: &Scene, d: &Derived) -> Particles {
    let r = &scene.resolution;
    let rho = scene.fluid.density;
    Particles::die(
        r.nx,
        r.ny,
        scene.inflow_columns(),
        d.dx,
        d.dy,
        d.wall_layers,
        rho,
    )
}

/// The solver of a scene: WSPH, or ISPH with the projection and its pressure solver.
fn new_solver<K: Kernel, C: ConstitutiveLaw>(
    scene: &Scene,
    kernel: K,
    law: C,
    params: SphParams,
    domain: Domain,
    particles: Particles,
) -> Sph<K, C, Lagged> {
    let solver = Sph::new(kernel, law, Lagged, params, domain, particles);
    match scene.solver.kind {
        SolverKind::Wsph => solver,
        SolverKind::Isph => {
            let ppe = &scene.solver.ppe;
            let pressure: Box<dyn PressureSolver> = match ppe.method {
                PpeMethod::Bicgstab => Box::new(Bicgstab {
                    tolerance: ppe.tolerance,
                    max_iterations: ppe.max_iterations,
                }),
                PpeMethod::Lu => Box::new(SparseLu::default()),
            };
            solver.with_projection(Projection::new(pressure, ppe.volume_tolerance))
        }
    }
}

/// The solver a run of `scene` starts from (particles at rest, t = 0, the initial body force),
/// with the kernel and law chosen by the caller (a scene names them at run time; a run
/// dispatches on them once): for tests and benchmarks of single steps. The run's controller and
/// observers are not part of it.
pub fn scene_solver<K: Kernel, C: ConstitutiveLaw>(
    scene: &Scene,
    kernel: K,
    law: C,
) -> Sph<K, C, Lagged> {
    let d = scene.derived();
    let (domain, particles) = if scene.is_die() {
        (Domain::open(), die_particles(scene, &d))
    } else {
        let domain = Domain::periodic_x(0.0, scene.geometry.length);
        (domain, channel_particles(scene, &d))
    };
    let params = solver_params(scene, &d);
    new_solver(scene, kernel, law, params, domain, particles)
}

/// The PPE the ISPH solver of `scene` assembles at step `steps` from rest, with the quintic
/// kernel and a Newtonian law
/// of the scene's viscosity: real matrices for the solver tests and benchmarks. The scene's
/// `solver.kind` is taken as `"isph"`.
pub fn sample_ppe(
    scene: &Scene,
    steps: usize,
) -> Result<crate::ppe::PpeSystem, crate::solver::Instability> {
    let mut scene = scene.clone();
    scene.solver.kind = SolverKind::Isph;
    let d = scene.derived();
    let law = Newtonian {
        mu: scene.fluid.viscosity,
    };
    let mut s = scene_solver(&scene, QuinticSpline, law);
    for _ in 0..steps {
        s.step(d.dt)?;
    }
    Ok(s.projection().expect("ISPH").system().clone())
}

/// One step towards the output time `target`: the nominal `dt`, or the remainder when that
/// lands on `target` (so output times are met exactly), with the run's counters copied into
/// `summary`. Returns the step taken, the time that remained before it, and the step's result.
fn step_towards<K: Kernel, C: ConstitutiveLaw>(
    solver: &mut Sph<K, C, Lagged>,
    target: f64,
    dt_nominal: f64,
    summary: &mut Summary,
    log: &mut PpeLog,
) -> (f64, f64, Result<(), crate::solver::Instability>) {
    let remaining = target - solver.time;
    let dt = if remaining <= dt_nominal * (1.0 + 1e-9) {
        remaining
    } else {
        dt_nominal
    };
    let stepped = solver.step(dt);
    if let (Ok(()), Some(step)) = (&stepped, solver.last_projection()) {
        if let Some(ppe) = summary.ppe.as_mut() {
            ppe.add(&step);
        }
        log.record(solver.steps, solver.time, &step);
    }
    summary.max_density_deviation = solver.max_density_deviation_seen();
    summary.steps = solver.steps;
    summary.t_end = solver.time;
    summary.pair_visits = solver.pair_visits;
    (dt, remaining, stepped)
}

/// A progress bar on stderr when asked for and stderr is a terminal.
fn progress_bar(opts: &RunOptions) -> Option<indicatif::ProgressBar> {
    (opts.progress && std::io::stderr().is_terminal()).then(|| {
        let b = indicatif::ProgressBar::new(1000);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} [{bar:40}] {percent:>3}% {msg} ETA {eta}",
            )
            .expect("template")
            .progress_chars("=> "),
        );
        b
    })
}

/// The per-particle output fields of the current state: the total extra stress
/// `T = μA + ε` and the kind code (0 fluid, 1 wall, 2 dummy, 3 inflow buffer, 4 free-surface
/// fluid).
fn output_fields<K: Kernel, C: ConstitutiveLaw>(
    solver: &Sph<K, C, Lagged>,
    mu: f64,
) -> (Vec<Matrix2<f64>>, Vec<u8>) {
    let p = &solver.particles;
    let stress: Vec<Matrix2<f64>> = (0..p.len())
        .map(|i| {
            let l = solver.velocity_gradient_at(i);
            (l + l.transpose()) * mu + solver.elastic_stress()[i]
        })
        .collect();
    let kind: Vec<u8> = p
        .kind
        .iter()
        .zip(solver.surface())
        .map(|(k, &s)| if s { 4 } else { *k as u8 })
        .collect();
    (stress, kind)
}

/// One ParaView frame of the current state (fields of [`output_fields`]).
fn write_frame<K: Kernel, C: ConstitutiveLaw>(
    solver: &Sph<K, C, Lagged>,
    mu: f64,
    vtk: &mut VtkSeries,
    out: &Path,
) -> Result<(), RunError> {
    let p = &solver.particles;
    let (stress, kind) = output_fields(solver, mu);
    let frame = Frame {
        x: &p.x,
        v: &p.v,
        rho: &p.rho,
        p: &p.p,
        stress: &stress,
        kind: &kind,
    };
    vtk.write(solver.time, &frame)
        .map_err(io_err(&out.join("particles.pvd")))
}

/// `particles.csv`: the current state, one row per particle,
/// `x,y [m], kind [code of output_fields], vx,vy [m/s], rho [kg/m³], p, txx, tyy, txy [Pa]`
/// (T the total extra stress). Written at the end of a die run, or at its unstable stop.
fn write_particles<K: Kernel, C: ConstitutiveLaw>(
    solver: &Sph<K, C, Lagged>,
    mu: f64,
    out: &Path,
) -> Result<(), RunError> {
    let p = &solver.particles;
    let (stress, kind) = output_fields(solver, mu);
    let mut csv = Csv::new(&[
        "x", "y", "kind", "vx", "vy", "rho", "p", "txx", "tyy", "txy",
    ]);
    for i in 0..p.len() {
        let t = &stress[i];
        csv.row(&[
            p.x[i].x,
            p.x[i].y,
            f64::from(kind[i]),
            p.v[i].x,
            p.v[i].y,
            p.rho[i],
            p.p[i],
            t[(0, 0)],
            t[(1, 1)],
            t[(0, 1)],
        ]);
    }
    let path = out.join("particles.csv");
    csv.write(&path).map_err(io_err(&path))
}

fn write_summary(out: &Path, s: &Summary) -> Result<(), RunError> {
    let path = out.join("summary.json");
    let text = serde_json::to_string_pretty(s).expect("summary serialises");
    write_atomic(&path, text.as_bytes()).map_err(io_err(&path))
}

/// One sample of the die time series (`history.csv`). NaN: not measurable at that time.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct DieSample {
    t: f64,
    force: f64,
    #[serde(with = "nan_as_null")]
    v_c: f64,
    #[serde(with = "nan_as_null")]
    mean: f64,
    #[serde(with = "nan_as_null")]
    flux_in: f64,
    #[serde(with = "nan_as_null")]
    flux_out: f64,
    #[serde(with = "nan_as_null")]
    inserted_rate: f64,
    moving: usize,
    /// Swell ratio at each station (`None`: no extrudate there yet).
    ratios: Vec<Option<f64>>,
}

/// The die-swell script (thesis §4.4, physics.md §6.1).
fn run_die<K: Kernel, C: ConstitutiveLaw>(
    scene: &Scene,
    kernel: K,
    law: C,
    opts: &RunOptions,
    resume: Option<RunState>,
) -> Result<Summary, RunError> {
    let d = scene.derived();
    let out = &opts.out_dir;
    std::fs::create_dir_all(out).map_err(io_err(out))?;
    let g = &scene.geometry;
    let (h_die, exit) = (g.width, g.length);
    let ny = scene.resolution.ny;

    // 1. Geometry: an open domain; walls at y = 0 and y = H over the die and the inflow buffer,
    //    exit at x = L, outflow limit at x = L + outflow_length.
    let domain = Domain::open();
    // 2. Material: `law` (chosen by the caller from `[fluid]`).
    // 3. Particles: fluid at rest filling the die, the inflow buffer, wall + dummy rows.
    let particles = die_particles(scene, &d);
    let (fluid, wall, dummy) = particles.counts();
    // 4. Methods: WSPH (Case per scene, lagged DA/Dt), free-surface detection with the
    //    zero-pressure mirror, inflow buffer and outflow removal, body force inside the die.
    let params = solver_params(scene, &d);
    let mut solver = new_solver(scene, kernel, law, params, domain, particles);
    // 5. Observers: swell stations, centreline velocity and profiles at the profile station,
    //    inlet and exit mass fluxes, the free-surface profile; the start-up controller.
    let stations = scene.swell_stations_x();
    let x_profile = scene.profile_station_x();
    let o = &scene.observers;
    let nu = scene.fluid.viscosity / scene.fluid.density;
    let tau = h_die * h_die / (std::f64::consts::PI.powi(2) * nu);
    let mut controller = (scene.forcing.target_velocity > 0.0).then(|| {
        VelocityController::new(
            scene.initial_body_force(),
            scene.forcing.target_velocity,
            scene.forcing.controller_gain,
            scene.forcing.controller_tolerance,
            tau,
        )
    });
    let measure_vc = |s: &Sph<K, C, Lagged>| {
        let p = &s.particles;
        observe::centerline_velocity(
            &p.x,
            &p.v,
            &p.kind,
            (x_profile, 0.5 * h_die),
            (1.5 * d.dx, 0.75 * d.dy),
        )
    };
    let measure_swell = |s: &Sph<K, C, Lagged>| -> Vec<Option<f64>> {
        let p = &s.particles;
        stations
            .iter()
            .map(|&x_s| observe::swell_ratio(&p.x, &p.kind, x_s, d.dx, ny, h_die))
            .collect()
    };
    let mut swell_csv = Csv::new(&["t", "x", "ratio", "mean"]);
    let mut history_csv = Csv::new(&[
        "t",
        "body_force",
        "centerline_velocity",
        "mean_swell",
        "mass_flux_inlet",
        "mass_flux_exit",
        "mass_flux_inserted",
        "moving_particles",
    ]);
    let mut vtk = scene.output.vtk.then(|| VtkSeries::new(out));
    let times = output_times(scene);

    let mut summary = Summary {
        die: Some(DieResults {
            body_force: scene.initial_body_force(),
            target_velocity: scene.forcing.target_velocity,
            controller_locked_at: None,
            steady: false,
            steady_at: None,
            swell_change: None,
            mass_flux_inlet: 0.0,
            mass_flux_exit: 0.0,
            mass_flux_inserted: 0.0,
            inserted: 0,
            removed: 0,
            moving_particles: fluid,
            max_particles: fluid + wall + dummy,
        }),
        ..Summary::start(scene, &d, &solver.particles, solver.pipeline())
    };
    let bar = progress_bar(opts);

    // Outputs that grow during the run are rewritten at every output time and on failure, so an
    // unstable run keeps what it had.
    let write_series = |swell: &Csv, history: &Csv| -> Result<(), RunError> {
        for (name, csv) in [("swell.csv", swell), ("history.csv", history)] {
            let path = out.join(name);
            csv.write(&path).map_err(io_err(&path))?;
        }
        Ok(())
    };
    // The state files (`station.csv`, `surface.csv`, `particles.csv`) of the current particles;
    // the neighbour lists must be current. Written at the end and at an unstable stop.
    let write_state = |solver: &Sph<K, C, Lagged>| -> Result<(), RunError> {
        let mut station = Csv::new(&["y", "vx", "txx", "tyy", "txy", "n1"]);
        for r in station_rows(solver, scene.fluid.viscosity, x_profile, d.dx) {
            station.row(&r);
        }
        let path = out.join("station.csv");
        station.write(&path).map_err(io_err(&path))?;
        let p = &solver.particles;
        let mut surface = Csv::new(&["x", "y_top", "y_bottom"]);
        for r in
            observe::surface_profile(&p.x, solver.surface(), exit, exit + g.outflow_length, d.dx)
        {
            surface.row(&r);
        }
        let path = out.join("surface.csv");
        surface.write(&path).map_err(io_err(&path))?;
        write_particles(solver, scene.fluid.viscosity, out)
    };
    let write_final = |solver: &mut Sph<K, C, Lagged>, summary: &Summary| -> Result<(), RunError> {
        solver
            .update_neighbours()
            .map_err(|e| RunError::Unstable(e.to_string(), Box::new(summary.clone())))?;
        write_state(solver)
    };

    // 6. Loop: step, control, sample, write at output times, stop when steady (t_end = 0).
    let mut ppe_log = PpeLog::new(out, scene.solver.kind == SolverKind::Isph);
    let mut next = 0;
    let until_steady = scene.time.t_end == 0.0;
    let mut samples: Vec<DieSample> = Vec::new();
    let mut steady_series: Vec<(f64, f64)> = Vec::new();
    let mut next_sample = o.sample_interval;
    let (mut inserted, mut removed, mut inserted_since) = (0usize, 0usize, 0usize);
    let mass = scene.fluid.density * d.dx * d.dy;
    let mut max_particles = solver.particles.len();
    let mut last_sample_t = 0.0;
    let mut stop = false;
    let clock = match resume {
        Some(state) => {
            let mut common = Common {
                solver: &mut solver,
                summary: &mut summary,
                vtk: &mut vtk,
                ppe_log: &mut ppe_log,
                next: &mut next,
            };
            let (before, script) = common.restore(state, out)?;
            let Script::Die(s) = script else {
                return Err(RunError::Resume(CheckpointError::Inconsistent {
                    path: out.join(checkpoint::FILE),
                    reason: "a channel's state for a die scene".into(),
                }));
            };
            let s = *s;
            controller = s.controller;
            samples = s.samples;
            steady_series = s.steady_series;
            next_sample = s.next_sample;
            (inserted, removed, inserted_since) = (s.inserted, s.removed, s.inserted_since);
            max_particles = s.max_particles;
            last_sample_t = s.last_sample_t;
            (swell_csv, history_csv) = (s.swell_csv, s.history_csv);
            LoopClock::new(before)
        }
        None => {
            write_series(&swell_csv, &history_csv)?;
            if times.first() == Some(&0.0) {
                if let Some(vtk) = vtk.as_mut() {
                    solver.update_neighbours().map_err(|e| {
                        RunError::Unstable(e.to_string(), Box::new(summary.clone()))
                    })?;
                    write_frame(&solver, scene.fluid.viscosity, vtk, out)?;
                }
                next = 1;
            }
            LoopClock::new(0.0)
        }
    };
    let mut schedule = checkpoint::Schedule::new(opts.checkpoint_every);
    while next < times.len() && !stop {
        let target = times[next];
        let (dt, remaining, stepped) =
            step_towards(&mut solver, target, d.dt, &mut summary, &mut ppe_log);
        if let Err(e) = stepped {
            summary.status = "unstable".into();
            summary.message = Some(e.to_string());
            summary.failure = Some(Failure::of(&e));
            stop_clock(&clock, &mut summary, &solver.pass_times);
            write_series(&swell_csv, &history_csv)?;
            write_summary(out, &summary)?;
            ppe_log.write()?;
            // The failing state as a last frame and as the state files, for diagnosis.
            if solver.update_neighbours().is_ok() {
                if let Some(vtk) = vtk.as_mut() {
                    write_frame(&solver, scene.fluid.viscosity, vtk, out)?;
                }
                write_state(&solver)?;
            }
            if let Some(b) = &bar {
                b.abandon();
            }
            return Err(RunError::Unstable(e.to_string(), Box::new(summary)));
        }
        let info = solver.open_info();
        inserted += info.converted;
        inserted_since += info.converted;
        removed += info.removed;
        max_particles = max_particles.max(solver.particles.len());
        // `None` when the station box is empty (a disordered flow): the controller then skips
        // the step and the sample records NaN, which the averages leave out.
        let v_c = measure_vc(&solver);
        if let (Some(c), Some(v_c)) = (controller.as_mut(), v_c) {
            // Locking waits for the extrudate to reach the outflow limit: the exit flow, and
            // with it the die's centreline velocity, changes as the extrudate forms (measured:
            // +2.5 % after a lock at 5 ms).
            solver.params.body_force.x = c.update(solver.time, dt, v_c, removed > 0);
        }
        if solver.time >= next_sample * (1.0 - 1e-12) {
            next_sample += o.sample_interval;
            let ratios = measure_swell(&solver);
            let found: Vec<f64> = ratios.iter().flatten().copied().collect();
            let mean = if found.len() == ratios.len() {
                found.iter().sum::<f64>() / found.len() as f64
            } else {
                f64::NAN
            };
            for (x_s, r) in stations.iter().zip(&ratios) {
                if let Some(r) = r {
                    swell_csv.row(&[solver.time, *x_s, *r, mean]);
                }
            }
            let (p, vt) = (&solver.particles, solver.transport_velocity());
            // Slabs one die width wide, centred on the inlet and on the exit.
            let w = h_die;
            let sample = DieSample {
                t: solver.time,
                force: solver.params.body_force.x,
                v_c: v_c.unwrap_or(f64::NAN),
                mean,
                // Mass moves with the transport (XSPH) velocity, not with v.
                flux_in: observe::slab_mass_flux(&p.x, vt, &p.mass, &p.kind, 0.0, w),
                flux_out: observe::slab_mass_flux(&p.x, vt, &p.mass, &p.kind, exit, w),
                inserted_rate: inserted_since as f64 * mass / (solver.time - last_sample_t),
                moving: p.count(Kind::Fluid) + p.count(Kind::Inflow),
                ratios,
            };
            inserted_since = 0;
            last_sample_t = solver.time;
            history_csv.row(&[
                sample.t,
                sample.force,
                sample.v_c,
                sample.mean,
                sample.flux_in,
                sample.flux_out,
                sample.inserted_rate,
                sample.moving as f64,
            ]);
            samples.push(sample);
            if samples.len().is_multiple_of(20) {
                write_series(&swell_csv, &history_csv)?;
            }
            // Steady-state series: only once the force is fixed and the start-up front has left.
            let force_fixed = controller.as_ref().is_none_or(|c| c.locked().is_some());
            if force_fixed && removed > 0 && mean.is_finite() {
                steady_series.push((solver.time, mean));
                let change = observe::relative_change(&steady_series, o.steady_window);
                let die = summary.die.as_mut().expect("die results");
                die.swell_change = change;
                if change.is_some_and(|c| c < o.steady_tolerance) && die.steady_at.is_none() {
                    die.steady = true;
                    die.steady_at = Some(solver.time);
                    stop = until_steady;
                }
            }
        }
        let at_output = dt == remaining;
        if at_output || stop {
            if at_output {
                solver.time = target;
                next += 1;
            }
            if let Some(vtk) = vtk.as_mut() {
                solver
                    .update_neighbours()
                    .map_err(|e| RunError::Unstable(e.to_string(), Box::new(summary.clone())))?;
                write_frame(&solver, scene.fluid.viscosity, vtk, out)?;
            }
            write_series(&swell_csv, &history_csv)?;
            ppe_log.write()?;
        }
        if let Some(b) = &bar {
            let last = samples.last();
            b.set_position((1000.0 * solver.time / scene.time_limit()) as u64);
            b.set_message(format!(
                "t = {:.4e} s, v_c = {:.3} m/s, swell {:.4}",
                solver.time,
                last.map_or(0.0, |s| s.v_c),
                last.map_or(f64::NAN, |s| s.mean),
            ));
        }
        if schedule.due() && next < times.len() && !stop {
            let common = Common {
                solver: &mut solver,
                summary: &mut summary,
                vtk: &mut vtk,
                ppe_log: &mut ppe_log,
                next: &mut next,
            };
            let script = Script::Die(Box::new(DieState {
                controller: controller.clone(),
                samples: samples.clone(),
                steady_series: steady_series.clone(),
                next_sample,
                inserted,
                removed,
                inserted_since,
                max_particles,
                last_sample_t,
                swell_csv: swell_csv.clone(),
                history_csv: history_csv.clone(),
            }));
            write_checkpoint(out, &common.capture(scene, &clock, script))?;
            schedule.done();
        }
    }
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    stop_clock(&clock, &mut summary, &solver.pass_times);
    write_final(&mut solver, &summary)?;
    // Results: averages over the last steady window.
    let t_now = solver.time;
    // Mean over the samples of the last `windows` steady windows, leaving out missing values
    // (NaN: an empty station box, a station the extrudate has not reached).
    let mean_over = |windows: f64, f: &dyn Fn(&DieSample) -> f64| {
        let (sum, n) = samples
            .iter()
            .filter(|s| s.t > t_now - windows * o.steady_window)
            .map(f)
            .filter(|v| v.is_finite())
            .fold((0.0, 0usize), |(a, n), v| (a + v, n + 1));
        if n == 0 {
            f64::NAN
        } else {
            sum / n as f64
        }
    };
    let ratio: Vec<f64> = (0..stations.len())
        .map(|k| mean_over(1.0, &|s| s.ratios[k].unwrap_or(f64::NAN)))
        .collect();
    let mean = ratio.iter().sum::<f64>() / ratio.len() as f64;
    // The station box holds a few particles, so the instantaneous value is noisy (±4 % measured):
    // report its mean over the last window.
    summary.centerline_velocity = mean_over(1.0, &|s| s.v_c);
    summary.swell_ratio = Some(SwellRatios {
        x: stations.clone(),
        ratio,
        mean,
    });
    {
        let die = summary.die.as_mut().expect("die results");
        die.body_force = solver.params.body_force.x;
        die.controller_locked_at = controller.as_ref().and_then(|c| c.locked().map(|l| l.1));
        // Fluxes: over both windows of the steady test (a slab's reading scatters by about 5 %
        // from sample to sample: particles enter and leave it one by one).
        die.mass_flux_inlet = mean_over(2.0, &|s| s.flux_in);
        die.mass_flux_exit = mean_over(2.0, &|s| s.flux_out);
        die.mass_flux_inserted = mean_over(2.0, &|s| s.inserted_rate);
        die.inserted = inserted;
        die.removed = removed;
        die.moving_particles =
            solver.particles.count(Kind::Fluid) + solver.particles.count(Kind::Inflow);
        die.max_particles = max_particles;
        if until_steady && !die.steady {
            summary.status = "not-steady".into();
            summary.message = Some(format!(
                "not steady by time.t_max = {} s (last change of the mean swell: {:?})",
                scene.time.t_max, die.swell_change
            ));
        }
    }
    write_series(&swell_csv, &history_csv)?;
    write_summary(out, &summary)?;
    ppe_log.write()?;
    remove_checkpoint(out)?;
    Ok(summary)
}

//! The time loop of a run, written once for every scene family: step towards the next output
//! time, let the scene's case measure and control, write outputs at the output times, stop when
//! the case says the flow is steady, record a failure, write checkpoints on their wall-clock
//! schedule, show progress. What differs between scene families is a [`Case`].

use super::options::RunOptions;
use super::outputs::{write_frame, write_summary};
use super::summary::{io_err, Failure, HelmholtzSummary, PassSeconds, RunError, Summary};
use crate::checkpoint::{self, CheckpointError};
use crate::fluid::FluidModel;
use crate::kernel::Kernel;
use crate::output::{Csv, VtkSeries};
use crate::scene::{Scene, SolverKind};
use crate::solver::{PassTimes, ProjectionStep, SolverState, Sph};
use serde::{de::DeserializeOwned, Deserialize, Serialize};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A scene family's part of a run: its observers, outputs and results. The loop calls it at
/// fixed points ([`drive`]); the solver, the summary, the ParaView series, the PPE log, the output
/// times and the checkpoints are the loop's.
pub(super) trait Case<K: Kernel, M: FluidModel> {
    /// The case's own loop state, saved in checkpoints.
    type Saved: Serialize + DeserializeOwned;

    /// A fresh run, before the first step: the outputs that exist from the start (headers), so
    /// that an early instability still leaves them.
    fn begin(&mut self) -> Result<(), RunError>;

    /// Whether [`Case::output`] reads the neighbour lists (the loop then brings them up to date).
    fn output_needs_neighbours(&self) -> bool;

    /// After every step that succeeded (`dt` the step taken): measurements, control. Returns
    /// `true` when the run should stop here (steady). Default: nothing, never stop.
    fn after_step(
        &mut self,
        _solver: &mut Sph<K, M>,
        _dt: f64,
        _summary: &mut Summary,
    ) -> Result<bool, RunError> {
        Ok(false)
    }

    /// The case's outputs at an output time (and at a steady stop).
    fn output(&mut self, solver: &Sph<K, M>, summary: &mut Summary) -> Result<(), RunError>;

    /// The progress bar's message.
    fn progress(&self, solver: &Sph<K, M>) -> String;

    /// After a failed step, with the failure recorded in the summary: what the case keeps of the
    /// failing state for diagnosis. Default: nothing beyond what the loop writes.
    fn failed(
        &mut self,
        _solver: &mut Sph<K, M>,
        _vtk: &mut Option<VtkSeries>,
    ) -> Result<(), RunError> {
        Ok(())
    }

    /// At the end of a run that did not fail: the final outputs and the results in the summary.
    /// Default: nothing beyond what the loop writes.
    fn finish(&mut self, _solver: &mut Sph<K, M>, _summary: &mut Summary) -> Result<(), RunError> {
        Ok(())
    }

    /// The case's loop state for a checkpoint.
    fn save(&self) -> Self::Saved;

    /// Continues from a checkpoint's case state.
    fn load(&mut self, saved: Self::Saved);
}

/// Runs `solver` through the output times of `scene` with `case`, from rest or (`resume`) from the
/// checkpoint in `opts.out_dir`. `summary` is the run's summary at its start.
pub(super) fn drive<K: Kernel, M: FluidModel, C: Case<K, M>>(
    scene: &Scene,
    opts: &RunOptions,
    mut solver: Sph<K, M>,
    mut case: C,
    mut summary: Summary,
    resume: bool,
) -> Result<Summary, RunError> {
    let out = &opts.out_dir;
    std::fs::create_dir_all(out).map_err(io_err(out))?;
    let d = scene.derived();
    let mu = scene.fluid.viscosity;
    let times = output_times(scene);
    let mut vtk = scene.output.vtk.then(|| VtkSeries::new(out));
    let mut ppe_log = PpeLog::new(out, scene.solver.kind == SolverKind::Isph);
    let bar = progress_bar(opts);
    let mut progress_lines = ProgressLines::new(opts, bar.is_none());
    if solver.helmholtz_velocity_step() && summary.helmholtz.is_none() {
        summary.helmholtz = Some(HelmholtzSummary::new(scene.solver.helmholtz_method));
    }
    let mut next = 0;
    let clock = if resume {
        let (clock, at) = restore(
            out,
            &mut solver,
            &mut case,
            &mut summary,
            &mut vtk,
            &mut ppe_log,
        )?;
        next = at;
        clock
    } else {
        case.begin()?;
        if times.first() == Some(&0.0) {
            outputs(&mut solver, &mut case, &mut summary, &mut vtk, out, mu)?;
            next = 1;
        }
        LoopClock::new(0.0)
    };
    let mut schedule = checkpoint::Schedule::new(opts.checkpoint_every);
    let mut stop = false;
    while next < times.len() && !stop {
        let target = times[next];
        let (dt, remaining, stepped) =
            step_towards(&mut solver, target, d.dt, &mut summary, &mut ppe_log);
        if let Err(e) = stepped {
            summary.status = "unstable".into();
            summary.message = Some(e.to_string());
            summary.failure = Some(Failure::of(&e));
            stop_clock(&clock, &mut summary, &solver.pass_times);
            write_summary(out, &summary)?;
            ppe_log.write()?;
            case.failed(&mut solver, &mut vtk)?;
            if let Some(b) = &bar {
                b.abandon();
            }
            return Err(RunError::Unstable(e.to_string(), Box::new(summary)));
        }
        stop = case.after_step(&mut solver, dt, &mut summary)?;
        let at_output = dt == remaining;
        if at_output || stop {
            if at_output {
                solver.time = target;
                next += 1;
            }
            outputs(&mut solver, &mut case, &mut summary, &mut vtk, out, mu)?;
            ppe_log.write()?;
        }
        if let Some(b) = &bar {
            b.set_position((1000.0 * solver.time / scene.time_limit()) as u64);
            b.set_message(case.progress(&solver));
        }
        progress_lines.tick(&clock, solver.time, scene.time_limit(), || {
            case.progress(&solver)
        });
        if schedule.due() && next < times.len() && !stop {
            let state = RunState {
                scene: scene.clone(),
                wall_seconds: clock.seconds(),
                pass_times: solver.pass_times.clone(),
                solver: solver.state(),
                summary: summary.clone(),
                next,
                vtk_frames: vtk.as_ref().map(|v| v.frames().to_vec()),
                ppe_log: ppe_log.csv.clone(),
                case: case.save(),
            };
            write_checkpoint(out, &state)?;
            schedule.done();
        }
    }
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    stop_clock(&clock, &mut summary, &solver.pass_times);
    case.finish(&mut solver, &mut summary)?;
    write_summary(out, &summary)?;
    ppe_log.write()?;
    remove_checkpoint(out)?;
    Ok(summary)
}

/// The wall clock of a time loop, counting the time before a checkpoint it continues from.
pub(super) struct LoopClock {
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
pub(super) struct PpeLog {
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
#[serde(bound(
    serialize = "S: Serialize, C: Serialize",
    deserialize = "S: DeserializeOwned, C: DeserializeOwned"
))]
pub(super) struct RunState<S, C> {
    /// The resolved scene.
    scene: Scene,
    /// Wall time of the time loop before the checkpoint \[s\].
    wall_seconds: f64,
    /// Wall time of each pass before the checkpoint.
    pass_times: PassTimes,
    /// The solver.
    solver: SolverState<S>,
    /// The summary so far.
    summary: Summary,
    /// Index of the next output time in [`output_times`].
    next: usize,
    /// ParaView frames written so far (time, file).
    vtk_frames: Option<Vec<(f64, String)>>,
    /// `ppe.csv` so far (ISPH).
    ppe_log: Option<Csv>,
    /// The scene case's own state ([`Case::Saved`]).
    case: C,
}

/// Puts the checkpoint of `out` in place: the solver's state, the pass timers, the summary so far
/// (with this run's thread count), the ParaView frames, the PPE log and the case's state. Returns
/// the loop's clock (counting the wall time before the checkpoint) and the index of the next
/// output time.
fn restore<K: Kernel, M: FluidModel, C: Case<K, M>>(
    out: &Path,
    solver: &mut Sph<K, M>,
    case: &mut C,
    summary: &mut Summary,
    vtk: &mut Option<VtkSeries>,
    ppe_log: &mut PpeLog,
) -> Result<(LoopClock, usize), RunError> {
    let path = out.join(checkpoint::FILE);
    let state: RunState<M::State, C::Saved> = checkpoint::read(&path)?;
    let inconsistent = |reason: String| {
        RunError::Resume(CheckpointError::Inconsistent {
            path: path.clone(),
            reason,
        })
    };
    solver
        .restore(state.solver)
        .map_err(|e| inconsistent(e.to_string()))?;
    solver.pass_times = state.pass_times;
    *summary = Summary {
        threads: rayon::current_num_threads(),
        ..state.summary
    };
    match (vtk.is_some(), state.vtk_frames) {
        (true, Some(frames)) => *vtk = Some(VtkSeries::with_frames(out, frames)),
        (false, None) => {}
        _ => {
            return Err(inconsistent(
                "ParaView frames do not match output.vtk".into(),
            ))
        }
    }
    if ppe_log.csv.is_some() != state.ppe_log.is_some() {
        return Err(inconsistent(
            "the PPE log does not match the solver kind".into(),
        ));
    }
    ppe_log.csv = state.ppe_log;
    case.load(state.case);
    Ok((LoopClock::new(state.wall_seconds), state.next))
}

/// The outputs of an output time: the case's and a ParaView frame (`output.vtk`), with the
/// neighbour lists brought up to date first where either reads them (`mu` the viscosity of the
/// frame's stress).
fn outputs<K: Kernel, M: FluidModel, C: Case<K, M>>(
    solver: &mut Sph<K, M>,
    case: &mut C,
    summary: &mut Summary,
    vtk: &mut Option<VtkSeries>,
    out: &Path,
    mu: f64,
) -> Result<(), RunError> {
    if vtk.is_some() || case.output_needs_neighbours() {
        solver
            .update_neighbours()
            .map_err(|e| RunError::Unstable(e.to_string(), Box::new(summary.clone())))?;
    }
    case.output(solver, summary)?;
    if let Some(vtk) = vtk.as_mut() {
        write_frame(solver, mu, vtk, out)?;
    }
    Ok(())
}

/// Writes `state` as the checkpoint of `out`.
fn write_checkpoint<S: Serialize, C: Serialize>(
    out: &Path,
    state: &RunState<S, C>,
) -> Result<(), RunError> {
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

/// One step towards the output time `target`: the nominal `dt`, or the remainder when that
/// lands on `target` (so output times are met exactly), with the run's counters copied into
/// `summary`. Returns the step taken, the time that remained before it, and the step's result.
fn step_towards<K: Kernel, C: FluidModel>(
    solver: &mut Sph<K, C>,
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
    if let (Ok(()), Some(h), Some(s)) = (
        &stepped,
        solver.last_helmholtz(),
        summary.helmholtz.as_mut(),
    ) {
        s.add(&h);
    }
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
    (opts.progress && opts.label.is_none() && std::io::stderr().is_terminal()).then(|| {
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

/// Progress as plain lines on stderr, one every [`ProgressLines::INTERVAL`] seconds of wall
/// time, where progress is asked for but stderr is not a terminal (a log file, a batch job):
/// `8.0 % of 1.5000e-1 s, wall 300 s: <the case's message (the time, and the swell of a die)>`,
/// after `<label>: ` for a labelled run ([`RunOptions::label`]).
struct ProgressLines {
    next: Option<f64>,
    prefix: String,
}

impl ProgressLines {
    /// Seconds of wall time between two lines.
    const INTERVAL: f64 = 60.0;

    fn new(opts: &RunOptions, no_bar: bool) -> Self {
        ProgressLines {
            next: (opts.progress && no_bar).then_some(Self::INTERVAL),
            prefix: opts
                .label
                .as_ref()
                .map_or(String::new(), |l| format!("{l}: ")),
        }
    }

    fn tick(&mut self, clock: &LoopClock, t: f64, t_limit: f64, message: impl FnOnce() -> String) {
        if let Some(line) = self.line(clock.seconds(), t, t_limit, message) {
            eprintln!("{line}");
        }
    }

    /// The line due at `wall` seconds of wall time, if one is.
    fn line(
        &mut self,
        wall: f64,
        t: f64,
        t_limit: f64,
        message: impl FnOnce() -> String,
    ) -> Option<String> {
        let next = self.next?;
        if wall < next {
            return None;
        }
        self.next = Some(wall + Self::INTERVAL);
        Some(format!(
            "{}{:.1} % of {t_limit:.4e} s, wall {wall:.0} s: {}",
            self.prefix,
            100.0 * t / t_limit,
            message()
        ))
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn progress_lines_come_once_a_minute_after_the_label() {
        let opts = RunOptions {
            progress: true,
            label: Some("benchmark-creeping/ny-40".into()),
            ..RunOptions::quiet("unused")
        };
        let mut lines = ProgressLines::new(&opts, true);
        let msg = || "t = 1.0e-2 s".to_string();
        assert_eq!(
            lines.line(59.0, 0.01, 0.15, msg),
            None,
            "not before a minute"
        );
        assert_eq!(
            lines.line(61.0, 0.012, 0.15, msg).as_deref(),
            Some("benchmark-creeping/ny-40: 8.0 % of 1.5000e-1 s, wall 61 s: t = 1.0e-2 s")
        );
        assert_eq!(lines.line(100.0, 0.013, 0.15, msg), None, "one a minute");
        assert!(lines.line(121.0, 0.014, 0.15, msg).is_some());
        // Unlabelled: no prefix; no progress asked for, or a bar shown instead: no lines.
        let mut plain = ProgressLines::new(
            &RunOptions {
                progress: true,
                ..RunOptions::quiet("u")
            },
            true,
        );
        assert!(plain
            .line(61.0, 0.0, 1.0, msg)
            .unwrap()
            .starts_with("0.0 % of"));
        let mut quiet = ProgressLines::new(&RunOptions::quiet("u"), true);
        assert_eq!(quiet.line(1e6, 0.0, 1.0, msg), None);
        let mut with_bar = ProgressLines::new(&opts, false);
        assert_eq!(with_bar.line(1e6, 0.0, 1.0, msg), None);
    }
}

//! Running a scene: the script that assembles geometry, material, particles, neighbours, methods
//! and observers from a validated [`Scene`] and drives the time loop.

use crate::constitutive::{ConstitutiveLaw, Lagged, Newtonian, SecondOrderFluid};
use crate::kernel::{CubicSpline, Kernel, KernelChoice, QuinticSpline, WendlandC2};
use crate::neighbours::Domain;
use crate::output::{write_atomic, Csv, Frame, VtkSeries};
use crate::particles::{Kind, Particles};
use crate::scene::{Derived, Model, Scene};
use crate::wsph::{Wsph, WsphParams};
use nalgebra::{Matrix2, Vector2};
use serde::Serialize;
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
}

/// Particle counts.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Counts {
    /// Fluid particles.
    pub fluid: usize,
    /// Wall particles.
    pub wall: usize,
    /// Dummy particles.
    pub dummy: usize,
}

/// Channel-flow results: analytic references and measured values at the final time.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ChannelResults {
    /// Analytic centreline velocity ρFH²/(8μ) \[m/s\].
    pub v_max_analytic: f64,
    /// Largest vx in the final mid-length profile \[m/s\].
    pub centerline_velocity: f64,
    /// Analytic wall shear stress ρFH/2 \[Pa\].
    pub wall_txy_analytic: f64,
    /// Analytic wall first normal-stress difference −2Ψ1 γ̇_w² (form Ab) \[Pa\].
    pub wall_n1_analytic: f64,
}

/// `summary.json`.
#[derive(Clone, Debug, Serialize, PartialEq)]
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
    /// The passes of one step.
    pub pipeline: Vec<String>,
    /// Channel results.
    pub channel: ChannelResults,
}

/// Why a run did not complete.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The run went unstable; its summary (status "unstable") and earlier outputs were written.
    #[error("run unstable: {0}")]
    Unstable(String, Box<Summary>),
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
    let law_so = SecondOrderFluid {
        mu: scene.fluid.viscosity,
        psi1: scene.fluid.psi1,
        psi2: scene.psi2(),
        form: scene.fluid.form,
    };
    let newt = Newtonian {
        mu: scene.fluid.viscosity,
    };
    // Monomorphise the hot loops for the chosen kernel and law.
    macro_rules! go {
        ($k:expr) => {
            match scene.fluid.model {
                Model::Newtonian => run_channel(scene, $k, newt, opts),
                Model::SecondOrder => run_channel(scene, $k, law_so, opts),
            }
        };
    }
    match scene.resolution.kernel {
        KernelChoice::Quintic => go!(QuinticSpline),
        KernelChoice::Cubic => go!(CubicSpline),
        KernelChoice::WendlandC2 => go!(WendlandC2),
    }
}

/// The times at which outputs are written: the scene's, plus the final time, without repeats.
pub fn output_times(scene: &Scene) -> Vec<f64> {
    let mut t: Vec<f64> = scene.output.times.clone();
    if t.last().is_none_or(|&l| l < scene.time.t_end) {
        t.push(scene.time.t_end);
    }
    t.dedup();
    t
}

/// Sampled across the channel at mid-length: one row per fluid particle within half a spacing of
/// x = L/2, sorted by y.
fn channel_profile<K: Kernel, C: ConstitutiveLaw, R: crate::constitutive::RateScheme>(
    solver: &Wsph<K, C, R>,
    scene: &Scene,
    d: &Derived,
) -> Vec<[f64; 6]> {
    let p = &solver.particles;
    let mid = Vector2::new(0.5 * scene.geometry.length, 0.0);
    let mu = scene.fluid.viscosity;
    let mut rows: Vec<[f64; 6]> = (0..p.len())
        .filter(|&i| {
            p.kind[i] == Kind::Fluid && solver.domain.x_ij(p.x[i], mid).x.abs() < 0.5 * d.dx
        })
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
        .collect();
    rows.sort_by(|a, b| a[0].total_cmp(&b[0]));
    rows
}

fn run_channel<K: Kernel, C: ConstitutiveLaw>(
    scene: &Scene,
    kernel: K,
    law: C,
    opts: &RunOptions,
) -> Result<Summary, RunError> {
    let d = scene.derived();
    let out = &opts.out_dir;
    std::fs::create_dir_all(out).map_err(io_err(out))?;

    // 1. Geometry: a channel periodic in x, walls at y = 0 and y = H.
    let domain = Domain::periodic_x(0.0, scene.geometry.length);
    // 2. Material: `law` (chosen by the caller from `[fluid]`).
    // 3. Particles: fluid at rest filling the channel, wall + dummy rows covering the support.
    let particles = Particles::channel(
        scene.resolution.nx,
        scene.resolution.ny,
        d.dx,
        d.dy,
        d.wall_layers,
        scene.fluid.density,
    );
    let (fluid, wall, dummy) = particles.counts();
    // 4. Methods: WSPH with the lagged DA/Dt; neighbours by the cell list inside each step.
    let params = WsphParams {
        h: d.h,
        c: d.sound_speed,
        rho0: scene.fluid.density,
        p0: scene.solver.p0,
        body_force: Vector2::new(scene.forcing.body_force, 0.0),
        xsph_epsilon: scene.solver.xsph_epsilon,
        wall_velocity: scene.solver.wall_velocity,
        case: scene.solver.stress_divergence,
        max_density_deviation: scene.solver.max_density_deviation,
        deviatoric_gradient: scene.solver.deviatoric_gradient,
    };
    let mut solver = Wsph::new(kernel, law, Lagged, params, domain, particles);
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
        scene: scene.name.clone(),
        solver: "wsph".into(),
        status: "ok".into(),
        message: None,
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
        pipeline: solver.pipeline().iter().map(|s| s.to_string()).collect(),
        channel: ChannelResults {
            v_max_analytic: rho * f * h_w * h_w / (8.0 * scene.fluid.viscosity),
            centerline_velocity: 0.0,
            wall_txy_analytic: rho * f * h_w / 2.0,
            wall_n1_analytic: -2.0 * psi1 * gamma_w * gamma_w + 0.0,
        },
    };

    let bar = (opts.progress && std::io::stderr().is_terminal()).then(|| {
        let b = indicatif::ProgressBar::new(1000);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} [{bar:40}] {percent:>3}% {msg} ETA {eta}",
            )
            .expect("template")
            .progress_chars("=> "),
        );
        b
    });

    // 6. Loop.
    let write_outputs = |solver: &mut Wsph<K, C, Lagged>,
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
        summary.channel.centerline_velocity =
            rows.iter().map(|r| r[1]).fold(f64::NEG_INFINITY, f64::max);
        let path = out.join("profiles.csv");
        profiles.write(&path).map_err(io_err(&path))?;
        if let Some(vtk) = vtk.as_mut() {
            let p = &solver.particles;
            let stress: Vec<Matrix2<f64>> = (0..p.len())
                .map(|i| {
                    let l = solver.velocity_gradient_at(i);
                    (l + l.transpose()) * scene.fluid.viscosity + solver.elastic_stress()[i]
                })
                .collect();
            let kind: Vec<u8> = p.kind.iter().map(|k| *k as u8).collect();
            let frame = Frame {
                x: &p.x,
                v: &p.v,
                rho: &p.rho,
                p: &p.p,
                stress: &stress,
                kind: &kind,
            };
            vtk.write(solver.time, &frame)
                .map_err(io_err(&out.join("particles.pvd")))?;
        }
        Ok(())
    };
    let write_summary = |s: &Summary| -> Result<(), RunError> {
        let path = out.join("summary.json");
        let text = serde_json::to_string_pretty(s).expect("summary serialises");
        write_atomic(&path, text.as_bytes()).map_err(io_err(&path))
    };

    // The profile table exists from the start, so an early instability still leaves its header.
    let profiles_path = out.join("profiles.csv");
    profiles
        .write(&profiles_path)
        .map_err(io_err(&profiles_path))?;
    let clock = Instant::now();
    let mut next = 0;
    if times.first() == Some(&0.0) {
        write_outputs(&mut solver, &mut profiles, &mut vtk, &mut summary)?;
        next = 1;
    }
    while next < times.len() {
        let target = times[next];
        // Land exactly on output times: the last step before one is shortened.
        let remaining = target - solver.time;
        let dt = if remaining <= d.dt * (1.0 + 1e-9) {
            remaining
        } else {
            d.dt
        };
        let stepped = solver.step(dt);
        summary.max_density_deviation = solver.max_density_deviation_seen();
        summary.steps = solver.steps;
        summary.t_end = solver.time;
        summary.pair_visits = solver.pair_visits;
        if let Err(e) = stepped {
            summary.status = "unstable".into();
            summary.message = Some(e.to_string());
            summary.wall_seconds = clock.elapsed().as_secs_f64();
            write_summary(&summary)?;
            if let Some(b) = &bar {
                b.abandon();
            }
            return Err(RunError::Unstable(e.to_string(), Box::new(summary)));
        }
        if dt == remaining {
            solver.time = target;
            write_outputs(&mut solver, &mut profiles, &mut vtk, &mut summary)?;
            next += 1;
        }
        if let Some(b) = &bar {
            b.set_position((1000.0 * solver.time / scene.time.t_end) as u64);
            b.set_message(format!("t = {:.4e} s, step {}", solver.time, solver.steps));
        }
    }
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    summary.wall_seconds = clock.elapsed().as_secs_f64();
    write_summary(&summary)?;
    Ok(summary)
}

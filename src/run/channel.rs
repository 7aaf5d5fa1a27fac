//! The channel scenes (Poiseuille, the second-order channel): a channel periodic in x between two
//! walls, driven by a body force from rest; observed by mid-length profiles against the
//! analytic start-up series.

use super::options::RunOptions;
use super::outputs::station_rows;
use super::setup::{channel_particles, new_solver, solver_params};
use super::summary::{io_err, ChannelResults, RunError, Summary};
use super::time_loop::{drive, Case};
use crate::fluid::FluidModel;
use crate::kernel::Kernel;
use crate::neighbours::Domain;
use crate::output::Csv;
use crate::scene::{Derived, Model, Scene};
use crate::solver::Sph;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// The channel script (thesis §4.3, physics.md §6.1).
pub(super) fn run<K: Kernel, M: FluidModel>(
    scene: &Scene,
    kernel: K,
    model: M,
    opts: &RunOptions,
    resume: bool,
) -> Result<Summary, RunError> {
    let d = scene.derived();
    // 1. Geometry: a channel periodic in x, walls at y = 0 and y = H.
    let domain = Domain::periodic_x(0.0, scene.geometry.length);
    // 2. Material: `model` (chosen by the caller from `[fluid]`).
    // 3. Particles: fluid at rest filling the channel, wall + dummy rows covering the support.
    let particles = channel_particles(scene, &d);
    // 4. Methods: the scene's solver; neighbours by the cell list inside each step.
    let solver = new_solver(
        scene,
        kernel,
        model,
        solver_params(scene, &d),
        domain,
        particles,
    );
    // 5. Observers: mid-length profiles (and ParaView frames) at the output times.
    let summary = Summary {
        channel: Some(analytic_results(scene)),
        ..Summary::start(scene, &d, &solver.particles, solver.pipeline())
    };
    let case = Channel {
        scene,
        d,
        out: opts.out_dir.clone(),
        profiles: Csv::new(&["t", "y", "vx", "txx", "tyy", "txy", "n1"]),
    };
    // 6. Loop.
    drive(scene, opts, solver, case, summary, resume)
}

/// The analytic references of a channel scene, nothing measured yet.
fn analytic_results(scene: &Scene) -> ChannelResults {
    let h_w = scene.geometry.width;
    let rho = scene.fluid.density;
    let f = scene.forcing.body_force;
    let gamma_w = rho * f * h_w / (2.0 * scene.fluid.viscosity);
    let psi1 = if scene.fluid.model == Model::Newtonian {
        0.0
    } else {
        scene.fluid.psi1
    };
    ChannelResults {
        v_max_analytic: rho * f * h_w * h_w / (8.0 * scene.fluid.viscosity),
        centerline_velocity: 0.0,
        wall_txy_analytic: rho * f * h_w / 2.0,
        wall_n1_analytic: -2.0 * psi1 * gamma_w * gamma_w + 0.0,
        profile_error: f64::NAN,
    }
}

/// The channel's observers: `profiles.csv` (`t,y,vx,txx,tyy,txy,n1`, one block per output time,
/// across the channel at mid-length x = L/2) and the summary's centreline velocity and profile
/// error.
struct Channel<'a> {
    scene: &'a Scene,
    d: Derived,
    out: PathBuf,
    profiles: Csv,
}

/// A channel's loop state in a checkpoint.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ChannelState {
    /// `profiles.csv` so far.
    profiles: Csv,
}

impl Channel<'_> {
    fn write_profiles(&self) -> Result<(), RunError> {
        let path = self.out.join("profiles.csv");
        self.profiles.write(&path).map_err(io_err(&path))
    }
}

impl<K: Kernel, M: FluidModel> Case<K, M> for Channel<'_> {
    type Saved = ChannelState;

    fn begin(&mut self) -> Result<(), RunError> {
        self.write_profiles()
    }

    fn output_needs_neighbours(&self) -> bool {
        true
    }

    fn output(&mut self, solver: &Sph<K, M>, summary: &mut Summary) -> Result<(), RunError> {
        let scene = self.scene;
        let rows = station_rows(
            solver,
            scene.fluid.viscosity,
            0.5 * scene.geometry.length,
            self.d.dx,
        );
        for r in &rows {
            self.profiles
                .row(&[solver.time, r[0], r[1], r[2], r[3], r[4], r[5]]);
        }
        let v_c = rows.iter().map(|r| r[1]).fold(f64::NEG_INFINITY, f64::max);
        summary.centerline_velocity = v_c;
        if let Some(c) = summary.channel.as_mut() {
            c.centerline_velocity = v_c;
            c.profile_error = crate::analytic::poiseuille_profile_error(
                rows.iter().map(|r| (r[0], r[1])),
                solver.time,
                scene.forcing.body_force,
                scene.fluid.viscosity / scene.fluid.density,
                scene.geometry.width,
            );
        }
        self.write_profiles()
    }

    fn progress(&self, solver: &Sph<K, M>) -> String {
        format!("t = {:.4e} s, step {}", solver.time, solver.steps)
    }

    fn save(&self) -> ChannelState {
        ChannelState {
            profiles: self.profiles.clone(),
        }
    }

    fn load(&mut self, saved: ChannelState) {
        self.profiles = saved.profiles;
    }
}

//! The die scenes (thesis §4.4, physics.md §6.1): a slit die fed by an inflow buffer, the
//! extrudate leaving it free; a start-up controller finds the body force for a target
//! centreline velocity; observed by swell stations, the profile station, inlet and exit mass
//! fluxes and the free-surface profile, until the mean swell is steady.

use super::observers::{DieObservers, DieSample, Sampled};
use super::options::RunOptions;
use super::outputs::{station_rows, write_frame, write_particles};
use super::setup::{die_particles, new_solver, solver_params};
use super::summary::{io_err, DieResults, RunError, Summary};
use super::time_loop::{drive, Case};
use crate::control::VelocityController;
use crate::fluid::FluidModel;
use crate::kernel::Kernel;
use crate::neighbours::Domain;
use crate::observe;
use crate::output::{Csv, VtkSeries};
use crate::scene::{Derived, Scene};
use crate::solver::Sph;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// The die-swell script.
pub(super) fn run<K: Kernel, M: FluidModel>(
    scene: &Scene,
    kernel: K,
    model: M,
    opts: &RunOptions,
    resume: bool,
) -> Result<Summary, RunError> {
    let d = scene.derived();
    // 1. Geometry: an open domain; walls at y = 0 and y = H over the die and the inflow buffer,
    //    exit at x = L, outflow limit at x = L + outflow_length.
    let domain = Domain::open();
    // 2. Material: `model` (chosen by the caller from `[fluid]`).
    // 3. Particles: fluid at rest filling the die, the inflow buffer, wall + dummy rows.
    let particles = die_particles(scene, &d);
    let (fluid, wall, dummy) = particles.counts();
    // 4. Methods: the scene's solver (Case per scene), free-surface detection with the
    //    zero-pressure mirror, inflow buffer and outflow removal, body force inside the die.
    let solver = new_solver(
        scene,
        kernel,
        model,
        solver_params(scene, &d),
        domain,
        particles,
    );
    // 5. Observers: swell stations, centreline velocity and profiles at the profile station,
    //    inlet and exit mass fluxes, the free-surface profile; the start-up controller.
    let summary = Summary {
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
    let case = Die {
        scene,
        out: opts.out_dir.clone(),
        controller: start_up_controller(scene),
        observers: DieObservers::new(scene, &d, solver.particles.len()),
        d,
    };
    // 6. Loop: step, control, sample, write at output times, stop when steady (t_end = 0).
    drive(scene, opts, solver, case, summary, resume)
}

/// The start-up controller of a scene with a target centreline velocity: it adjusts the body
/// force until the velocity at the profile station is reached, then holds it.
fn start_up_controller(scene: &Scene) -> Option<VelocityController> {
    let h_die = scene.geometry.width;
    let nu = scene.fluid.viscosity / scene.fluid.density;
    let tau = h_die * h_die / (std::f64::consts::PI.powi(2) * nu);
    (scene.forcing.target_velocity > 0.0).then(|| {
        VelocityController::new(
            scene.initial_body_force(),
            scene.forcing.target_velocity,
            scene.forcing.controller_gain,
            scene.forcing.controller_tolerance,
            tau,
        )
    })
}

/// The die case: the controller and the observers.
struct Die<'a> {
    scene: &'a Scene,
    d: Derived,
    out: PathBuf,
    controller: Option<VelocityController>,
    observers: DieObservers,
}

/// A die's loop state in a checkpoint.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct DieState {
    controller: Option<VelocityController>,
    observers: DieObservers,
}

impl Die<'_> {
    /// Outputs that grow during the run (`swell.csv`, `history.csv`), rewritten at every output
    /// time and on failure, so an unstable run keeps what it had.
    fn write_series(&self) -> Result<(), RunError> {
        for (name, csv) in [
            ("swell.csv", &self.observers.swell_csv),
            ("history.csv", &self.observers.history_csv),
        ] {
            let path = self.out.join(name);
            csv.write(&path).map_err(io_err(&path))?;
        }
        Ok(())
    }

    /// The state files (`station.csv`, `surface.csv`, `particles.csv`) of the current particles;
    /// the neighbour lists must be current. Written at the end and at an unstable stop.
    fn write_state<K: Kernel, M: FluidModel>(&self, solver: &Sph<K, M>) -> Result<(), RunError> {
        let (scene, d, out) = (self.scene, &self.d, &self.out);
        let mut station = Csv::new(&["y", "vx", "txx", "tyy", "txy", "n1"]);
        for r in station_rows(
            solver,
            scene.fluid.viscosity,
            scene.profile_station_x(),
            d.dx,
        ) {
            station.row(&r);
        }
        let path = out.join("station.csv");
        station.write(&path).map_err(io_err(&path))?;
        let p = &solver.particles;
        let mut surface = Csv::new(&["x", "y_top", "y_bottom"]);
        for r in observe::surface_profile(
            &p.x,
            solver.surface(),
            scene.length(),
            scene.length() + scene.outflow_length(),
            d.dx,
        ) {
            surface.row(&r);
        }
        let path = out.join("surface.csv");
        surface.write(&path).map_err(io_err(&path))?;
        write_particles(solver, scene.fluid.viscosity, out)
    }
}

impl<K: Kernel, M: FluidModel> Case<K, M> for Die<'_> {
    type Saved = DieState;

    fn begin(&mut self) -> Result<(), RunError> {
        self.write_series()
    }

    fn output_needs_neighbours(&self) -> bool {
        false
    }

    fn after_step(
        &mut self,
        solver: &mut Sph<K, M>,
        dt: f64,
        summary: &mut Summary,
    ) -> Result<bool, RunError> {
        let obs = &mut self.observers;
        obs.count_traffic(solver);
        // `None` when the station box is empty (a disordered flow): the controller then skips
        // the step and the sample records NaN, which the averages leave out.
        let v_c = obs.centerline_velocity(solver);
        if let (Some(c), Some(v_c)) = (self.controller.as_mut(), v_c) {
            // Locking waits for the extrudate to reach the outflow limit: the exit flow, and
            // with it the die's centreline velocity, changes as the extrudate forms (measured:
            // +2.5 % after a lock at 5 ms).
            solver.params.body_force.x = c.update(solver.time, dt, v_c, obs.removed > 0);
        }
        let force_fixed = self
            .controller
            .as_ref()
            .is_none_or(|c| c.locked().is_some());
        let die = summary.die.as_mut().expect("die results");
        match obs.sample(solver, v_c, force_fixed, die) {
            Sampled::No => Ok(false),
            Sampled::Yes { write, steady } => {
                if write {
                    self.write_series()?;
                }
                Ok(steady && self.scene.time.t_end == 0.0)
            }
        }
    }

    fn output(&mut self, _solver: &Sph<K, M>, _summary: &mut Summary) -> Result<(), RunError> {
        self.write_series()
    }

    fn progress(&self, solver: &Sph<K, M>) -> String {
        let last: Option<&DieSample> = self.observers.samples.last();
        format!(
            "t = {:.4e} s, v_c = {:.3} m/s, swell {:.4}",
            solver.time,
            last.map_or(0.0, |s| s.v_c),
            last.map_or(f64::NAN, |s| s.mean),
        )
    }

    fn failed(
        &mut self,
        solver: &mut Sph<K, M>,
        vtk: &mut Option<VtkSeries>,
    ) -> Result<(), RunError> {
        self.write_series()?;
        // The failing state as a last frame and as the state files, for diagnosis.
        if solver.update_neighbours().is_ok() {
            if let Some(vtk) = vtk.as_mut() {
                write_frame(solver, self.scene.fluid.viscosity, vtk, &self.out)?;
            }
            self.write_state(solver)?;
        }
        Ok(())
    }

    fn finish(&mut self, solver: &mut Sph<K, M>, summary: &mut Summary) -> Result<(), RunError> {
        solver
            .update_neighbours()
            .map_err(|e| RunError::Unstable(e.to_string(), Box::new(summary.clone())))?;
        self.write_state(solver)?;
        self.observers.results(solver, summary);
        let die = summary.die.as_mut().expect("die results");
        die.body_force = solver.params.body_force.x;
        die.controller_locked_at = self
            .controller
            .as_ref()
            .and_then(|c| c.locked().map(|l| l.1));
        if self.scene.time.t_end == 0.0 && !die.steady {
            summary.status = "not-steady".into();
            summary.message = Some(format!(
                "not steady by time.t_max = {} s (last change of the mean swell: {:?})",
                self.scene.time.t_max, die.swell_change
            ));
        }
        self.write_series()
    }

    fn save(&self) -> DieState {
        DieState {
            controller: self.controller.clone(),
            observers: self.observers.clone(),
        }
    }

    fn load(&mut self, saved: DieState) {
        self.controller = saved.controller;
        self.observers = saved.observers;
    }
}

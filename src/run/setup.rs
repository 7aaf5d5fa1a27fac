//! A scene's solver: its parameters, particles and pressure solver from the validated scene.

use crate::amg::AmgParams;
use crate::fluid::{FluidModel, Newtonian};
use crate::kernel::{Kernel, QuinticSpline};
use crate::neighbours::Domain;
use crate::particles::Particles;
use crate::ppe::{AmgBicgstab, Bicgstab, PressureSolver, SparseLu};
use crate::scene::{
    Derived, DivergenceTime, HelmholtzMethod, InitialVelocity, PpeMethod, PpePreconditioner, Scene,
    SolverKind,
};
use crate::solver::{OpenBoundary, Projection, Sph, SphParams};
use nalgebra::Vector2;

/// Solver parameters from a validated scene and its derived numbers (channel: no free surface, no
/// open boundaries).
pub(super) fn solver_params(scene: &Scene, d: &Derived) -> SphParams {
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
        body_force_x_max: if die { scene.length() } else { f64::INFINITY },
        free_surface: die.then_some(crate::free_surface::DEFAULT_THRESHOLD),
        pressure_gradient: scene.solver.pressure_gradient,
        wall_pressure: scene.solver.wall_pressure,
        surface_pressure: scene.solver.surface_pressure,
        open: die.then(|| OpenBoundary {
            inlet_x: 0.0,
            buffer_length: scene.inflow_columns() as f64 * d.dx,
            probe_distance: scene.profile_station_x(),
            outlet_x: scene.length() + scene.outflow_length(),
            width: scene.geometry.width,
            slab: (
                scene.profile_station_x() - d.support_radius,
                scene.profile_station_x() + d.support_radius,
            ),
            profile: scene.solver.inflow,
            mean_velocity: scene.is_benchmark().then_some(scene.forcing.mean_velocity),
        }),
        psi1_treatment: scene.solver.psi1_treatment,
        viscous_term: scene.solver.viscous_term,
        viscous_step: scene.solver.viscous_step,
        density_diffusion: scene.solver.density_diffusion,
        density_diffusion_form: scene.solver.density_diffusion_form,
        shifting: (scene.solver.shifting > 0.0).then(|| crate::solver::Shifting {
            coefficient: scene.solver.shifting,
            reference_velocity: d.v_ref,
            spacing: d.spacing(),
        }),
        reorder_interval: scene.solver.reorder_interval,
    }
}

/// A channel scene's particles at rest: fluid filling the channel, wall + dummy rows covering the
/// support.
pub(super) fn channel_particles(scene: &Scene, d: &Derived) -> Particles {
    let r = &scene.resolution;
    Particles::channel(r.nx, r.ny, d.dx, d.dy, d.wall_layers, scene.fluid.density)
}

/// A die scene's particles: fluid filling the die, the inflow buffer, wall + dummy rows; at rest,
/// or (benchmark die, `forcing.initial_velocity = "developed"`) the fluid and buffer moving with
/// the developed slit profile `6U y(H − y)/H²`.
pub(super) fn die_particles(scene: &Scene, d: &Derived) -> Particles {
    let r = &scene.resolution;
    let rho = scene.fluid.density;
    let mut p = Particles::die(
        scene.nx(),
        r.ny,
        scene.inflow_columns(),
        d.dx,
        d.dy,
        d.wall_layers,
        rho,
    );
    if scene.is_benchmark() && scene.forcing.initial_velocity == InitialVelocity::Developed {
        let (u, w) = (scene.forcing.mean_velocity, scene.geometry.width);
        for i in 0..p.len() {
            if p.kind[i].is_moving() {
                let y = p.x[i].y;
                p.v[i].x = 6.0 * u * y * (w - y) / (w * w);
            }
        }
    }
    p
}

/// The solver of a scene: WSPH, or ISPH with the projection and its pressure solver.
pub(super) fn new_solver<K: Kernel, C: FluidModel>(
    scene: &Scene,
    kernel: K,
    law: C,
    params: SphParams,
    domain: Domain,
    particles: Particles,
) -> Sph<K, C> {
    let solver = Sph::new(kernel, law, params, domain, particles);
    let solver = match scene.solver.helmholtz_method {
        HelmholtzMethod::Lu => solver,
        HelmholtzMethod::Bicgstab => {
            solver.with_helmholtz_solver(Box::new(crate::helmholtz::iterative_solver()))
        }
        HelmholtzMethod::Cg => {
            solver.with_helmholtz_solver(Box::new(crate::helmholtz::cg_solver()))
        }
    };
    match scene.solver.kind {
        SolverKind::Wsph => solver,
        SolverKind::Isph => {
            let ppe = &scene.solver.ppe;
            let pressure: Box<dyn PressureSolver> = match ppe.method {
                PpeMethod::Bicgstab => match ppe.preconditioner {
                    PpePreconditioner::Jacobi => Box::new(Bicgstab {
                        tolerance: ppe.tolerance,
                        max_iterations: ppe.max_iterations,
                    }),
                    PpePreconditioner::Amg => Box::new(AmgBicgstab {
                        tolerance: ppe.tolerance,
                        max_iterations: ppe.max_iterations,
                        amg: AmgParams::default(),
                    }),
                },
                PpeMethod::Lu => Box::new(SparseLu::default()),
            };
            solver.with_projection(
                Projection::new(pressure, ppe.volume_tolerance)
                    .with_density_invariance(ppe.density_invariance)
                    .with_divergence(ppe.divergence)
                    .with_wall_flux(ppe.wall_flux, scene.derived().spacing())
                    .with_divergence_time(match ppe.divergence_time {
                        DivergenceTime::Step => None,
                        DivergenceTime::SceneStep => Some(scene.derived().dt_bounds),
                    }),
            )
        }
    }
}

/// The solver a run of `scene` starts from (particles at rest, t = 0, the initial body force),
/// with the kernel and law chosen by the caller (a scene names them at run time; a run
/// dispatches on them once): for tests and benchmarks of single steps. The run's controller and
/// observers are not part of it.
pub fn scene_solver<K: Kernel, C: FluidModel>(scene: &Scene, kernel: K, law: C) -> Sph<K, C> {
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

//! Shared fixtures of the integration tests.

use nalgebra::Vector2;
use swellsph::scene::{PressureGradient, SurfacePressure, WallPressure, WallVelocity};
use swellsph::solver::SphParams;

/// Solver parameters for a closed channel of quintic particles at h = 1.6 mm (1 mm spacing),
/// Case `case`, thesis gradient and mirror, wall densities by continuity, no free surface.
pub fn channel_params(
    c: f64,
    body_force: Vector2<f64>,
    case: u8,
    wall_velocity: WallVelocity,
) -> SphParams {
    SphParams {
        h: 1.6e-3,
        c,
        rho0: 1000.0,
        p0: 0.0,
        body_force,
        xsph_epsilon: 0.5,
        wall_velocity,
        case,
        max_density_deviation: 0.2,
        deviatoric_gradient: true,
        body_force_x_max: f64::INFINITY,
        free_surface: None,
        pressure_gradient: PressureGradient::Difference,
        surface_pressure: SurfacePressure::Mirror,
        wall_pressure: WallPressure::Continuity,
        open: None,
    }
}

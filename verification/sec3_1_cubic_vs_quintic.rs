//! # C24 — the cubic kernel is less accurate than the quintic at low Re
//!
//! Source: thesis §3.1 (the cubic spline gave inaccurate velocity and density fields at Re < 1 in
//! a 2D cavity, so the quintic is used throughout); physics.md §1.2.
//!
//! Goal: compare the two kernels on the thesis's own low-Re validation case, the Newtonian
//! transient Poiseuille flow (Re = 0.025).
//!
//! Setup: the scene `poiseuille-newtonian` (as in C10) run twice, with the quintic (support 3h,
//! 6 boundary rows) and with the cubic spline (support 2h, 4 boundary rows), the same h = 1.6 dx
//! and everything else equal; error = max over the five times of max |vx − series| / v_max.
//!
//! Parameters: t = 0.0225 … 0.45 s; 30 × 70 particles; extrapolated wall velocities (default);
//! also reported with mirrored wall velocities, where the wall error dominates.
//!
//! Acceptance: both kernels must meet C10's bound (error ≤ 1 % of v_max). The claim is an
//! ordering: it is reproduced when err_cubic / err_quintic ≥ 1 and not reproduced otherwise; the
//! register's status must match what is measured. Reported, not tuned.

use crate::common::{poiseuille_errors, scene_run};
use crate::harness::Measurement;

pub fn check() -> Measurement {
    let quintic = scene_run("poiseuille-quintic", "poiseuille-newtonian", &[]);
    let cubic = scene_run(
        "poiseuille-cubic",
        "poiseuille-newtonian",
        &["resolution.kernel=\"cubic\""],
    );
    let eq = poiseuille_errors(&quintic).into_iter().fold(0.0, f64::max);
    let ec = poiseuille_errors(&cubic).into_iter().fold(0.0, f64::max);
    let mut m = Measurement::classify_at_least(ec / eq, 1.0);
    m.require(eq <= 0.01 && ec <= 0.01, "both kernels within 1 % of v_max");
    m.detail(format!("quintic: max error {:.3} % of v_max", 100.0 * eq));
    m.detail(format!(
        "cubic:   max error {:.3} % of v_max (status {})",
        100.0 * ec,
        cubic.summary.status
    ));
    let mirror = |k: &str| {
        let kernel = format!("resolution.kernel=\"{k}\"");
        let sets = [
            kernel.as_str(),
            "solver.wall_velocity=\"mirror\"",
            "output.vtk=false",
        ];
        poiseuille_errors(&scene_run(
            &format!("poiseuille-{k}-mirror"),
            "poiseuille-newtonian",
            &sets,
        ))
        .into_iter()
        .fold(0.0, f64::max)
    };
    let (mq, mc) = (mirror("quintic"), mirror("cubic"));
    m.detail(format!(
        "with mirrored walls: quintic {:.3} %, cubic {:.3} % of v_max (ratio {:.2})",
        100.0 * mq,
        100.0 * mc,
        mc / mq
    ));
    m
}

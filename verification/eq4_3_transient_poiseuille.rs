//! # C10 — Newtonian transient Poiseuille flow
//!
//! Source: thesis §4.3.1, eq. (4.3), fig. 4-4 (after Morris, Fox & Zhu 1997); physics.md §4.
//!
//! Goal: WSPH reproduces the start-up of plane Poiseuille flow, the series solution (4.3) in its
//! physically signed form, at the five plotted times. Also measured: the thesis's wall treatment
//! (boundary particles at v = 0) against our default (boundary velocities extrapolated by the
//! no-slip quadratic fit, `solver.wall_velocity = "extrapolate"`).
//!
//! Setup: the built-in scene `poiseuille-newtonian`, run through the real run path (`summary.json`
//! and `profiles.csv` written and read back): walls at y = 0 and 1e-3 m, periodic length 5e-4 m,
//! F = 2e-4 N/kg from rest, 30 × 70 fluid particles, 6 boundary rows per wall, quintic kernel,
//! h = 1.6 dx, Case 3, XSPH ε = 0.5, dt = 8.9e-5 s (viscous bound). Profile: the fluid particles
//! within dx/2 of x = L/2. Series with 400 terms.
//!
//! Parameters: t = 0.0225, 0.045, 0.1125, 0.225, 0.45 s; v_max = F H²/(8ν) = 2.5e-5 m/s.
//!
//! Acceptance: max |vx − v_series| ≤ 1 % of v_max at every time (acceptance bound; standard WCSPH
//! misses by about 5 %). The thesis's v = 0 walls must do worse than the extrapolated walls (they
//! place the no-slip line half a spacing too far out).
//!
//! C10i: the same run and bound with ISPH (`solver.kind = "isph"`, BiCGSTAB; the
//! viscous bound sets dt for both solvers here, so ISPH takes the same steps); the check requires
//! that the run was the ISPH one (a pressure solve in every step).

use crate::common::{poiseuille_errors, scene_run, POISEUILLE_TIMES};
use crate::harness::Measurement;
use swellsph::register::Status;

/// C10i: the same run and bound with ISPH (`solver.kind = "isph"`, BiCGSTAB).
/// The thesis Poiseuille run with ISPH (shared with C23i).
pub fn isph_run() -> crate::common::SceneRun {
    scene_run(
        "poiseuille-isph",
        "poiseuille-newtonian",
        &["solver.kind=\"isph\""],
    )
}

pub fn check_isph() -> Measurement {
    let run = isph_run();
    let mut m = series_measurement(&run, "ISPH");
    // The run must be the ISPH one: a pressure solve in every step.
    let solves = run.summary.ppe.as_ref().map_or(0, |p| p.solves);
    m.require(
        run.summary.solver == "isph" && solves == run.summary.steps && solves > 0,
        format!(
            "the run used ISPH: solver {}, {solves} pressure solves in {} steps",
            run.summary.solver, run.summary.steps
        ),
    );
    if let Some(ppe) = &run.summary.ppe {
        m.detail(crate::common::ppe_line(ppe));
    }
    m.detail(format!(
        "{} steps, {:.1} s wall time",
        run.summary.steps, run.summary.wall_seconds
    ));
    m
}

/// Max error against the series over the five times (the metric), each time in the details.
fn series_measurement(run: &crate::common::SceneRun, label: &str) -> Measurement {
    let mut m = Measurement::at_most(0.0, 0.01, Status::Reproduced);
    m.require(
        run.summary.status == "ok",
        format!("run status {}", run.summary.status),
    );
    let errs = poiseuille_errors(run);
    for (t, e) in POISEUILLE_TIMES.iter().zip(&errs) {
        m.detail(format!(
            "{label}: t = {t:<6} s  max error {:.3} % of v_max",
            100.0 * e
        ));
    }
    m.value = errs.iter().copied().fold(0.0, f64::max);
    m
}

pub fn check() -> Measurement {
    let run = scene_run("poiseuille-quintic", "poiseuille-newtonian", &[]);
    let mut m = series_measurement(&run, "extrapolated walls (default)");
    let zero = scene_run(
        "poiseuille-zero-wall",
        "poiseuille-newtonian",
        &["solver.wall_velocity=\"zero\""],
    );
    let zerr = poiseuille_errors(&zero);
    m.detail(format!(
        "thesis walls (v = 0): errors {} % of v_max",
        zerr.iter()
            .map(|e| format!("{:.2}", 100.0 * e))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    let zmax = zerr.iter().copied().fold(0.0, f64::max);
    m.require(
        zmax > m.value,
        format!(
            "v = 0 walls ({:.2} %) worse than extrapolated ({:.2} %)",
            100.0 * zmax,
            100.0 * m.value
        ),
    );
    m.detail(format!(
        "{} steps, {:.1} s wall time, {} pair visits",
        run.summary.steps, run.summary.wall_seconds, run.summary.pair_visits
    ));
    m
}

//! # C22a — WSPH mean swell at De = 0.272 (the WSPH half of the thesis's WSPH-vs-ISPH comparison)
//!
//! Source: thesis §4.4.6, figs. 4-16 and 4-17 (mean swell 1.362 with WSPH, 1.355 with ISPH, at
//! v = 6.8 m/s, Ψ1 = −4e-3, Ψ2 = 0.1Ψ1, form Ab); physics.md §6.1–6.2.
//!
//! Goal: run the default die-swell scene to steady swell and compare its mean swell ratio (the
//! mean of the ratios at x = 0.21, 0.23 and 0.25 m) with the thesis's 1.362; check on the way
//! that the die conserves mass (inlet and exit fluxes within 2 %) and that every
//! station reports a ratio.
//!
//! Setup: the built-in `die-swell` scene as shipped (`cargo run --release` runs the same): slit
//! die 0.2 × 0.01 m, 100 × 13 particles (half the thesis's 200 × 25 in each direction: at
//! 200 × 25 the lagged Ψ1 term is unstable within 20 steps, claim C20), the start-up controller
//! for 6.8 m/s at x = 0.185 m, the inflow buffer, removal 0.07 m past the exit, run until the
//! mean swell changes by less than 0.5 % between two 5 ms windows. Results are the averages over
//! the last window.
//!
//! Parameters: ρ = 1000, μ = 10, Ψ1 = −4e-3, Ψ2 = −4e-4 (Ab), h = 1.6 dx = 3.2e-3 m, quintic
//! kernel, WSPH Case 3, XSPH ε = 0.5, symmetric pressure gradient, EOS pressure at the surface,
//! wall pressure from the fluid.
//!
//! Acceptance: the claim is classified, not tuned: reproduced when |mean/1.362 − 1| ≤ 0.05 (the
//! project's ±5 % accuracy goal), not reproduced otherwise, and the register's status must match.
//! The check fails outright if the run does not reach steady swell, if a station has no ratio,
//! or if the inlet and exit mass fluxes differ by more than 2 % (a steady die
//! stores no mass). The fluxes are averages of m v̂_x (v̂ the transport velocity) over slabs one
//! die width wide centred on x = 0 and x = L, sampled every 0.1 ms over the last two 5 ms
//! windows: measured sample scatter about 5 %, standard error of the mean about 0.6 % each, so
//! 2 % is over three standard errors of the difference.

use crate::common::scene_run;
use crate::harness::Measurement;

/// The thesis's WSPH mean swell ratio (§4.4.6).
const THESIS_MEAN_SWELL: f64 = 1.362;

pub fn check() -> Measurement {
    let run = scene_run("die-swell-default", "die-swell", &["output.vtk=false"]);
    let s = &run.summary;
    let sw = s
        .swell_ratio
        .as_ref()
        .expect("a die run reports swell ratios");
    let die = s.die.as_ref().expect("a die run reports die results");
    let deviation = (sw.mean / THESIS_MEAN_SWELL - 1.0).abs();
    let mut m = Measurement::classify_at_most(deviation, 0.05);
    m.require(
        s.status == "ok" && die.steady,
        format!(
            "steady swell reached (status {}, steady {})",
            s.status, die.steady
        ),
    );
    m.require(
        sw.ratio.iter().all(|r| r.is_finite()),
        "a swell ratio at every station",
    );
    let flux_gap = (die.mass_flux_inlet - die.mass_flux_exit).abs() / die.mass_flux_inlet;
    m.require(
        flux_gap <= 0.02,
        format!(
            "mass flux inlet {:.3} vs exit {:.3} kg/(m s): gap {:.2} % ≤ 2 %",
            die.mass_flux_inlet,
            die.mass_flux_exit,
            100.0 * flux_gap
        ),
    );
    for (x, r) in sw.x.iter().zip(&sw.ratio) {
        m.detail(format!("swell ratio at x = {x:.3} m: {r:.4}"));
    }
    m.detail(format!(
        "mean swell {:.4} (thesis 1.362); body force {:.1} N/kg; centreline velocity {:.3} m/s; steady at {:.4e} s; {:.0} s",
        sw.mean,
        die.body_force,
        s.centerline_velocity,
        die.steady_at.unwrap_or(f64::NAN),
        s.wall_seconds
    ));
    m
}

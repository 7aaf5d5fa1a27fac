//! # C11 — steady channel flow of the second-order fluid
//!
//! Source: thesis §4.3.2, fig. 4-5 (v, Txy and Txx against the analytic solution; "centreline
//! velocity 3.6 m/s", De = 0.072); physics.md §3.7.
//!
//! Goal: (C11) WSPH with the default form Ab reproduces the analytic steady profiles
//! `vx = (ρF/2μ) y(H − y)`, `Txy = ρF(H/2 − y)`, `Txx = (Ψ2 − 2Ψ1)γ̇²`, `Tyy = Ψ2γ̇²`,
//! `N1 = −2Ψ1γ̇²`; (C11b) the thesis's centreline velocity of 3.6 m/s for its stated parameters is
//! checked against the analytic ρFH²/(8μ) = 4.0 m/s.
//!
//! Setup: the scene `channel-second-order-coarse` (H = 0.01 m, L = 0.2 m periodic, F = 3200 N/kg,
//! ρ = 1000, μ = 10 Pa s, Ψ1 = −2e-3 Pa s², Ψ2 = 0.1Ψ1, h = 1.6·max spacing, Case 3, lagged DA/Dt,
//! extrapolated wall velocities) at **150 × 17** particles, half the thesis's 300 × 33 in each
//! direction: at 300 × 33 the lagged Ψ1 DA/Dt term is unstable (physics.md §3.8; the short-wave
//! growth limit on |Ψ1| scales like ρh²), which is reported in the details. Run to t = 0.01 s =
//! H²/ν, ten times the slowest viscous decay time; profile of the fluid particles within dx/2 of
//! x = L/2 at t = 0.01 s.
//!
//! Parameters: wall values γ̇_w = 1600 1/s, Txy_w = 16000 Pa, Txx_w = 9728 Pa, N1_w = 10240 Pa;
//! v_max = 4.0 m/s.
//!
//! Acceptance: (acceptance bounds) vx within 1 % of v_max, Txy within 2 % of its wall value, Txx and
//! N1 within 3 % of their wall values, Tyy within 3 % of the wall N1, at every profile point. The
//! metric is the worst of these errors as a fraction of its own bound (≤ 1). Steady state: the
//! profile changes by less than 0.1 % of v_max between t = 0.0075 and 0.01 s. C11b: the measured
//! centreline velocity within 1 % of 4.0 m/s; the thesis's 3.6 is then refuted (10 % off).
//!
//! C11i: the same run, profiles and bounds with ISPH (`solver.kind = "isph"`,
//! BiCGSTAB, dt = 5.7e-5 s from the viscous bound instead of WSPH's 2.3e-6 s), classified: the
//! metric is the worst of the profile ratios and the profile change over the last quarter as a
//! fraction of its bound 0.1 % of v_max; reproduced when ≤ 1. Every check requires a whole profile
//! (at least 17 particles, the same number at both times) and shows, as a negative control, that
//! the same run without its profiles fails; C11i requires that the run used ISPH.

use crate::common::{scene_run, SceneRun};
use crate::harness::Measurement;
use swellsph::analytic::channel_second_order;
use swellsph::register::Status;

const RHO: f64 = 1000.0;
const F: f64 = 3200.0;
const MU: f64 = 10.0;
const PSI1: f64 = -2e-3;
const PSI2: f64 = 0.1 * PSI1;
const H: f64 = 0.01;

/// The 150 × 17 run at the thesis's physical parameters (shared with C23).
pub fn coarse_run() -> SceneRun {
    scene_run(
        "channel-second-order-150x17",
        "channel-second-order-coarse",
        &["output.vtk=false"],
    )
}

/// Worst errors (vx / v_max, Txy / Txy_w, Txx / Txx_w, N1 / N1_w, Tyy / N1_w) at time t.
fn errors(run: &SceneRun, t: f64) -> [f64; 5] {
    let [_, txy_w, txx_w, _, n1_w] = channel_second_order(0.0, RHO, F, MU, PSI1, PSI2, H);
    let v_max = channel_second_order(0.5 * H, RHO, F, MU, PSI1, PSI2, H)[0];
    let mut e = [0.0f64; 5];
    for r in run.at(t) {
        let [v, txy, txx, tyy, n1] = channel_second_order(r[1], RHO, F, MU, PSI1, PSI2, H);
        let got = [
            (r[2] - v) / v_max,
            (r[5] - txy) / txy_w,
            (r[3] - txx) / txx_w,
            (r[6] - n1) / n1_w,
            (r[4] - tyy) / n1_w,
        ];
        for k in 0..5 {
            e[k] = e[k].max(got[k].abs());
        }
    }
    e
}

/// Rows across the 150 × 17 channel: a profile holds at least this many particles.
const NY: usize = 17;

/// Negative control: the measurement of `run` with its profiles taken away must fail (an empty
/// profile has no error to measure).
fn empty_profile_fails(run: &SceneRun, steady_in_metric: bool) -> bool {
    let empty = SceneRun {
        profiles: vec![],
        ..run.clone()
    };
    !profile_measurement(&empty, steady_in_metric)
        .failures
        .is_empty()
}

pub fn check() -> Measurement {
    let run = coarse_run();
    let mut m = profile_measurement(&run, false);
    m.require(
        empty_profile_fails(&run, false),
        "negative control: the same run without its profiles fails",
    );
    // The thesis's own resolution, briefly: does the lagged scheme hold?
    let fine = scene_run(
        "channel-second-order-300x33-short",
        "channel-second-order",
        &["time.t_end=0.0005", "output.times=[]", "output.vtk=false"],
    );
    m.detail(format!(
        "thesis resolution 300 × 33, same parameters: status {} after {} steps{}",
        fine.summary.status,
        fine.summary.steps,
        fine.summary
            .message
            .as_ref()
            .map(|s| format!(" ({s})"))
            .unwrap_or_default()
    ));
    m
}

/// C11i: the same profiles with ISPH (same scene, `solver.kind = "isph"`, BiCGSTAB).
/// The 150 × 17 run with ISPH (shared with C23i).
pub fn isph_run() -> SceneRun {
    scene_run(
        "channel-second-order-150x17-isph",
        "channel-second-order-coarse",
        &["output.vtk=false", "solver.kind=\"isph\""],
    )
}

pub fn check_isph() -> Measurement {
    let run = isph_run();
    let mut m = profile_measurement(&run, true);
    m.require(
        run.summary.solver == "isph" && run.summary.ppe.as_ref().is_some_and(|p| p.solves > 0),
        format!("the run used ISPH (solver {})", run.summary.solver),
    );
    m.require(
        empty_profile_fails(&run, true),
        "negative control: the same run without its profiles fails",
    );
    if let Some(ppe) = &run.summary.ppe {
        m.detail(crate::common::ppe_line(ppe));
    }
    m
}

/// The profile errors at t = 0.01 s against their bounds, and the steady-state condition.
///
/// `steady_in_metric`: the steady-state condition enters the metric as `change / 0.1 %` instead
/// of being a further acceptance condition, and the bound classifies (C11i, a claim that may not
/// hold); otherwise the bound accepts (C11).
fn profile_measurement(run: &SceneRun, steady_in_metric: bool) -> Measurement {
    let mut m = if steady_in_metric {
        Measurement::classify_at_most(0.0, 1.0)
    } else {
        Measurement::at_most(0.0, 1.0, Status::Reproduced)
    };
    m.require(
        run.summary.status == "ok",
        format!("150 × 17 run status {}", run.summary.status),
    );
    let (before, after) = (run.at(0.0075), run.at(0.01));
    m.require(
        after.len() >= NY && before.len() == after.len(),
        format!(
            "a whole profile at t = 0.0075 and 0.01 s ({} and {} particles; {NY} rows across)",
            before.len(),
            after.len()
        ),
    );
    let e = errors(run, 0.01);
    let bounds = [0.01, 0.02, 0.03, 0.03, 0.03];
    let names = [
        "vx / v_max",
        "Txy / Txy_wall",
        "Txx / Txx_wall",
        "N1 / N1_wall",
        "Tyy / N1_wall",
    ];
    for k in 0..5 {
        m.detail(format!(
            "{:<15} worst error {:.4} % (bound {} %)",
            names[k],
            100.0 * e[k],
            100.0 * bounds[k]
        ));
    }
    m.value = (0..5).map(|k| e[k] / bounds[k]).fold(0.0, f64::max);
    let change = before
        .iter()
        .zip(&after)
        .map(|(a, b)| (a[2] - b[2]).abs())
        .fold(0.0, f64::max)
        / 4.0;
    let steady = format!(
        "steady: profile change 0.0075 → 0.01 s is {:.4} % of v_max (bound 0.1 %)",
        100.0 * change
    );
    if steady_in_metric {
        m.value = m.value.max(change / 1e-3);
        m.detail(steady);
    } else {
        m.require(change < 1e-3, steady);
    }
    if steady_in_metric {
        m.status = if m.value <= 1.0 {
            Status::Reproduced
        } else {
            Status::NotReproduced
        };
    }
    m.detail(format!(
        "{} steps, {:.1} s wall time; max |ρ − ρ0|/ρ0 (ISPH: number-density drift) = {:.2e}",
        run.summary.steps, run.summary.wall_seconds, run.summary.max_density_deviation
    ));
    m
}

pub fn check_centreline() -> Measurement {
    let run = coarse_run();
    let channel = run.summary.channel.as_ref().expect("channel results");
    let v: f64 = channel.centerline_velocity;
    let analytic = channel.v_max_analytic;
    let mut m = Measurement::at_most((v - analytic).abs() / analytic, 0.01, Status::Refuted);
    m.detail(format!("measured centreline velocity {v:.4} m/s; analytic ρFH²/(8μ) = {analytic:.4} m/s; thesis 3.6 m/s"));
    m.require(
        (3.6 - v).abs() / v > 0.05,
        format!(
            "the thesis's 3.6 m/s is {:.1} % below the measured value",
            100.0 * (v - 3.6) / v
        ),
    );
    m
}

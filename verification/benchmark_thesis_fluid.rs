//! # C32 — the thesis's fluid has no die swell on the benchmark ladder
//!
//! Source: issue item "the thesis fluid on the same ladder … at each ny until it breaks"; the
//! rest-state bound of C20a: with Ψ1 < 0 (DA/Dt lagged) grid-scale noise grows once |Ψ1| exceeds
//! ρ/K_max ∝ ρh² (measured 1.6e-4 Pa s² at h = 0.4 mm, about ρh²), so the thesis's Ψ1 = −4e-3 is
//! beyond it on every lattice with h below about 2 mm. The thesis's die (100 × 13, h = 3.2 mm)
//! lies just inside it; a lattice that resolves the die does not.
//!
//! Goal: show the ill-posedness in the quantity users want: a die-swell ratio per resolution.
//!
//! Setup: study `scenes/studies/benchmark-thesis-fluid.toml`: the benchmark die (die 5 H,
//! extrudate 10 H; the scene's full-stress viscous term, shifting A = 4, no XSPH; WSPH with δ = 0.1)
//! with the thesis's fluid (second-order, form Ab, ρ = 1000 kg/m³, μ = 10 Pa s, Ψ1 = −4e-3 Pa s²,
//! Ψ2 = 0.1 Ψ1) at the thesis's velocity (centreline 6.8 m/s, mean 4.533 m/s; Re = 4.5, De = 0.272)
//! at ny = 5, 6, 7, 8, 10, 20 (h = 1.6 H/ny from 3.2 to 0.8 mm), each to t = 0.15 s, by WSPH from
//! rest and by ISPH from the developed profile with the density-invariance source α = 0.1 (as C30).
//! The Newtonian control is C28's full-stress member (the same scene at ny = 10, Ψ1 = 0, U = 1 m/s).
//!
//! Parameters: each member's outcome (`status`, the time the guard stopped it, `t_end`) and its
//! final smoothed plateau swell (`swell_ratio.final`, present only for a run that reached its end).
//!
//! Acceptance: three statements, each measured: (1) no member of the twelve reaches t_end, so no
//! level gives a final swell (each is stopped by the instability guard); (2) WSPH's time to break
//! falls with every refinement from ny = 5 to 20 (the ρh² law: the growth rate of the unstable
//! modes rises as h falls); (3) the Newtonian control on the ny = 10 lattice runs to t_end with
//! every plateau station measured (so it is the fluid, not the lattice or the scene, that breaks).
//! Metric: the fraction that hold; reproduced only when all do (classified). A negative control
//! (the WSPH ny = 5 member's outcome reversed: made to survive if the guard stopped it, made
//! unstable if it ran to its end) fails or changes the status. Default suite: the twelve runs take about 40 s
//! on one thread (they break early); the control is C28's run. `cargo test --release --test
//! verification -- C32`.

use crate::common::{classify_statements, require_ran, spoiled_fails, study, StudyMember};
use crate::harness::Measurement;

/// The WSPH levels, coarse to fine.
const LEVELS: [usize; 6] = [5, 6, 7, 8, 10, 20];

/// The time the member reached (its end, or where the guard stopped it) \[s\]; NaN without a
/// summary.
fn reached(member: &StudyMember) -> f64 {
    member.summary.as_ref().map_or(f64::NAN, |s| s.t_end)
}

fn measure(members: &[StudyMember], control: &StudyMember) -> Measurement {
    let by = |label: String| members.iter().find(|m| m.label == label);
    let wsph: Vec<Option<&StudyMember>> = LEVELS.iter().map(|n| by(format!("wsph-{n}"))).collect();
    let isph: Vec<Option<&StudyMember>> = LEVELS.iter().map(|n| by(format!("isph-{n}"))).collect();
    let all_present = wsph.iter().chain(&isph).all(Option::is_some);
    let none_survives = all_present
        && members
            .iter()
            .all(|m| m.unstable() && m.final_swell().2 == 0);
    let times: Vec<f64> = wsph.iter().map(|m| m.map_or(f64::NAN, reached)).collect();
    let falls = all_present && times.windows(2).all(|w| w[1] < w[0]);
    let (_, _, control_stations) = control.final_swell();
    let control_runs = control.survived() && control_stations == 9;
    let ms = |t: &[f64]| {
        t.iter()
            .map(|t| format!("{:.3}", t * 1e3))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let isph_times: Vec<f64> = isph.iter().map(|m| m.map_or(f64::NAN, reached)).collect();
    let reached_end: Vec<String> = members
        .iter()
        .filter(|m| !m.unstable())
        .map(|m| format!("{}, final swell {:.4}", m.label, m.final_swell().0))
        .collect();
    let mut m = classify_statements(vec![
        (
            format!(
                "no member reaches t_end = 0.15 s or a final swell ({} of 12 stopped by the guard{})",
                members.iter().filter(|m| m.unstable()).count(),
                if reached_end.is_empty() {
                    String::new()
                } else {
                    format!("; not stopped: {}", reached_end.join("; "))
                }
            ),
            none_survives,
        ),
        (
            format!(
                "WSPH's time to break falls with every refinement, ny = 5, 6, 7, 8, 10, 20: {} ms (ISPH: {} ms)",
                ms(&times),
                ms(&isph_times)
            ),
            falls,
        ),
        (
            format!(
                "the Newtonian control (C28's full-stress member, ny = 10) runs to t_end with {control_stations} of 9 plateau stations"
            ),
            control_runs,
        ),
    ]);
    require_ran(&mut m, members);
    m.require(
        members.len() == 12,
        format!("twelve members ({})", members.len()),
    );
    m.require(control.ran(), "the Newtonian control ran");
    for x in members {
        if let Some(e) = &x.error {
            m.detail(format!("{}: {e}", x.label));
        }
    }
    m
}

pub fn check() -> Measurement {
    let members = study("benchmark-thesis-fluid");
    let control = study("viscous-term")
        .into_iter()
        .find(|m| m.label == "full-stress")
        .expect("C28's study has a full-stress member");
    let mut m = measure(&members, &control);
    // The negative control reverses the WSPH ny = 5 member's outcome: a member stopped by the
    // guard made to run to its end, or one that ran to its end made unstable.
    let reversed = |x: &StudyMember| {
        if x.unstable() {
            let mut y = x.clone();
            y.error = None;
            if let Some(s) = y.summary.as_mut() {
                s.status = "ok".into();
            }
            y
        } else {
            // Stopped before its end: no final swell either.
            let mut y = x.as_unstable();
            if let Some(w) = y.summary.as_mut().and_then(|s| s.swell_ratio.as_mut()) {
                w.final_swell = None;
            }
            y
        }
    };
    let spoiled = spoiled_fails(&members, 0, reversed, |ms| measure(ms, &control), &m);
    m.require(
        spoiled,
        "negative control: the same study with the WSPH ny = 5 member's outcome reversed (stopped by the guard ↔ run to its end) fails or changes the status",
    );
    m
}

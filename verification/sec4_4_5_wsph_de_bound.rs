//! # C20 — the WSPH upper De bound: 0.3 at Re = 5, 0.5 at Re = 10
//!
//! Source: thesis §4.4.5 ("For Reynolds number of 5 and 10, the upper bonds are 0.3, and 0.5";
//! above them particles accumulate at the die exit and the particle distribution fractures);
//! physics.md §3.8 (the explicit, lagged DA/Dt of a second-order fluid with Ψ1 < 0 is unstable
//! to short waves once |Ψ1| exceeds a bound ∝ ρh², independent of the velocity).
//!
//! Goal: find this code's bound in the two Table 4-1 studies, say how the first member beyond
//! it fails, and classify the claim.
//!
//! Setup: as C18 (`scenes/studies/table4-1-re5.toml`: De = 0 … 0.5; `table4-1-re10.toml`:
//! De = 0 … 0.7; the default die-swell scene at 100 × 13 run to steady swell or `time.t_max` =
//! 0.1 s). A member is *stable* when it ran and did not stop on the instability guard; a
//! member whose run errored is neither, and makes the bound unknown (the check fails; a
//! negative control turns the last stable member below the bound into an errored run and
//! requires the check to fail).
//!
//! Parameters: v = 5 and 10 m/s; |Ψ1| = De μH/v up to 1e-2 (Re = 5) and 7e-3 Pa s² (Re = 10).
//!
//! Acceptance: classified. Our bound at a Re is the largest De of the sweep below its first
//! unstable member (a lower bound only, if none is unstable). Metric: max over the two Re of
//! |our bound − the thesis's|; reproduced when ≤ 0.05, half the sweeps' De step of 0.1 there
//! (the bound is then the same sweep point), not reproduced otherwise. The bound is a property
//! of this resolution (physics.md §3.8: refinement lowers it), not of the fluid.
//! Slow (shares the Table 4-1 sweeps with C18 and C19):
//! `cargo test --release --test verification -- --ignored C18 C19 C20`.

use crate::common::{
    bound_line, require_ran, spoiled_fails, stability_bound, table4_1, StudyMember,
};
use crate::harness::Measurement;

/// The classification over the two sweeps `(Re, members, the thesis's bound)`.
fn measure(sweeps: &[(f64, &[StudyMember], f64)]) -> Measurement {
    let mut metric: f64 = 0.0;
    let mut lines = vec![];
    for &(re, members, thesis) in sweeps {
        let (ours, failing) = stability_bound(members);
        // NaN (an errored member) stays NaN: `f64::max` would drop it.
        metric = if ours.is_nan() {
            f64::NAN
        } else {
            metric.max((ours - thesis).abs())
        };
        lines.push(format!(
            "{} (thesis {thesis})",
            bound_line(re, ours, failing)
        ));
        for member in members {
            lines.push(format!("Re = {re}: {}", member.line()));
        }
    }
    let mut m = Measurement::classify_at_most(metric, 0.05);
    for &(_, members, _) in sweeps {
        require_ran(&mut m, members);
    }
    for l in lines {
        m.detail(l);
    }
    m
}

pub fn check() -> Measurement {
    let [(re5, m5, t5), (re10, m10, t10)] = table4_1();
    let mut m = measure(&[(re5, &m5, t5), (re10, &m10, t10)]);
    // Negative control: the last stable member before the Re = 5 bound, errored.
    let k = m5
        .iter()
        .position(|x| !x.survived())
        .unwrap_or(m5.len())
        .max(1)
        - 1;
    let control = spoiled_fails(
        &m5,
        k,
        StudyMember::as_errored,
        |spoiled| measure(&[(re5, spoiled, t5), (re10, &m10, t10)]),
        &m,
    );
    m.require(
        control,
        format!(
            "negative control: the Re = 5 sweep with {} errored fails",
            m5[k].label
        ),
    );
    m
}

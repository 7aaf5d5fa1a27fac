//! # C14 — of the eight constitutive forms, only Ab swells with a realistic N2
//!
//! Source: thesis §4.4.1, fig. 4-6 (the eight forms Aa … Bd at Ψ1 = −4e-3, Ψ2 = 0.1Ψ1: "only
//! Ab" captures swelling); physics.md §3.3 (the viscometric functions of the eight forms: with
//! Ψ1 < 0 every A form but the literal mixed one has N1 = −2Ψ1γ̇² > 0 and every B form but the
//! literal mixed one N1 = Ψ1γ̇² < 0; of the A forms only Ab has a small negative N2, N2/N1 =
//! −0.05).
//!
//! Goal: run the study `scenes/studies/forms.toml` and classify the claim form by form.
//!
//! Setup: the default die-swell scene (100 × 13, v = 6.8 m/s by the start-up controller, run to
//! steady swell, at most `time.t_max` = 0.1 s) with `fluid.form` = Aa … Bd, Ψ1 = −4e-3 Pa s²,
//! Ψ2 = 0.1Ψ1; the eight members run in parallel.
//!
//! Parameters: De = 0.272, Re = 6.8 (the thesis's fig. 4-6 gives no velocity; its F = 18800
//! N/kg is inconsistent with its other velocities, physics.md §6.2, so the default case's
//! velocity is used).
//!
//! Acceptance: classified. A form *swells* when its run reaches steady swell with mean ratio
//! S ≥ 1 + 0.15 (`common::SWELL_TREND_MARGIN`, at least three times the run-to-run noise, C27).
//! Its N2 is *realistic* when, on the final profile across the die at x = 0.185 m,
//! ΣN1 > 0 and −0.3 ≤ ΣN2/ΣN1 ≤ 0 (N2 = T_yy − T_zz = T_yy in 2D; polymer melts and solutions
//! have N2 negative and at most about 30 % of N1). The claim predicts "swells with realistic N2"
//! for Ab and not for the seven others. A form's outcome is *determined* only when its run
//! reaches steady swell: a run stopped by the instability guard (or still unsteady at t_max)
//! measures no swell, so it confirms neither "swells" nor "does not swell". Metric: the fraction
//! of the eight forms whose outcome is determined and as claimed; reproduced only when all are
//! (≥ 1), not reproduced otherwise. Every member must have run (an errored run fails the check);
//! a negative control turns a steady form that matches into an unstable run and requires the
//! metric to fall.
//! Slow (eight full die runs): `cargo test --release --test verification -- --ignored C14`.

use crate::common::{require_ran, study, StudyMember, SWELL_TREND_MARGIN};
use crate::harness::Measurement;

/// −N2/N1 above this is not realistic (see the header).
const MAX_N2_OVER_N1: f64 = 0.3;

/// ΣN2 / ΣN1 and ΣN1 over the final station profile (NaN when the run wrote none).
fn normal_stress_ratio(member: &StudyMember) -> (f64, f64) {
    let rows = member.station();
    if rows.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let n1: f64 = rows.iter().map(|r| r[5]).sum();
    let n2: f64 = rows.iter().map(|r| r[3]).sum();
    (n2 / n1, n1)
}

/// The classification over the study's members.
fn measure(members: &[StudyMember]) -> Measurement {
    let mut matched = 0;
    let mut lines = vec![];
    for member in members {
        let determined = member.steady();
        let swells = determined && member.mean_swell >= 1.0 + SWELL_TREND_MARGIN;
        let (ratio, n1) = normal_stress_ratio(member);
        let realistic = n1 > 0.0 && (-MAX_N2_OVER_N1..=0.0).contains(&ratio);
        let predicted = member.label == "Ab";
        let outcome = swells && realistic;
        let as_claimed = determined && outcome == predicted;
        if as_claimed {
            matched += 1;
        }
        lines.push(format!(
            "{} {}: swells {swells} (steady {}, mean {:.4}), ΣN1 {:.4e} Pa, N2/N1 {:.3}, realistic {realistic}",
            if !determined {
                "[undetermined: no steady swell]"
            } else if as_claimed {
                "[as claimed]"
            } else {
                "[not as claimed]"
            },
            member.label,
            member.steady(),
            member.mean_swell,
            n1,
            ratio,
        ));
    }
    let mut m = Measurement::classify_at_least(matched as f64 / members.len().max(1) as f64, 1.0);
    require_ran(&mut m, members);
    for l in lines {
        m.detail(l);
    }
    for member in members {
        m.detail(member.line());
    }
    m
}

pub fn check() -> Measurement {
    let members = study("forms");
    let mut m = measure(&members);
    // Negative control: a steady form that matches, turned into an unstable run, must lower the
    // metric (an unstable run is no evidence that the form does not swell).
    match members.iter().position(|x| x.steady() && x.label != "Ab") {
        Some(k) => {
            let mut spoiled = members.clone();
            spoiled[k] = members[k].as_unstable();
            let lower = measure(&spoiled).value < m.value;
            m.require(
                lower,
                format!(
                    "negative control: {} made unstable lowers the metric",
                    members[k].label
                ),
            );
        }
        None => {
            m.require(
                false,
                "negative control: a steady form other than Ab to spoil",
            );
        }
    }
    m
}

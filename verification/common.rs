//! Shared set-ups of the verification files: the thesis's particle arrays and quadrature rules.

use nalgebra::Vector2;
use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

/// A named regular particle array `dx × dy` with the thesis rule `h = 1.6 · max(dx, dy)`.
#[derive(Clone, Copy, Debug)]
pub struct Array {
    pub name: &'static str,
    pub dx: f64,
    pub dy: f64,
}

impl Array {
    /// h = `factor` · max(dx, dy).
    pub fn h(&self, factor: f64) -> f64 {
        factor * self.dx.max(self.dy)
    }

    /// Where the probe particle sits: off the lattice origin so that `f_i − f_j` of a quadratic
    /// has linear parts (physics.md §2.5 uses the same offset).
    pub fn centre(&self) -> Vector2<f64> {
        Vector2::new(0.37 * self.dx, -0.21 * self.dy)
    }
}

/// Unit square lattice.
pub const SQUARE: Array = Array {
    name: "square dx = dy",
    dx: 1.0,
    dy: 1.0,
};
/// Die-swell array, 25 across a 0.01 m die, 200 along 0.2 m (thesis §4.4, physics.md §6.1).
pub const DIE: Array = Array {
    name: "die 200x25 (1e-3 x 4e-4 m)",
    dx: 1e-3,
    dy: 4e-4,
};
/// Second-order channel, 300 × 33 over 0.2 × 0.01 m (thesis §4.3.2).
pub const CHANNEL: Array = Array {
    name: "channel 300x33",
    dx: 0.2 / 300.0,
    dy: 0.01 / 33.0,
};
/// Newtonian Poiseuille, 30 × 70 over 5e-4 × 1e-3 m (thesis §4.3.1).
pub const POISEUILLE: Array = Array {
    name: "Poiseuille 30x70",
    dx: 5e-4 / 30.0,
    dy: 1e-3 / 70.0,
};

/// The square lattice and the three thesis arrays.
pub const ARRAYS: [Array; 4] = [SQUARE, DIE, CHANNEL, POISEUILLE];

/// Gauss–Legendre nodes and weights on [-1, 1], 8 points (exact for degree ≤ 15), computed by
/// Newton's method on the Legendre polynomial P_8 (weights 2 / ((1 − t²) P_8'(t)²)).
pub fn gauss_legendre_8() -> [(f64, f64); 8] {
    const N: usize = 8;
    let legendre = |t: f64| {
        // (P_N(t), P_N'(t)) by the three-term recurrence.
        let (mut p0, mut p1) = (1.0, t);
        for k in 2..=N {
            let p2 = ((2 * k - 1) as f64 * t * p1 - (k - 1) as f64 * p0) / k as f64;
            p0 = p1;
            p1 = p2;
        }
        (p1, N as f64 * (t * p1 - p0) / (t * t - 1.0))
    };
    let mut out = [(0.0, 0.0); N];
    for (k, slot) in out.iter_mut().enumerate() {
        let mut t = -(std::f64::consts::PI * (k as f64 + 0.75) / (N as f64 + 0.5)).cos();
        for _ in 0..100 {
            let (p, dp) = legendre(t);
            let step = p / dp;
            t -= step;
            if step.abs() < 1e-16 {
                break;
            }
        }
        let (_, dp) = legendre(t);
        *slot = (t, 2.0 / ((1.0 - t * t) * dp * dp));
    }
    out
}

/// ∫_a^b g(s) ds by 8-point Gauss–Legendre on each unit sub-interval [k, k+1] ⊂ [a, b] (a, b
/// integers). Kernel shapes are polynomials on unit intervals, so with a polynomial weight of
/// degree ≤ 15 − 5 the rule is exact up to rounding.
pub fn integrate_piecewise(a: i32, b: i32, g: impl Fn(f64) -> f64) -> f64 {
    let gl = gauss_legendre_8();
    let mut total = 0.0;
    for k in a..b {
        let (lo, hi) = (k as f64, k as f64 + 1.0);
        let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
        total += gl.iter().map(|&(t, w)| w * g(mid + half * t)).sum::<f64>() * half;
    }
    total
}

/// Relative error of a vector against an exact one (norm-wise).
pub fn rel_err_vec(num: Vector2<f64>, exact: Vector2<f64>) -> f64 {
    (num - exact).norm() / exact.norm()
}

/// One row of a channel `profiles.csv`: (t, y, vx, txx, tyy, txy, n1).
pub type ProfileRow = [f64; 7];

/// A finished scene run: its summary and its profiles.
#[derive(Clone, Debug)]
pub struct SceneRun {
    pub summary: swellsph::run::Summary,
    pub profiles: Vec<ProfileRow>,
    /// The run's output folder (in the run cache).
    pub dir: std::path::PathBuf,
}

impl SceneRun {
    /// The profile rows at output time `t` (to 1e-12 s).
    pub fn at(&self, t: f64) -> Vec<ProfileRow> {
        self.profiles
            .iter()
            .filter(|r| (r[0] - t).abs() < 1e-12)
            .copied()
            .collect()
    }
}

/// Runs a built-in scene with overrides through the real run path (files written into the run
/// cache, then read back), once per process under `tag`: claims that share a run share its
/// result.
pub fn scene_run(tag: &str, scene: &str, sets: &[&str]) -> SceneRun {
    static CACHE: Cache<SceneRun> = OnceLock::new();
    once_per_process(&CACHE, tag, || scene_run_uncached(tag, scene, sets))
}

/// A per-process result cache keyed by name.
type Cache<T> = OnceLock<Mutex<HashMap<String, T>>>;

/// `make()`'s result for `key`, computed once per process (checks run one after another, so
/// the lock is never contended).
fn once_per_process<T: Clone>(cache: &'static Cache<T>, key: &str, make: impl FnOnce() -> T) -> T {
    let cache = cache.get_or_init(|| Mutex::new(HashMap::new()));
    if let Some(r) = cache.lock().unwrap().get(key) {
        return r.clone();
    }
    let value = make();
    cache.lock().unwrap().insert(key.to_string(), value.clone());
    value
}

/// The run cache the verification shares with the figures and the snapshot tests
/// (`target/runs/`, see [`swellsph::cache`]): a run is computed once per resolved scene and
/// library code, whichever of them asks first.
pub fn run_cache() -> swellsph::cache::RunCache {
    swellsph::cache::RunCache::new(
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/runs"),
    )
    // A study member longer than a minute prints a line a minute, after `<study>/<member>`.
    .member_progress(true)
}

fn scene_run_uncached(tag: &str, scene: &str, sets: &[&str]) -> SceneRun {
    // The checks read tables, not ParaView files.
    let sets: Vec<String> = sets
        .iter()
        .map(|s| s.to_string())
        .chain(["output.vtk=false".to_string()])
        .collect();
    let scene = swellsph::scene::Scene::load(scene, &sets).expect("verification scenes are valid");
    let run = run_cache()
        .run(&scene, false, false)
        .unwrap_or_else(|e| panic!("run {tag}: {e}"));
    let (summary, out_dir) = (run.summary, run.dir);
    let text = std::fs::read_to_string(out_dir.join("profiles.csv")).unwrap_or_default();
    let profiles = text
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().expect("number")).collect();
            [v[0], v[1], v[2], v[3], v[4], v[5], v[6]]
        })
        .collect();
    SceneRun {
        summary,
        profiles,
        dir: out_dir,
    }
}

/// One detail line on an ISPH run's pressure solves.
pub fn ppe_line(ppe: &swellsph::run::PpeSummary) -> String {
    format!(
        "PPE ({}): {} solves, {:.1} iterations per solve (max {}), max |∇·v|Δt after projection {:.2e}, number-density drift {:.2e}",
        ppe.method,
        ppe.solves,
        ppe.iterations_mean,
        ppe.iterations_max,
        ppe.max_divergence_dt,
        ppe.max_number_density_drift
    )
}

/// A claim made of statements that each hold or not: the metric is the fraction that hold,
/// reproduced only when all do; each statement is a detail line.
pub fn classify_statements(statements: Vec<(String, bool)>) -> crate::harness::Measurement {
    let held = statements.iter().filter(|(_, ok)| *ok).count();
    let mut m =
        crate::harness::Measurement::classify_at_least(held as f64 / statements.len() as f64, 1.0);
    for (what, ok) in statements {
        m.detail(format!(
            "{} {what}",
            if ok { "[holds]" } else { "[does not hold]" }
        ));
    }
    m
}

/// The five times of thesis fig. 4-4 \[s\].
pub const POISEUILLE_TIMES: [f64; 5] = [0.0225, 0.045, 0.1125, 0.225, 0.45];

/// Max |vx − series| / v_max at each of the five times, for a Poiseuille run.
pub fn poiseuille_errors(run: &SceneRun) -> Vec<f64> {
    let (f, nu, height) = (2e-4, 1e-6, 1e-3);
    POISEUILLE_TIMES
        .iter()
        .map(|&t| {
            let rows = run.at(t);
            assert!(!rows.is_empty(), "no profile at t = {t}");
            let profile = rows.iter().map(|r| (r[1], r[2]));
            swellsph::analytic::poiseuille_profile_error(profile, t, f, nu, height)
        })
        .collect()
}

/// A die-swell study's member outcome: its mean swell ratio (NaN if it has none) and summary.
#[derive(Clone, Debug)]
pub struct StudyMember {
    pub label: String,
    pub mean_swell: f64,
    /// `None` when the run errored (I/O, an invalid scene).
    pub summary: Option<swellsph::run::Summary>,
    /// The error of a run that errored, or the instability guard's diagnostic of one it stopped.
    pub error: Option<String>,
    /// The member's output folder.
    pub dir: std::path::PathBuf,
}

impl StudyMember {
    /// The member's Deborah number (thesis definition; NaN without a summary).
    pub fn deborah(&self) -> f64 {
        self.summary.as_ref().map_or(f64::NAN, |s| s.deborah)
    }

    /// The run ran: it has a summary (a run that errored has none and measures nothing; a run
    /// stopped by the instability guard has one, and its diagnostic in `error`).
    pub fn ran(&self) -> bool {
        self.summary.is_some()
    }

    /// The run ran to its end without the instability guard stopping it (steady or `t_max`).
    pub fn survived(&self) -> bool {
        self.ran() && !self.unstable()
    }

    /// The same member as if its run had errored: for negative controls.
    pub fn as_errored(&self) -> StudyMember {
        StudyMember {
            summary: None,
            error: Some("negative control: an errored run".into()),
            mean_swell: f64::NAN,
            ..self.clone()
        }
    }

    /// The same member as if its run had stopped on the instability guard before steady swell:
    /// for negative controls.
    pub fn as_unstable(&self) -> StudyMember {
        let mut m = self.clone();
        if let Some(s) = m.summary.as_mut() {
            s.status = "unstable".into();
            if let Some(d) = s.die.as_mut() {
                d.steady = false;
            }
        }
        m
    }

    /// The run stopped on the instability guard.
    pub fn unstable(&self) -> bool {
        self.summary
            .as_ref()
            .is_some_and(|s| s.status == "unstable")
    }

    /// The final profile across the die at the profile station, `station.csv` rows
    /// (y, vx, txx, tyy, txy, n1); empty if the run wrote none.
    pub fn station(&self) -> Vec<[f64; 6]> {
        let text = std::fs::read_to_string(self.dir.join("station.csv")).unwrap_or_default();
        text.lines()
            .skip(1)
            .map(|l| {
                let v: Vec<f64> = l.split(',').map(|x| x.parse().expect("number")).collect();
                [v[0], v[1], v[2], v[3], v[4], v[5]]
            })
            .collect()
    }

    /// The member reached steady swell.
    pub fn steady(&self) -> bool {
        self.error.is_none()
            && self
                .summary
                .as_ref()
                .and_then(|s| s.die.as_ref())
                .is_some_and(|d| d.steady)
    }

    /// The swell this member measured: its steady mean swell when it reached steady swell,
    /// else the mean over the last 5 ms it ran (`last_window_swell`: what a broken run measured
    /// before it stopped; NaN when it measured none).
    pub fn measured_swell(&self) -> f64 {
        if self.steady() {
            self.mean_swell
        } else {
            last_window_swell(&self.dir, 0.005)
        }
    }

    /// The final smoothed plateau swell `swell_ratio.final` (mean, spread, stations measured);
    /// NaN and 0 stations without a summary or a plateau.
    pub fn final_swell(&self) -> (f64, f64, usize) {
        self.summary
            .as_ref()
            .and_then(|s| s.swell_ratio.as_ref())
            .and_then(|w| w.final_swell.as_ref())
            .map_or((f64::NAN, f64::NAN, 0), |f| (f.mean, f.spread, f.stations))
    }

    /// The ISPH run's per-step `(t, max_number_density_drift)` from its `ppe.csv`; empty if the
    /// run wrote none (WSPH, an errored run).
    pub fn drift_history(&self) -> Vec<(f64, f64)> {
        let text = std::fs::read_to_string(self.dir.join("ppe.csv")).unwrap_or_default();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
        let col = |name: &str| header.iter().position(|h| *h == name);
        let (Some(t), Some(d)) = (col("t"), col("max_number_density_drift")) else {
            return vec![];
        };
        lines
            .map(|l| {
                let v: Vec<f64> = l.split(',').map(|x| x.parse().expect("number")).collect();
                (v[t], v[d])
            })
            .collect()
    }

    /// One line for the check's details.
    pub fn line(&self) -> String {
        match (&self.summary, &self.error) {
            (Some(s), None) => format!(
                "{}: mean swell {:.4} (stations {}), v_c {:.3} m/s, F {:.1} N/kg, De {:.3}, Re {:.2}, status {}, t {:.4e} s",
                self.label,
                self.mean_swell,
                s.swell_ratio
                    .as_ref()
                    .map(|w| w.ratio.iter().map(|r| format!("{r:.4}")).collect::<Vec<_>>().join(", "))
                    .unwrap_or_default(),
                s.centerline_velocity,
                s.die.as_ref().map_or(f64::NAN, |d| d.body_force),
                s.deborah,
                s.reynolds,
                s.status,
                s.t_end
            ),
            (_, Some(e)) => format!("{}: failed: {e}", self.label),
            (None, None) => format!("{}: no result", self.label),
        }
    }
}

/// The mean of the finite `mean_swell` samples of a die run's `history.csv` over the last
/// `window` seconds it reached (NaN when there is none).
pub fn last_window_swell(dir: &std::path::Path, window: f64) -> f64 {
    let text = std::fs::read_to_string(dir.join("history.csv")).unwrap_or_default();
    let rows: Vec<(f64, f64)> = text
        .lines()
        .skip(1)
        .filter_map(|l| {
            let v: Vec<f64> = l
                .split(',')
                .map(|x| x.parse().unwrap_or(f64::NAN))
                .collect();
            (v.len() > 3).then(|| (v[0], v[3]))
        })
        .collect();
    let Some(t_last) = rows.last().map(|r| r.0) else {
        return f64::NAN;
    };
    let recent: Vec<f64> = rows
        .iter()
        .filter(|r| r.0 > t_last - window && r.1.is_finite())
        .map(|r| r.1)
        .collect();
    if recent.is_empty() {
        f64::NAN
    } else {
        recent.iter().sum::<f64>() / recent.len() as f64
    }
}

/// A trend claim between members compared by `measured_swell`: a member without steady swell
/// cannot reproduce it, so the status is forced to not reproduced (with a detail naming the
/// member), while the metric still says what the runs measured.
pub fn not_steady_not_reproduced(m: &mut crate::harness::Measurement, members: &[StudyMember]) {
    for x in members.iter().filter(|x| !x.steady()) {
        m.status = swellsph::register::Status::NotReproduced;
        m.detail(format!(
            "{} has no steady swell: the metric uses its mean swell over the 5 ms before it stopped, {:.4}",
            x.label,
            x.measured_swell()
        ));
    }
}

/// Runs the sweep file `scenes/studies/<name>.toml` (its members in parallel, through the run
/// cache, the study's tables `sweep.csv` and `sweep.md` under `target/verification/<name>/`)
/// and returns its members in file order, once per process:
/// claims that share a study share its runs.
pub fn study(name: &str) -> Vec<StudyMember> {
    static CACHE: Cache<Vec<StudyMember>> = OnceLock::new();
    once_per_process(&CACHE, name, || study_uncached(name))
}

fn study_uncached(name: &str) -> Vec<StudyMember> {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut sweep = swellsph::sweep::Sweep::load(&root.join(format!("scenes/studies/{name}.toml")))
        .expect("study files are valid");
    // The checks read tables, not ParaView files.
    for (_, scene) in sweep.scenes.iter_mut() {
        *scene = scene
            .clone()
            .with_overrides(&["output.vtk=false".to_string()])
            .expect("output.vtk is a key");
    }
    let out = root.join("target/verification").join(name);
    sweep
        .run_cached(&run_cache(), &out, |_| {})
        .expect("study outputs can be written")
        .into_iter()
        .map(|r| StudyMember {
            mean_swell: r
                .summary
                .as_ref()
                .and_then(|s| s.swell_ratio.as_ref())
                .map_or(f64::NAN, |w| w.mean),
            dir: r.dir,
            label: r.label,
            summary: r.summary,
            error: r.error,
        })
        .collect()
}

/// The trend margin of the die-swell claims: a difference of steady mean swell ratios below it
/// is not a trend. Claim C27 checks that it is at least three times the run-to-run noise of a
/// steady mean swell, measured over three runs of the default die that differ only in the
/// start-up controller's gain: their steady mean swells spread over 0.044 (2026-12-18), so
/// three times the noise is 0.132, and the margin is that rounded up. Until 2026-12-18 the
/// margin was 0.02, from one pair of runs that differed by 0.0055; the three runs refuted it.
pub const SWELL_TREND_MARGIN: f64 = 0.15;

/// The Table 4-1 sweeps (thesis §4.4.5): `(Re, its study's members, the top of the thesis's
/// De range, which is also its reported WSPH bound)`, for Re = 5 and Re = 10.
/// A sweep's stability bound: the largest De below its first unstable member (0 if the first
/// member fails; the last member's De, a lower bound only, if none fails), and that member.
/// A member that did not run (an error) makes the bound unknown (NaN, with that member): it is
/// neither stable nor unstable, so it cannot count as either.
pub fn stability_bound(members: &[StudyMember]) -> (f64, Option<&StudyMember>) {
    match members.iter().position(|m| !m.survived()) {
        Some(k) if !members[k].ran() => (f64::NAN, Some(&members[k])),
        Some(0) => (0.0, Some(&members[0])),
        Some(k) => (members[k - 1].deborah(), Some(&members[k])),
        None => (members.last().map_or(f64::NAN, |m| m.deborah()), None),
    }
}

/// Requires every member of a study to have run (an errored member is no evidence either way).
pub fn require_ran(m: &mut crate::harness::Measurement, members: &[StudyMember]) {
    let failed: Vec<&str> = members
        .iter()
        .filter(|x| !x.ran())
        .map(|x| x.label.as_str())
        .collect();
    m.require(
        !members.is_empty() && failed.is_empty(),
        format!(
            "every member ran ({} members{})",
            members.len(),
            if failed.is_empty() {
                String::new()
            } else {
                format!("; errored: {}", failed.join(", "))
            }
        ),
    );
}

/// A two-member comparison of final smoothed swells (`(mean, spread, stations)` of
/// [`StudyMember::final_swell`], NaN for a missing member): `classify(S_a, S_b)` gives the
/// measurement, which then requires what every such claim does: every member ran, members `a`
/// and `b` ran to t_end without the instability guard stopping them, and all nine plateau
/// stations were measured in both; its details give the two final swells and every member's
/// line. Returns the measurement and the two final swells.
pub fn final_swell_pair(
    members: &[StudyMember],
    (a, b): (&str, &str),
    classify: impl FnOnce(f64, f64) -> crate::harness::Measurement,
) -> (
    crate::harness::Measurement,
    (f64, f64, usize),
    (f64, f64, usize),
) {
    let by = |label: &str| members.iter().find(|m| m.label == label);
    let (m_a, m_b) = (by(a), by(b));
    let nan = (f64::NAN, f64::NAN, 0);
    let (s_a, s_b) = (
        m_a.map_or(nan, StudyMember::final_swell),
        m_b.map_or(nan, StudyMember::final_swell),
    );
    let mut m = classify(s_a.0, s_b.0);
    require_ran(&mut m, members);
    m.require(
        [m_a, m_b]
            .iter()
            .all(|x| x.is_some_and(StudyMember::survived)),
        format!("members {a} and {b} ran to t_end without the instability guard stopping them"),
    );
    m.require(
        s_a.2 == 9 && s_b.2 == 9,
        format!(
            "every plateau station measured ({} and {} of 9)",
            s_a.2, s_b.2
        ),
    );
    m.detail(format!(
        "final smoothed swell: {a} {:.4} (spread {:.4}), {b} {:.4} (spread {:.4})",
        s_a.0, s_a.1, s_b.0, s_b.1
    ));
    for x in members {
        m.detail(x.line());
    }
    (m, s_a, s_b)
}

/// The final swells `(mean, spread, stations)` of the members `labels` (NaN and no station for a
/// missing one), in that order.
pub fn final_swells(members: &[StudyMember], labels: &[&str]) -> Vec<(f64, f64, usize)> {
    labels
        .iter()
        .map(|label| {
            members
                .iter()
                .find(|m| m.label == *label)
                .map_or((f64::NAN, f64::NAN, 0), StudyMember::final_swell)
        })
        .collect()
}

/// The conditions of a study of final swells (`swell`, of [`final_swells`] for `labels`): every
/// member ran, exactly `labels.len()` members and each to t_end without the instability guard,
/// every plateau station of every member measured; then the swells as a detail.
pub fn require_final_swells(
    m: &mut crate::harness::Measurement,
    members: &[StudyMember],
    labels: &[&str],
    swell: &[(f64, f64, usize)],
) {
    require_ran(m, members);
    m.require(
        members.len() == labels.len() && members.iter().all(StudyMember::survived),
        format!(
            "all {} members ran to t_end without the instability guard stopping them",
            labels.len()
        ),
    );
    m.require(
        swell.iter().all(|s| s.2 == 9),
        format!(
            "every plateau station measured ({:?} of 9)",
            swell.iter().map(|s| s.2).collect::<Vec<_>>()
        ),
    );
    m.detail(format!(
        "final smoothed swell of {}: {}",
        labels.join(", "),
        swell
            .iter()
            .map(|s| format!("{:.4} (spread {:.4})", s.0, s.1))
            .collect::<Vec<_>>()
            .join(", ")
    ));
}

/// Negative control: `measure` applied to `members` with one of them turned by `spoil` must
/// fail its checks or change its outcome from `outcome`; the detail names the spoiled member.
pub fn spoiled_fails(
    members: &[StudyMember],
    k: usize,
    spoil: impl Fn(&StudyMember) -> StudyMember,
    measure: impl Fn(&[StudyMember]) -> crate::harness::Measurement,
    outcome: &crate::harness::Measurement,
) -> bool {
    let mut spoiled = members.to_vec();
    spoiled[k] = spoil(&members[k]);
    let m = measure(&spoiled);
    !m.failures.is_empty() || !m.primary_ok() || m.status != outcome.status
}

/// Runs study `name`, measures it, and adds the negative control: the same study with member
/// `label` (the first one if none has it) turned unstable must fail (`what` names the member).
pub fn study_with_unstable_control(
    name: &str,
    label: &str,
    measure: impl Fn(&[StudyMember]) -> crate::harness::Measurement,
    what: &str,
) -> crate::harness::Measurement {
    let members = study(name);
    let mut m = measure(&members);
    let k = members.iter().position(|x| x.label == label).unwrap_or(0);
    let control = spoiled_fails(&members, k, StudyMember::as_unstable, &measure, &m);
    m.require(
        control,
        format!("negative control: the same study with {what} unstable fails"),
    );
    m
}

/// One line on a sweep's bound: its value and how the first member beyond it fails.
pub fn bound_line(re: f64, bound: f64, failing: Option<&StudyMember>) -> String {
    match failing {
        Some(f) => format!(
            "Re = {re}: bound De = {bound:.2}; De = {:.2} fails: {}",
            f.deborah(),
            f.error.as_deref().unwrap_or("unstable")
        ),
        None => format!("Re = {re}: no member unstable: bound ≥ De = {bound:.2}"),
    }
}

pub fn table4_1() -> [(f64, Vec<StudyMember>, f64); 2] {
    [
        (5.0, study("table4-1-re5"), 0.3),
        (10.0, study("table4-1-re10"), 0.5),
    ]
}

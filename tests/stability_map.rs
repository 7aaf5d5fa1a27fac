//! The stability map of the die swell (ignored: hours on 2 cores). For WSPH and ISPH, with the
//! `DA/Dt` term lagged and semi-implicit, at Re = 5 and 10 (v = 5 and 10 m/s through the start-up
//! controller, H = 0.01 m, μ = 10 Pa s): the largest De = |Ψ1| v/(μH) whose run of the default
//! die (100 × 13, `time.t_max` = 0.1 s) reaches steady swell, by bisection on De inside a bracket
//! whose ends are checked (lower end steady, upper end not; a steady upper end moves the bracket
//! to [hi, 2 hi] until a run fails or De = 1.6). Brackets: the lagged ones from the
//! Table 4-1 sweeps (claims C20, C21); the semi-implicit ones from De = 0 to the lagged bound's
//! sweep point (claim C20b: the semi-implicit treatment lowers the short-wave bound).
//!
//! Output: `verification/stability-map.csv`, one row per curve, rewritten as each curve
//! finishes: `solver,treatment,re,velocity,de_steady,de_failed,psi1_steady,psi1_failed,runs,
//! status_failed,code,failure` (`code`: the [`CODE_ID`] of the library that measured the row;
//! `failure`: how the run at `de_failed` broke: the failure record's
//! what, field, value, time and place, or its status when it did not break but did not become
//! steady by `t_max`). Runs go through the run cache of the verification (`target/runs/`), so an
//! interrupted map continues where it stopped, as long as the library code is the same.
//!
//! `cargo test --release --test stability_map -- --ignored --nocapture`

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use swellsph::cache::{RunCache, CODE_ID};
use swellsph::run::Summary;
use swellsph::scene::Scene;

/// Die width H \[m\] and viscosity μ \[Pa s\] of the default die scene.
const H: f64 = 0.01;
const MU: f64 = 10.0;

struct Curve {
    solver: &'static str,
    treatment: &'static str,
    velocity: f64,
    /// Bracket on De: `lo` expected steady, `hi` expected not.
    lo: f64,
    hi: f64,
    /// Bisection halvings.
    halvings: usize,
}

/// In the order the two workers take them: the long WSPH curves first (10–20 min per member),
/// so that an interrupted map has measured them; then the quick ISPH curves (1–3 min per member).
const CURVES: [Curve; 8] = [
    Curve {
        solver: "wsph",
        treatment: "lagged",
        velocity: 5.0,
        lo: 0.2,
        hi: 0.3,
        halvings: 3,
    },
    Curve {
        solver: "wsph",
        treatment: "lagged",
        velocity: 10.0,
        lo: 0.4,
        hi: 0.5,
        halvings: 3,
    },
    Curve {
        solver: "wsph",
        treatment: "semi-implicit",
        velocity: 5.0,
        lo: 0.0,
        hi: 0.2,
        halvings: 4,
    },
    Curve {
        solver: "wsph",
        treatment: "semi-implicit",
        velocity: 10.0,
        lo: 0.0,
        hi: 0.4,
        halvings: 4,
    },
    Curve {
        solver: "isph",
        treatment: "semi-implicit",
        velocity: 10.0,
        lo: 0.0,
        hi: 0.05,
        halvings: 4,
    },
    Curve {
        solver: "isph",
        treatment: "lagged",
        velocity: 5.0,
        lo: 0.1,
        hi: 0.2,
        halvings: 3,
    },
    Curve {
        solver: "isph",
        treatment: "lagged",
        velocity: 10.0,
        lo: 0.05,
        hi: 0.1,
        halvings: 3,
    },
    Curve {
        solver: "isph",
        treatment: "semi-implicit",
        velocity: 5.0,
        lo: 0.0,
        hi: 0.1,
        halvings: 4,
    },
];

/// Ψ1 of `de` at `velocity`, rounded to 12 significant digits so that a De of a sweep file
/// gives the same scene (and cache entry) as the file's Ψ1.
fn psi1(de: f64, velocity: f64) -> f64 {
    let v = -de * MU * H / velocity;
    format!("{v:.11e}").parse::<f64>().expect("a number") + 0.0
}

fn member(c: &Curve, de: f64) -> Scene {
    let sets: Vec<String> = vec![
        "time.t_max=0.1".into(),
        format!("forcing.target_velocity={}", c.velocity),
        format!("fluid.psi1={}", psi1(de, c.velocity)),
        format!("solver.kind={}", c.solver),
        format!("solver.psi1_treatment={}", c.treatment),
        "output.vtk=false".into(),
    ];
    Scene::load("die-swell", &sets).expect("a valid member")
}

/// Runs (or reads from the cache) the member at `de`: whether it reached steady swell.
fn steady(cache: &RunCache, c: &Curve, de: f64, runs: &mut usize) -> (bool, Summary) {
    *runs += 1;
    let run = cache.run(&member(c, de), false, false).unwrap_or_else(|e| {
        panic!(
            "{} {} v = {} De = {de}: {e}",
            c.solver, c.treatment, c.velocity
        )
    });
    let ok = run.summary.status == "ok" && run.summary.die.as_ref().is_some_and(|d| d.steady);
    eprintln!(
        "  {} {} Re = {} De = {de:.4}: {} (t = {:.4e} s){}",
        c.solver,
        c.treatment,
        c.velocity,
        run.summary.status,
        run.summary.t_end,
        if run.fresh { "" } else { " [cached]" }
    );
    (ok, run.summary)
}

/// How a run that did not reach steady swell ended.
fn failure_line(s: &Summary) -> String {
    match &s.failure {
        Some(f) => format!(
            "{} {}{} at t = {} s{}: {}",
            f.what,
            f.field.clone().unwrap_or_default(),
            f.value.map(|v| format!(" = {v:.4e}")).unwrap_or_default(),
            f.time.map_or("?".into(), |t| format!("{t:.4e}")),
            match (f.x, f.y) {
                (Some(x), Some(y)) => format!(", x = {x:.4} m, y = {y:.4} m"),
                _ => String::new(),
            },
            f.why
        ),
        None => format!(
            "{}: {}",
            s.status,
            s.message
                .clone()
                .unwrap_or_else(|| "no failure record".into())
        ),
    }
}

/// Upper ends tried beyond a steady `hi`: doubled until this De.
const DE_CAP: f64 = 1.6;

/// One curve's row of the CSV.
fn bisect(cache: &RunCache, c: &Curve) -> String {
    let mut runs = 0;
    let (lo_ok, _) = steady(cache, c, c.lo, &mut runs);
    // A steady upper end moves the bracket up: [hi, 2 hi], until a run fails or De = DE_CAP.
    let (mut lo_end, mut hi_end) = (c.lo, c.hi);
    let (mut hi_ok, mut hi_summary) = steady(cache, c, hi_end, &mut runs);
    while lo_ok && hi_ok && 2.0 * hi_end <= DE_CAP {
        lo_end = hi_end;
        hi_end *= 2.0;
        (hi_ok, hi_summary) = steady(cache, c, hi_end, &mut runs);
    }
    let re = c.velocity; // Re = ρ v H/μ = v here
    let row = |de_s: f64, de_f: f64, runs: usize, failed: Option<&Summary>| {
        format!(
            "{},{},{re},{},{de_s},{de_f},{:e},{:e},{runs},{},{CODE_ID},\"{}\"",
            c.solver,
            c.treatment,
            c.velocity,
            psi1(de_s, c.velocity),
            psi1(de_f, c.velocity),
            failed.map_or("".into(), |s| s.status.clone()),
            failed
                .map_or("bracket: lower end not steady".into(), failure_line)
                .replace('"', "'")
        )
    };
    if !lo_ok {
        return row(f64::NAN, c.lo, runs, None);
    }
    if hi_ok {
        return format!(
            "{},{},{re},{},{},NaN,{:e},NaN,{runs},,{CODE_ID},\"bracket: upper end steady (bound ≥ {})\"",
            c.solver,
            c.treatment,
            c.velocity,
            hi_end,
            psi1(hi_end, c.velocity),
            hi_end
        );
    }
    let (mut lo, mut hi, mut failed) = (lo_end, hi_end, hi_summary);
    for _ in 0..c.halvings {
        let mid = format!("{:.6}", 0.5 * (lo + hi))
            .parse::<f64>()
            .expect("a number");
        let (ok, s) = steady(cache, c, mid, &mut runs);
        if ok {
            lo = mid;
        } else {
            hi = mid;
            failed = s;
        }
    }
    row(lo, hi, runs, Some(&failed))
}

/// The curve's name for `SWELLSPH_MAP_ONLY` and for matching rows of an earlier map.
fn label(c: &Curve) -> String {
    format!("{} {} {}", c.solver, c.treatment, c.velocity)
}

/// The same curve's name read from a CSV row (`solver,treatment,re,velocity,…`).
fn row_label(row: &str) -> String {
    let f: Vec<&str> = row.splitn(5, ',').collect();
    let v = f
        .get(3)
        .and_then(|v| v.parse::<f64>().ok())
        .unwrap_or(f64::NAN);
    format!("{} {} {v}", f[0], f.get(1).unwrap_or(&""))
}

const HEADER: &str = "solver,treatment,re,velocity,de_steady,de_failed,psi1_steady,psi1_failed,runs,status_failed,code,failure";

#[test]
#[ignore = "hours on 2 cores: run with --ignored"]
fn stability_map() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let cache = RunCache::new(root.join("target/runs"));
    let path = root.join("verification/stability-map.csv");
    // `SWELLSPH_MAP_ONLY=wsph` (a substring of "solver treatment velocity", e.g. "isph lagged",
    // "semi-implicit 10") measures only the matching curves; the rows of the others are kept
    // from the existing CSV (each row names the code that measured it in `code`).
    let only = std::env::var("SWELLSPH_MAP_ONLY").unwrap_or_default();
    let earlier = std::fs::read_to_string(&path).unwrap_or_default();
    let earlier: Vec<&str> = if earlier.lines().next() == Some(HEADER) {
        earlier.lines().skip(1).collect()
    } else {
        vec![]
    };
    let rows: Vec<Option<String>> = CURVES
        .iter()
        .map(|c| {
            earlier
                .iter()
                .find(|r| row_label(r) == label(c))
                .map(|r| r.to_string())
        })
        .collect();
    let todo: Vec<usize> = (0..CURVES.len())
        .filter(|&k| label(&CURVES[k]).contains(only.as_str()))
        .collect();
    assert!(
        !todo.is_empty(),
        "SWELLSPH_MAP_ONLY = {only:?} matches no curve"
    );
    let rows = Mutex::new(rows);
    let next = AtomicUsize::new(0);
    let write = |rows: &[Option<String>]| {
        let mut text = format!("{HEADER}\n");
        for r in rows.iter().flatten() {
            text.push_str(r);
            text.push('\n');
        }
        swellsph::output::write_atomic(&path, text.as_bytes()).expect("the map is written");
    };
    // Two workers take the curves in order; each run parallelises its own loops.
    rayon::scope(|s| {
        for _ in 0..2 {
            s.spawn(|_| loop {
                let n = next.fetch_add(1, Ordering::SeqCst);
                let Some(&k) = todo.get(n) else { break };
                let row = bisect(&cache, &CURVES[k]);
                eprintln!("{row}");
                let mut rows = rows.lock().expect("no poisoned lock");
                rows[k] = Some(row);
                write(&rows);
            });
        }
    });
    let rows = rows.into_inner().expect("no poisoned lock");
    assert!(todo.iter().all(|&k| rows[k].is_some()));
    println!("{}", std::fs::read_to_string(&path).unwrap());
}

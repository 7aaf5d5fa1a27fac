//! The die-swell scene: a short run writes every die output, and a run with inflow insertion and
//! outflow removal does not depend on the thread count. (Its keys' validation is in
//! `scene_validation.rs`.)

use swellsph::run::{run, RunOptions, Summary};
use swellsph::scene::{Scene, SceneError};

fn load(sets: &[&str]) -> Result<Scene, SceneError> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scene::load("die-swell", &sets)
}

use crate::common;
/// The coarse die: 25 × 7 particles over a 0.05 m die, outflow limit 0.03 m past the exit.
use crate::common::COARSE_DIE as COARSE;

/// The coarse die ([`COARSE`]) run for `t_end` with `threads` threads.
fn short_run(tag: &str, threads: usize, t_end: f64) -> (Summary, std::path::PathBuf) {
    short_run_with(tag, threads, t_end, &[])
}

/// [`short_run`] with extra scene overrides.
fn short_run_with(
    tag: &str,
    threads: usize,
    t_end: f64,
    extra: &[&str],
) -> (Summary, std::path::PathBuf) {
    let t_end = format!("time.t_end={t_end}");
    let mut sets = COARSE.to_vec();
    sets.extend_from_slice(&[&t_end, "output.times=[0.0005]"]);
    sets.extend_from_slice(extra);
    let scene = load(&sets).expect("valid");
    common::run_quiet(&scene, &format!("die-{tag}"), threads)
}

#[test]
fn a_short_die_run_writes_every_output() {
    let (s, dir) = short_run("outputs", 2, 2e-3);
    assert_eq!(s.status, "ok");
    for f in [
        "summary.json",
        "swell.csv",
        "surface.csv",
        "station.csv",
        "history.csv",
        "particles.csv",
        "particles.pvd",
    ] {
        assert!(dir.join(f).is_file(), "missing {f}");
    }
    let head = |f: &str| {
        std::fs::read_to_string(dir.join(f))
            .unwrap()
            .lines()
            .next()
            .unwrap()
            .to_string()
    };
    assert_eq!(head("swell.csv"), "t,x,ratio,mean,smoothed");
    assert_eq!(head("surface.csv"), "x,y_top,y_bottom");
    assert_eq!(head("station.csv"), "y,vx,txx,tyy,txy,n1");
    assert_eq!(head("particles.csv"), "x,y,kind,vx,vy,rho,p,txx,tyy,txy");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["swell_ratio"]["x"].as_array().unwrap().len(), 3);
    assert!(json["centerline_velocity"].as_f64().unwrap() > 0.0);
    assert!(
        json["die"]["inserted"].as_u64().unwrap() > 0,
        "the buffer fed the die"
    );
    // One station row per particle row across the die at the profile station.
    let rows = std::fs::read_to_string(dir.join("station.csv")).unwrap();
    assert_eq!(rows.lines().count(), 1 + 7);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_die_run_does_not_depend_on_the_thread_count() {
    // Long enough for insertion and removal (the outflow limit is 0.03 m past the exit).
    // (Measured: the front reaches the limit between 6 and 8 ms; 16 particles removed by 8 ms.)
    let (a, da) = short_run("t1", 1, 8e-3);
    let (b, db) = short_run("t2", 2, 8e-3);
    assert!(
        a.die.as_ref().unwrap().removed > 0,
        "particles were removed"
    );
    for f in ["swell.csv", "surface.csv", "station.csv", "history.csv"] {
        let ta = std::fs::read_to_string(da.join(f)).unwrap();
        let tb = std::fs::read_to_string(db.join(f)).unwrap();
        assert!(ta == tb, "{f} differs between 1 and 2 threads");
    }
    assert_eq!(a.swell_ratio, b.swell_ratio);
    let _ = std::fs::remove_dir_all(&da);
    let _ = std::fs::remove_dir_all(&db);
}

#[test]
fn an_isph_die_run_logs_every_pressure_solve() {
    let (s, dir) = short_run_with("isph", 2, 1e-3, &["solver.kind=isph", "fluid.psi1=0"]);
    assert_eq!(s.status, "ok");
    let ppe = s
        .ppe
        .as_ref()
        .expect("an ISPH run summarises its pressure solves");
    assert_eq!(ppe.solves, s.steps, "one solve per step");
    assert!(ppe.iterations_mean > 0.0 && ppe.iterations_max >= 1);
    assert!(ppe.residual_max.is_finite());
    // The share is a fraction of the run's wall time, and the solve did take time.
    assert!(ppe.solve_seconds > 0.0 && ppe.solve_share > 0.0 && ppe.solve_share < 1.0);
    let log = std::fs::read_to_string(dir.join("ppe.csv")).unwrap();
    assert_eq!(
        log.lines().count(),
        1 + s.steps,
        "a header and one row per step"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert!(json["ppe"]["solve_share"].as_f64().is_some());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_unstable_die_run_keeps_its_outputs_and_writes_its_last_state() {
    // Ψ1 = −0.5 Pa s² on the coarse die: the lagged Ψ1 term is far past its bound (C20: the
    // critical |Ψ1| at this resolution is of order 1e-2), so the run fails within its first
    // millisecond.
    let mut sets = COARSE.to_vec();
    sets.extend_from_slice(&[
        "fluid.psi1=-0.5",
        "time.t_end=5e-3",
        "output.times=[0.0005]",
    ]);
    let scene = load(&sets).expect("valid");
    let dir = std::env::temp_dir().join(format!("swellsph-die-unstable-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let opts = RunOptions::quiet(dir.clone());
    let err = run(&scene, &opts).expect_err("the run goes unstable");
    let swellsph::run::RunError::Unstable(message, summary) = err else {
        panic!("expected an unstable stop, got {err}");
    };
    assert_eq!(summary.status, "unstable");
    assert!(
        summary.t_end < 5e-3,
        "stopped before t_end: {}",
        summary.t_end
    );
    assert!(!message.is_empty());
    // The series so far, the summary, and the state at the stop (surface, station, particles).
    for f in [
        "summary.json",
        "swell.csv",
        "history.csv",
        "surface.csv",
        "station.csv",
        "particles.csv",
    ] {
        assert!(dir.join(f).is_file(), "missing {f}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["status"], "unstable");
    // The diagnosis as data: the failed step, the particle, the field and its value.
    let failure = &json["failure"];
    assert_eq!(failure["what"], "field", "{failure}");
    assert_eq!(
        failure["step"].as_u64(),
        Some(summary.steps as u64),
        "{failure}"
    );
    assert!(failure["particle"].as_u64().is_some(), "{failure}");
    assert!(
        failure["field"]
            .as_str()
            .is_some_and(|f| message.contains(f)),
        "{failure}"
    );
    let rows = std::fs::read_to_string(dir.join("station.csv")).unwrap();
    assert_eq!(rows.lines().next(), Some("y,vx,txx,tyy,txy,n1"));
    let _ = std::fs::remove_dir_all(&dir);
}

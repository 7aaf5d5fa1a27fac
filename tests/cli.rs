//! The `swellsph` binary: its commands do real work and exit 0; bad input exits 2. (The default
//! command, the die-swell run, is exercised through the library by verification claim C22a.)

use std::process::Command;

#[test]
fn report_command_runs_the_foundation_report() {
    let out = Command::new(env!("CARGO_BIN_EXE_swellsph"))
        .arg("report")
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("Kernels (2D)"), "{text}");
    assert!(text.contains("Neighbour search: 5000 particles"), "{text}");
    assert!(text.contains("Claims register"), "{text}");
}

#[test]
fn register_command_prints_the_rendered_register() {
    // Whether CLAIMS.md is current is the verification harness's check; here: the command works
    // and renders every registered claim.
    let out = Command::new(env!("CARGO_BIN_EXE_swellsph"))
        .arg("register")
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.starts_with("# Claims register"));
    for c in swellsph::register::Register::embedded().claim {
        assert!(text.contains(&format!("| {} |", c.id)), "missing {}", c.id);
    }
}

#[test]
fn unknown_subcommand_exits_2() {
    let out = Command::new(env!("CARGO_BIN_EXE_swellsph"))
        .arg("frobnicate")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

fn swellsph(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_swellsph"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn scenes_lists_the_built_ins() {
    let out = swellsph(&["scenes"]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("poiseuille-newtonian") && text.contains("channel-second-order"),
        "{text}"
    );
}

#[test]
fn bad_scenes_exit_2_naming_the_key() {
    let cases: &[(&[&str], &str)] = &[
        (
            &["check", "poiseuille-newtonian", "--set", "fluid.density=-1"],
            "fluid.density",
        ),
        (
            &["check", "poiseuille-newtonian", "--set", "fluid.densty=1"],
            "fluid.densty",
        ),
        (
            &[
                "check",
                "poiseuille-newtonian",
                "--set",
                "fluid.viscosity=\"thick\"",
            ],
            "fluid.viscosity",
        ),
        (
            &[
                "run",
                "poiseuille-newtonian",
                "--set",
                "resolution.h_factor=7",
            ],
            "resolution.h_factor",
        ),
        (
            &["run", "poiseuille-newtonian", "--set", "output.times=[1.0]"],
            "output.times",
        ),
        (
            &[
                "run",
                "poiseuille-newtonian",
                "--set",
                "solver.kind=isph",
                "--set",
                "solver.stress_divergence=1",
            ],
            "solver.stress_divergence",
        ),
        (&["show", "no-such-scene"], "no-such-scene"),
        (
            &["run", "poiseuille-newtonian", "--threads", "0"],
            "--threads",
        ),
    ];
    for (args, key) in cases {
        let out = swellsph(args);
        let err = String::from_utf8(out.stderr).unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(key),
            "{args:?}: message does not name `{key}`: {err}"
        );
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn show_applies_overrides_and_round_trips() {
    let out = swellsph(&[
        "show",
        "channel-second-order",
        "--set",
        "fluid.psi1=-1e-3",
        "--set",
        "output.times=[0.001,0.002]",
    ]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let scene: swellsph::scene::Scene = toml::from_str(&text).unwrap();
    assert_eq!(scene.fluid.psi1, -1e-3);
    assert_eq!(scene.output.times, vec![0.001, 0.002]);
}

#[test]
fn check_prints_the_derived_numbers() {
    let out = swellsph(&["check", "poiseuille-newtonian"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for needle in ["2100 fluid", "viscous bound", "sound speed", "Re = 0.0250"] {
        assert!(text.contains(needle), "missing `{needle}`: {text}");
    }
}

#[test]
fn a_short_run_writes_every_output() {
    let dir = std::env::temp_dir().join(format!("swellsph-cli-run-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = swellsph(&[
        "run",
        "poiseuille-newtonian",
        "--out",
        dir.to_str().unwrap(),
        "--set",
        "time.t_end=0.001",
        "--set",
        "output.times=[0.0005]",
        "--threads",
        "1",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "ok");
    assert_eq!(summary["particles"]["fluid"], 2100);
    let profiles = std::fs::read_to_string(dir.join("profiles.csv")).unwrap();
    assert!(profiles.starts_with("t,y,vx,txx,tyy,txy,n1\n"));
    // Two blocks (t = 0.0005 and the final 0.001), one row per fluid row at mid-length.
    assert_eq!(profiles.lines().count(), 1 + 2 * 70);
    let pvd = std::fs::read_to_string(dir.join("particles.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 2);
    assert!(dir.join("vtk/particles_0001.vtp").is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bench_reports_the_cost_per_particle_step_and_the_passes() {
    let dir = std::env::temp_dir().join(format!("swellsph-bench-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = swellsph(&[
        "bench",
        "poiseuille-newtonian",
        "--steps",
        "20",
        "--threads",
        "1",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("ns per particle-step"), "{text}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("bench.json")).unwrap()).unwrap();
    // The thesis Poiseuille: 30 × 70 fluid + 360 wall and dummy particles, the PySPH case's N.
    assert_eq!(json["particles_total"], 2460);
    assert_eq!(json["steps"], 20);
    assert_eq!(json["threads"], 1);
    assert!(json["ns_per_particle_step"].as_f64().unwrap() > 0.0);
    assert!(json["pair_visits_per_second"].as_f64().unwrap() > 0.0);
    let passes: Vec<&str> = json["passes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["pass"].as_str().unwrap())
        .collect();
    // A Newtonian channel: no stress pass, no free surface; the rest of the loop as `other`.
    assert!(
        passes.contains(&"neighbours") && passes.contains(&"momentum"),
        "{passes:?}"
    );
    assert!(
        !passes.contains(&"stress") && !passes.contains(&"free-surface"),
        "{passes:?}"
    );
    assert_eq!(passes.last(), Some(&"other"));
    let shares: f64 = json["passes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["share"].as_f64().unwrap())
        .sum();
    assert!((shares - 1.0).abs() < 1e-9, "shares sum to {shares}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bench_with_zero_steps_exits_2_and_writes_nothing() {
    let dir = std::env::temp_dir().join(format!("swellsph-bench0-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = swellsph(&["bench", "--steps", "0", "--out", dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("`--steps` = 0") && err.contains("1 ..= 10000000"),
        "{err}"
    );
    assert!(!dir.exists(), "no output directory for bad input");
}

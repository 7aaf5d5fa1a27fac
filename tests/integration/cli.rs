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

/// An empty directory of this test process under the system's temporary directory.
fn fresh_dir(tag: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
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
    let dir = fresh_dir("swellsph-cli-run");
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
    let dir = fresh_dir("swellsph-bench");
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
    let dir = fresh_dir("swellsph-bench0");
    let out = swellsph(&["bench", "--steps", "0", "--out", dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("`--steps` = 0") && err.contains("1 ..= 10000000"),
        "{err}"
    );
    assert!(!dir.exists(), "no output directory for bad input");
}

/// The bad-input table: each case exits with code 2, one message that names the key
/// (or file) and what is wrong, no panic, and leaves no output directory behind (the scene is
/// checked before anything is allocated or written). Scene fields that are missing take their
/// documented defaults (every field of a scene has one, `swellsph show` prints them), so a missing
/// field is not an error; a missing file, a broken one or a misspelt section is.
#[test]
fn a_table_of_bad_scenes_exits_2_names_the_key_and_writes_nothing() {
    let dir = fresh_dir("swellsph-bad-input");
    std::fs::create_dir_all(&dir).unwrap();
    let full = String::from_utf8(swellsph(&["show", "poiseuille-newtonian"]).stdout).unwrap();
    assert!(full.contains("[fluid]"), "{full}");
    let file = |name: &str, text: String| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let broken = file("broken.toml", full.replacen("[fluid]", "[fluid", 1));
    let section = file("section.toml", format!("{full}\n[colour]\nred = 1\n"));
    let typed = file(
        "typed.toml",
        full.replacen("density = 1000.0", "density = \"heavy\"", 1),
    );
    let missing = dir.join("no-such.toml").to_str().unwrap().to_string();
    let p = "poiseuille-newtonian";
    // (scene, extra arguments, what the message must name)
    let cases: Vec<(&str, Vec<&str>, Vec<&str>)> = vec![
        (p, vec!["--set", "fluid.density=0"], vec!["fluid.density"]),
        (
            p,
            vec!["--set", "fluid.viscosity=-1"],
            vec!["fluid.viscosity"],
        ),
        (p, vec!["--set", "fluid.psi1=nan"], vec!["fluid.psi1"]),
        (p, vec!["--set", "fluid.densty=1"], vec!["fluid.densty"]),
        (
            p,
            vec!["--set", "fluid.model=\"maxwell\""],
            vec!["fluid.model", "maxwell"],
        ),
        (
            p,
            vec!["--set", "resolution.nx=\"many\""],
            vec!["resolution.nx"],
        ),
        (
            p,
            vec!["--set", "resolution.h_factor=0.5"],
            vec!["resolution.h_factor"],
        ),
        (
            p,
            vec!["--set", "resolution.h_factor=7"],
            vec!["resolution.h_factor"],
        ),
        (p, vec!["--set", "resolution.ny=1"], vec!["resolution.ny"]),
        (
            p,
            vec!["--set", "resolution.nx=1000000"],
            vec!["resolution.nx", "GB"],
        ),
        (p, vec!["--set", "geometry.width=0"], vec!["geometry.width"]),
        (p, vec!["--set", "output.times=[1.0]"], vec!["output.times"]),
        (
            p,
            vec!["--set", "output.times=[-0.1]"],
            vec!["output.times"],
        ),
        (p, vec!["--set", "time.t_end=0"], vec!["time.t_end"]),
        (p, vec!["--set", "solver.cfl=0"], vec!["solver.cfl"]),
        (
            p,
            vec!["--set", "solver.kind=sph"],
            vec!["solver.kind", "wsph", "isph"],
        ),
        (p, vec!["--set", "novalue"], vec!["KEY=VALUE"]),
        (
            p,
            vec![
                "--set",
                "solver.psi1_treatment=semi-implicit",
                "--set",
                "solver.stress_divergence=4",
            ],
            vec!["solver.psi1_treatment", "stress_divergence"],
        ),
        (p, vec!["--threads", "0"], vec!["--threads"]),
        (
            p,
            vec!["--checkpoint-every", "-1"],
            vec!["--checkpoint-every", "≥ 0"],
        ),
        (
            "die-swell",
            vec!["--set", "geometry.outflow_length=0.05"],
            vec!["geometry.outflow_length"],
        ),
        (
            "die-swell",
            vec!["--set", "observers.profile_station=0.3"],
            vec!["observers.profile_station"],
        ),
        (
            "die-swell",
            vec!["--set", "time.t_max=0"],
            vec!["time.t_max"],
        ),
        (&broken, vec![], vec!["broken.toml", "line"]),
        (&section, vec![], vec!["colour"]),
        (&typed, vec![], vec!["density"]),
        (&missing, vec![], vec!["no-such.toml"]),
    ];
    assert!(cases.len() >= 20);
    for (k, (scene, extra, names)) in cases.iter().enumerate() {
        let out_dir = dir.join(format!("out-{k}"));
        let mut args = vec!["run", scene, "--out", out_dir.to_str().unwrap()];
        args.extend(extra.iter());
        let out = swellsph(&args);
        let err = String::from_utf8(out.stderr).unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        for name in names {
            assert!(
                err.contains(name),
                "{args:?}: message does not name `{name}`: {err}"
            );
        }
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(
            err.trim_end().lines().count(),
            1,
            "{args:?}: one line: {err}"
        );
        assert!(!out_dir.exists(), "{args:?}: left {}", out_dir.display());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_unstable_run_exits_3_with_its_diagnosis_in_the_summary() {
    // Ψ1 = −0.5 Pa s² on the 150 × 17 second-order channel: far past the lagged term's bound
    // (C20), so the run breaks within a few steps (measured: step 4, the Courant guard, at a
    // fluid particle moving at 5 times the speed the step allows).
    let dir = fresh_dir("swellsph-cli-unstable");
    let out = swellsph(&[
        "run",
        "channel-second-order-coarse",
        "--set",
        "fluid.psi1=-0.5",
        "--set",
        "output.vtk=false",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(3), "{err}");
    assert!(
        err.contains("unstable") && !err.contains("panicked"),
        "{err}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["status"], "unstable");
    let failure = &json["failure"];
    assert!(
        failure["step"].as_u64().is_some_and(|s| s >= 1),
        "{failure}"
    );
    assert!(
        failure["time"].as_f64().is_some_and(|t| t > 0.0),
        "{failure}"
    );
    assert!(failure["particle"].as_u64().is_some(), "{failure}");
    assert!(failure["value"].as_f64().is_some(), "{failure}");
    let field = failure["field"].as_str().unwrap();
    assert!(err.contains(field), "{err}");
    // What was written before the stop is kept: the profile table with its header.
    assert!(dir.join("profiles.csv").is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

// `swellsph ladder`: the benchmark die at a resolution ladder, each level's final smoothed swell
// and (with three converging levels) the Richardson-extrapolated swell with its grid-convergence
// index (the arithmetic is unit-tested in `src/bin/figures/richardson.rs`).

/// A small benchmark die whose plateau is reached within 50 ms: die 2 H, extrudate 3 H, plateau
/// 0.5–1.5 H past the exit, 5 ms steady window (ny = 4 and 8 take seconds).
const SMALL: [&str; 10] = [
    "--set",
    "geometry.die_length=2",
    "--set",
    "geometry.extrudate_length=3",
    "--set",
    "observers.plateau=[0.5,1.5]",
    "--set",
    "observers.steady_window=0.005",
    "--set",
    "time.t_end=0.05",
];

#[test]
fn a_two_level_ladder_prints_each_levels_swell_and_reuses_finished_levels() {
    let dir = fresh_dir("ladder");
    let dir_s = dir.to_str().unwrap();
    let mut args = vec![
        "ladder",
        "--levels",
        "4,8",
        "--threads",
        "1",
        "--out",
        dir_s,
    ];
    args.extend(SMALL);
    let first = swellsph(&args);
    let text = String::from_utf8_lossy(&first.stdout).to_string();
    assert!(
        first.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&first.stderr)
    );
    // One row per level with a finite final swell near the die's width (a broken measure or a
    // run without a plateau gives NaN or nothing).
    for ny in [4, 8] {
        let row = text
            .lines()
            .find(|l| l.starts_with(&format!("| {ny} |")))
            .unwrap_or_else(|| panic!("no row for ny = {ny}:\n{text}"));
        let swell: f64 = row
            .split('|')
            .nth(4)
            .unwrap()
            .trim()
            .parse()
            .expect("a number");
        assert!(
            (0.8..1.6).contains(&swell),
            "ny = {ny}: final swell {swell}\n{text}"
        );
        assert!(dir.join(format!("ny{ny}/summary.json")).is_file());
        assert!(dir.join(format!("ny{ny}/scene.toml")).is_file());
    }
    assert!(
        text.contains("Three levels with a final swell are needed"),
        "{text}"
    );
    // Again: both levels reused, the same table but for the wall-time column's note.
    let second = swellsph(&args);
    assert!(second.status.success());
    let again = String::from_utf8_lossy(&second.stdout).to_string();
    assert_eq!(again.matches("(reused)").count(), 2, "{again}");
    let strip = |t: &str| -> Vec<String> {
        t.lines()
            .map(|l| {
                let mut c: Vec<&str> = l.split('|').collect();
                if c.len() > 4 {
                    c[3] = "";
                }
                c.join("|")
            })
            .collect()
    };
    assert_eq!(strip(&text), strip(&again));
    // Another scene in the same folder is refused.
    let mut other = args.clone();
    other.extend(["--set", "fluid.viscosity=5"]);
    let refused = swellsph(&other);
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("another scene"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_ladders_exit_2_and_write_nothing() {
    for (extra, what) in [
        (vec!["--levels", "10"], "at least two levels"),
        (vec!["--levels", "10,15,40"], "one constant ratio"),
        (vec!["--levels", "20,10"], "one constant ratio"),
        (vec!["--levels", "2,4"], "resolution.ny"),
        (
            vec!["--set", "resolution.ny=12"],
            "the ladder sets resolution.ny",
        ),
        (vec!["die-swell"], "needs the benchmark die"),
        (
            vec!["--set", "forcing.mean_velocity=-1"],
            "forcing.mean_velocity",
        ),
    ] {
        let dir = fresh_dir("ladder-bad");
        let mut args = vec!["ladder", "--out", dir.to_str().unwrap()];
        args.extend(extra.iter().copied());
        let out = swellsph(&args);
        let err = String::from_utf8_lossy(&out.stderr).to_string();
        assert_eq!(out.status.code(), Some(2), "{extra:?}: {err}");
        assert!(err.contains(what), "{extra:?}: `{what}` not in {err}");
        assert!(!dir.exists(), "{extra:?} wrote {}", dir.display());
    }
}

/// A level that goes unstable stops the ladder with exit 3 and the guard's diagnosis, the later
/// levels not run; asked again, the ladder reports the same level from its summary (the run is
/// deterministic) instead of running it again. The thesis's fluid breaks within 20 steps at
/// ny = 10 (claim C32).
#[test]
fn an_unstable_level_stops_the_ladder_with_exit_3() {
    let dir = fresh_dir("ladder-unstable");
    let args = [
        "ladder",
        "--levels",
        "10,20",
        "--threads",
        "1",
        "--out",
        dir.to_str().unwrap(),
        "--set",
        "fluid.model=second-order",
        "--set",
        "fluid.psi1=-4e-3",
        "--set",
        "forcing.mean_velocity=4.5333",
    ];
    let first = swellsph(&args);
    let err = String::from_utf8_lossy(&first.stderr).to_string();
    assert_eq!(first.status.code(), Some(3), "{err}");
    assert!(err.contains("level ny = 10 unstable"), "{err}");
    assert!(dir.join("ny10/summary.json").is_file());
    assert!(
        !dir.join("ny20").exists(),
        "the level after the unstable one ran"
    );
    let again = swellsph(&args);
    let err = String::from_utf8_lossy(&again.stderr).to_string();
    assert_eq!(again.status.code(), Some(3), "{err}");
    assert!(err.contains("went unstable before"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

//! Kill and resume: a run of the binary is killed with SIGKILL after it has
//! written a checkpoint and some outputs, continued with `swellsph run --resume DIR`, and its
//! final outputs are compared with those of an uninterrupted run of the same scene: every file
//! byte for byte, `summary.json` field for field except the wall times and the thread count.
//! The uninterrupted run uses one thread and the resumed part two, so the comparison also covers
//! thread-count independence across a resume.

use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::COARSE_DIE;

/// An empty directory of this test process under the system's temporary directory.
fn fresh_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("swellsph-resume-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn start(args: &[String]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_swellsph"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// `run SCENE --set …` with the output directory, thread count and checkpoint interval.
fn run_args(scene: &str, sets: &[&str], out: &Path, threads: usize, every: f64) -> Vec<String> {
    let mut a: Vec<String> = vec!["run".into(), scene.into()];
    for s in sets {
        a.push("--set".into());
        a.push(s.to_string());
    }
    a.extend([
        "--out".into(),
        out.display().to_string(),
        "--threads".into(),
        threads.to_string(),
        "--checkpoint-every".into(),
        every.to_string(),
    ]);
    a
}

/// Every file under `dir` except hidden ones (a killed atomic write's temporary), by relative
/// path.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            if name.starts_with('.') {
                continue;
            }
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                let rel = p.strip_prefix(root).unwrap().display().to_string();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// `summary.json` without what depends on the machine and the moment: wall times, the thread
/// count.
fn summary_without_timing(bytes: &[u8]) -> Value {
    let mut v: Value = serde_json::from_slice(bytes).unwrap();
    let o = v.as_object_mut().unwrap();
    for k in ["wall_seconds", "pass_seconds", "threads"] {
        assert!(o.remove(k).is_some(), "summary.json has `{k}`");
    }
    if let Some(ppe) = o.get_mut("ppe").and_then(Value::as_object_mut) {
        for k in ["assemble_seconds", "solve_seconds", "solve_share"] {
            ppe.remove(k);
        }
    }
    v
}

/// Kills `victim` with SIGKILL (no chance to clean up) once `ready()` holds, checked every
/// 20 ms; fails if the run ends first or nothing is ready after 300 s.
fn kill_when(victim: &mut Child, ready: impl Fn() -> bool) {
    let t0 = Instant::now();
    while !ready() {
        assert!(
            victim.try_wait().unwrap().is_none(),
            "the run ended before it could be killed mid-way"
        );
        assert!(
            t0.elapsed() < Duration::from_secs(300),
            "no checkpoint after 300 s"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    victim.kill().unwrap();
    let status = victim.wait().unwrap();
    assert!(!status.success(), "the run was killed, not finished");
}

/// Runs `scene` uninterrupted and, beside it, a run killed once `ready(dir)` holds (checked every
/// 20 ms after a checkpoint exists), then resumed; compares the two output directories.
fn kill_and_resume(tag: &str, scene: &str, sets: &[&str], ready: impl Fn(&Path) -> bool) {
    let reference = fresh_dir(&format!("{tag}-reference"));
    let killed = fresh_dir(&format!("{tag}-killed"));
    // Checkpoints every 0.2 s of wall time; the reference run writes none.
    let uninterrupted = start(&run_args(scene, sets, &reference, 1, 0.0));
    let mut victim = start(&run_args(scene, sets, &killed, 1, 0.2));
    let checkpoint = killed.join("checkpoint.json");
    kill_when(&mut victim, || checkpoint.exists() && ready(&killed));
    assert!(
        !killed.join("summary.json").exists(),
        "killed before the end: no summary yet"
    );
    let done = uninterrupted.wait_with_output().unwrap();
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );

    let resumed = Command::new(env!("CARGO_BIN_EXE_swellsph"))
        .args(["run", "--resume"])
        .arg(&killed)
        .args(["--threads", "2"])
        .output()
        .unwrap();
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    assert!(
        String::from_utf8_lossy(&resumed.stderr).contains("resumed"),
        "the resumed run says so"
    );
    assert!(
        !checkpoint.exists(),
        "a finished run removes its checkpoint"
    );

    let (a, b) = (files(&reference), files(&killed));
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "the same files"
    );
    for (name, bytes) in &a {
        if name == "summary.json" {
            assert_eq!(
                summary_without_timing(bytes),
                summary_without_timing(&b[name]),
                "summary.json"
            );
        } else {
            assert!(bytes == &b[name], "{name} differs after the resume");
        }
    }
    let _ = std::fs::remove_dir_all(&reference);
    let _ = std::fs::remove_dir_all(&killed);
}

fn lines(path: &Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| t.lines().count())
}

#[test]
fn a_killed_die_run_resumes_to_the_same_outputs() {
    // The coarse die until steady (about 20 s on one thread): controller, swell and flux
    // series, steady-state detection and three ParaView frames on the way. Killed once the
    // history has been written at least once (20 samples) and the first frame exists.
    let mut sets = COARSE_DIE.to_vec();
    sets.push("output.times=[0.004,0.008,0.012]");
    kill_and_resume("die", "die-swell", &sets, |dir| {
        lines(&dir.join("history.csv")) > 1 && dir.join("vtk/particles_0000.vtp").exists()
    });
}

/// The second-order channel by ISPH (BiCGSTAB) at 60 × 9, 129 steps to 0.03 s (about 9 s on one
/// thread): profile table, PPE log, six ParaView frames.
const ISPH_CHANNEL: [&str; 5] = [
    "solver.kind=isph",
    "resolution.nx=60",
    "resolution.ny=9",
    "time.t_end=0.03",
    "output.times=[0.005,0.01,0.015,0.02,0.025,0.03]",
];

#[test]
fn a_killed_isph_channel_run_resumes_to_the_same_outputs() {
    // Killed after the second frame.
    let sets = ISPH_CHANNEL;
    kill_and_resume(
        "isph-channel",
        "channel-second-order-coarse",
        &sets,
        |dir| dir.join("vtk/particles_0001.vtp").exists(),
    );
}

#[test]
fn resume_refuses_a_missing_or_foreign_checkpoint_with_exit_2() {
    let dir = fresh_dir("refused");
    let resume = |dir: &Path| {
        Command::new(env!("CARGO_BIN_EXE_swellsph"))
            .args(["run", "--resume"])
            .arg(dir)
            .output()
            .unwrap()
    };
    let out = resume(&dir);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no checkpoint") && err.contains("checkpoint.json"),
        "{err}"
    );

    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("checkpoint.json"),
        format!(
            r#"{{"format": {}, "code": "0123456789abcdef", "state": {{}}}}"#,
            swellsph::checkpoint::FORMAT
        ),
    )
    .unwrap();
    let out = resume(&dir);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("written by code 0123456789abcdef"), "{err}");
    assert_eq!(err.lines().count(), 1, "one line: {err}");

    // A scene argument next to `--resume` is refused by the argument parser.
    let out = Command::new(env!("CARGO_BIN_EXE_swellsph"))
        .args(["run", "die-swell", "--resume"])
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_killed_cache_run_continues_from_its_checkpoint() {
    // The ISPH channel of the test above to half its time (three frames), asked of the run
    // cache after a run of it into the cache entry's `.partial` folder was killed mid-way: the
    // cache continues from that run's checkpoint (and says so) to the outputs of an
    // uninterrupted cache run, file for file.
    use swellsph::cache::RunCache;
    use swellsph::scene::Scene;
    let sets = [
        &ISPH_CHANNEL[..3],
        &["time.t_end=0.015", "output.times=[0.005,0.01,0.015]"],
    ]
    .concat();
    let owned: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let scene = Scene::load("channel-second-order-coarse", &owned).unwrap();
    let (root_a, root_b) = (fresh_dir("cache-reference"), fresh_dir("cache-killed"));
    let reference = RunCache::new(&root_a).run(&scene, false, false).unwrap();
    assert!(reference.fresh && !reference.resumed && reference.unstable.is_none());

    let cache = RunCache::new(&root_b);
    let partial = cache.entry(&scene).with_extension("partial");
    let mut victim = start(&run_args(
        "channel-second-order-coarse",
        &sets,
        &partial,
        1,
        0.2,
    ));
    kill_when(&mut victim, || {
        partial.join("checkpoint.json").exists() && partial.join("vtk/particles_0001.vtp").exists()
    });
    assert!(cache.get(&scene).unwrap().is_none(), "no entry yet");

    let continued = cache.run(&scene, false, false).unwrap();
    assert!(
        continued.fresh && continued.resumed,
        "continued from the checkpoint"
    );
    assert!(continued.unstable.is_none());
    assert!(
        !continued.dir.join("checkpoint.json").exists(),
        "the finished entry holds no checkpoint"
    );
    let (a, b) = (files(&reference.dir), files(&continued.dir));
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "the same files"
    );
    assert!(a.len() > 4, "outputs were written: {:?}", a.keys());
    for (name, bytes) in &a {
        match name.as_str() {
            "summary.json" => assert_eq!(
                summary_without_timing(bytes),
                summary_without_timing(&b[name]),
                "summary.json"
            ),
            // The cache's TOML copy of the summary carries the same wall times.
            "summary.toml" => {}
            _ => assert!(bytes == &b[name], "{name} differs after the continuation"),
        }
    }
    // Asked again, the entry comes from the cache.
    assert!(!cache.run(&scene, false, false).unwrap().fresh);
    let _ = std::fs::remove_dir_all(&root_a);
    let _ = std::fs::remove_dir_all(&root_b);
}

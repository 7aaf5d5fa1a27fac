//! Snapshots of the steady free-surface profile and the swell-ratio table (insta).
//!
//! A snapshot guards against unnoticed change: any change of the solver that moves the free
//! surface by more than the fourth significant digit fails here and must be reviewed
//! (README, "Snapshots"). It is not the physics acceptance: the verification checks the
//! physics with explicit tolerances. Values are rounded to 4 significant digits before they are
//! written, never raw f64.
//!
//! The default die-swell run is the verification's (claim C22a) through the shared run cache
//! (`target/runs/`), so it is computed once per code version whichever test asks first. The
//! contraction case is form Bb of the eight-forms study (claim C14, fig. 4-6), a steady die run
//! with a mean swell of 0.67 (its fluid leaves the die walls inside the die: a state guarded as
//! it is, see verification/STUDIES.md); it costs a full die run of its own (about 3 minutes on
//! 2 cores), shared with C14 and fig. 4-6 through the same cache. The benchmark die's profile is
//! the full-stress member of the viscous-term study (claim C28; ny = 10, Re = 1, to 0.15 s: about
//! 2 minutes on one core), shared with C28 through the cache.

use std::path::Path;
use swellsph::cache::RunCache;
use swellsph::scene::Scene;
use swellsph::sweep::Sweep;

/// 4 significant digits.
fn sig4(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3e}")
    } else {
        "-".into()
    }
}

/// The free-surface edges from `surface.csv`, linearly interpolated at fixed x (every 5 mm
/// from 5 mm past the exit), and the swell ratios of the summary, as rounded text.
fn profile_text(dir: &Path, exit: f64, s: &swellsph::run::Summary) -> String {
    let text = std::fs::read_to_string(dir.join("surface.csv")).expect("surface.csv");
    let rows: Vec<[f64; 3]> = text
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect();
    let at = |x: f64, c: usize| -> f64 {
        rows.windows(2)
            .find(|w| w[0][0] <= x && x <= w[1][0])
            .map_or(f64::NAN, |w| {
                let t = (x - w[0][0]) / (w[1][0] - w[0][0]);
                w[0][c] + t * (w[1][c] - w[0][c])
            })
    };
    let mut out = format!(
        "status {}, steady {}\nx [m], y_top [m], y_bottom [m]\n",
        s.status,
        s.die.as_ref().is_some_and(|d| d.steady)
    );
    for k in 1..=13 {
        let x = exit + 0.005 * k as f64;
        out += &format!("{}, {}, {}\n", sig4(x), sig4(at(x, 1)), sig4(at(x, 2)));
    }
    let w = s.swell_ratio.as_ref().expect("a die run has swell ratios");
    out += "swell ratio\n";
    for (x, r) in w.x.iter().zip(&w.ratio) {
        out += &format!("x = {}: {}\n", sig4(*x), sig4(*r));
    }
    out += &format!("mean: {}\n", sig4(w.mean));
    out
}

/// The benchmark die's smoothed swell (and the outermost particles') at every plateau station
/// at the last sample of `swell.csv`, and the summary's `swell_ratio.final`, as rounded text.
fn benchmark_profile_text(dir: &Path, s: &swellsph::run::Summary) -> String {
    let text = std::fs::read_to_string(dir.join("swell.csv")).expect("swell.csv");
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let t_last = rows.last().expect("swell.csv has samples")[0];
    let mut out = format!(
        "status {}, t = {}\nx [m], smoothed swell, outermost particles\n",
        s.status,
        sig4(t_last)
    );
    let last: Vec<&Vec<f64>> = rows.iter().filter(|r| r[0] == t_last).collect();
    assert_eq!(last.len(), 9, "nine plateau stations at the last sample");
    for r in last {
        out += &format!("{}, {}, {}\n", sig4(r[1]), sig4(r[4]), sig4(r[2]));
    }
    let f = s
        .swell_ratio
        .as_ref()
        .and_then(|w| w.final_swell.as_ref())
        .expect("the benchmark die has a final swell");
    out += &format!(
        "final smoothed swell {} (spread {}, {} stations)\n",
        sig4(f.mean),
        sig4(f.spread),
        f.stations
    );
    out
}

/// The member `label` of `scenes/studies/<study>.toml`, with VTK off as the verification and the
/// figures run it (so that the run cache shares it).
fn study_member(study: &str, label: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenes/studies/{study}.toml"));
    let (_, scene) = Sweep::load(&path)
        .unwrap()
        .scenes
        .into_iter()
        .find(|(l, _)| l == label)
        .unwrap_or_else(|| panic!("the {study} study has a member {label}"));
    scene.with_overrides(&["output.vtk=false".into()]).unwrap()
}

fn cached(scene: &Scene) -> swellsph::cache::CachedRun {
    RunCache::new(Path::new(env!("CARGO_MANIFEST_DIR")).join("target/runs"))
        .run(scene, false, false)
        .expect("the run finishes")
}

#[test]
fn default_die_swell_profile() {
    // The same resolved scene as the verification's default die run (C22a).
    let scene = Scene::load("die-swell", &["output.vtk=false".into()]).unwrap();
    let run = cached(&scene);
    insta::assert_snapshot!(profile_text(&run.dir, scene.geometry.length, &run.summary));
}

#[test]
#[ignore = "the eight-forms study's member Bb to steady swell, about 6.5 minutes on 2 cores (2026-12-20; its claim C14 is slow too): `cargo test --release --test snapshots -- --ignored`"]
fn contraction_die_profile() {
    // The same resolved scene as the eight-forms study's member Bb (C14, fig. 4-6), with VTK
    // off as the verification and the figures run it.
    let scene = study_member("forms", "Bb");
    let run = cached(&scene);
    insta::assert_snapshot!(profile_text(&run.dir, scene.geometry.length, &run.summary));
}

#[test]
fn benchmark_die_smoothed_profile() {
    // The same resolved scene as the viscous-term study's member "full-stress" (C28).
    let scene = study_member("viscous-term", "full-stress");
    let run = cached(&scene);
    insta::assert_snapshot!(benchmark_profile_text(&run.dir, &run.summary));
}

#[test]
#[ignore = "the benchmark die at ny = 20 to steady swell, about 3 minutes on 2 cores: `cargo test --release --test snapshots -- --ignored`"]
fn benchmark_die_ny20_smoothed_profile() {
    // The built-in scene as it stands (ny = 20, Re = 1, WSPH from rest until the swell is
    // steady), VTK off: what `swellsph run die-swell-benchmark` computes. Outside the default
    // suite for its cost (the suite's budget); the ny = 10 profile above is guarded there.
    let scene = Scene::load("die-swell-benchmark", &["output.vtk=false".into()]).unwrap();
    let run = cached(&scene);
    assert_eq!(
        run.summary.status, "ok",
        "the run must end steady, not unstable"
    );
    insta::assert_snapshot!(benchmark_profile_text(&run.dir, &run.summary));
}

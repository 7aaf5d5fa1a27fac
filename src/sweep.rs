//! Scene sweeps: one base scene, several members that differ by `--set` style overrides, run in
//! parallel (rayon), one summary table.
//!
//! A sweep file (TOML):
//!
//! ```toml
//! name = "velocity-effect"          # output directory out/<name>/ unless --out is given
//! description = "Thesis §4.4.4: low vs high extrusion velocity"
//! base = "die-swell"                 # a built-in scene name or a scene file (relative to the sweep file)
//! set = ["fluid.psi1=-4e-3"]         # overrides applied to every member (optional)
//!
//! [[member]]
//! label = "v2"                       # [A-Za-z0-9_.-], unique: the member's output directory
//! set = ["forcing.target_velocity=2"]
//! ```
//!
//! Each member runs into `<out>/<label>/` exactly as `swellsph run` would; the sweep writes
//! `<out>/sweep.csv` (one row per member, in file order) and `<out>/sweep.md`. A member that goes
//! unstable is reported as such in the table and does not stop the others. The members are
//! independent runs, each deterministic whatever the thread count, so the table is too.

use crate::cache::RunCache;
use crate::run::{run, RunError, RunOptions, Summary};
use crate::scene::{Scene, SceneError};
use rayon::prelude::*;
use serde::Deserialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One member of a sweep.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Member {
    /// Label: the member's row and output directory (`[A-Za-z0-9_.-]+`, unique).
    pub label: String,
    /// Overrides on top of the sweep's, `key=value` as for `--set`.
    #[serde(default)]
    pub set: Vec<String>,
}

/// A sweep file.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// Name (default output directory `out/<name>/`).
    pub name: String,
    /// One line on what the sweep studies.
    #[serde(default)]
    pub description: String,
    /// Base scene: a built-in name or a scene file, relative to the sweep file's directory.
    pub base: String,
    /// Overrides applied to every member.
    #[serde(default)]
    pub set: Vec<String>,
    /// The members, at least one.
    pub member: Vec<Member>,
}

/// A resolved sweep: every member's scene validated before anything runs.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The file as read.
    pub file: SweepFile,
    /// `(label, scene)` per member, in file order.
    pub scenes: Vec<(String, Scene)>,
}

/// A sweep that cannot be run; always names the member or key.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The sweep file cannot be read.
    #[error("sweep {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Not valid TOML or not the sweep schema.
    #[error("sweep {path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message (names the key).
        message: String,
    },
    /// A bad member label or an empty member list.
    #[error("sweep {path}: `{key}` = {value}: {allowed}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The key.
        key: String,
        /// The offending value.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// A member's scene is invalid.
    #[error("sweep {path}, member `{label}`: {source}")]
    Scene {
        /// The file.
        path: PathBuf,
        /// The member.
        label: String,
        /// The scene error (names the key).
        source: SceneError,
    },
}

/// The outcome of one member.
#[derive(Clone, Debug)]
pub struct MemberResult {
    /// The member's label.
    pub label: String,
    /// Its summary (also for an unstable run: what it had measured); `None` if an output could
    /// not be written.
    pub summary: Option<Summary>,
    /// The error message of a failed run.
    pub error: Option<String>,
    /// Its output folder.
    pub dir: PathBuf,
}

impl Sweep {
    /// Reads, parses and validates a sweep file and every member's scene.
    pub fn load(path: &Path) -> Result<Sweep, SweepError> {
        let text = std::fs::read_to_string(path).map_err(|source| SweepError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let file: SweepFile = toml::from_str(&text).map_err(|e| SweepError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let invalid = |key: &str, value: String, allowed: &str| SweepError::Invalid {
            path: path.to_path_buf(),
            key: key.into(),
            value,
            allowed: allowed.into(),
        };
        if file.member.is_empty() {
            return Err(invalid("member", "[]".into(), "at least one [[member]]"));
        }
        let base_dir = path.parent().unwrap_or(Path::new("."));
        let base = if Scene::built_in(&file.base).is_some() {
            file.base.clone()
        } else {
            base_dir.join(&file.base).to_string_lossy().into_owned()
        };
        let mut scenes = Vec::new();
        for (k, m) in file.member.iter().enumerate() {
            let ok = !m.label.is_empty()
                && m.label
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || "_.-".contains(c));
            if !ok {
                return Err(invalid(
                    &format!("member[{k}].label"),
                    format!("{:?}", m.label),
                    "a non-empty name of letters, digits, `_`, `.` and `-`",
                ));
            }
            if file.member[..k].iter().any(|o| o.label == m.label) {
                return Err(invalid(
                    &format!("member[{k}].label"),
                    format!("{:?}", m.label),
                    "unique within the sweep",
                ));
            }
            let sets: Vec<String> = file.set.iter().chain(&m.set).cloned().collect();
            let scene = Scene::load(&base, &sets).map_err(|source| SweepError::Scene {
                path: path.to_path_buf(),
                label: m.label.clone(),
                source,
            })?;
            scenes.push((m.label.clone(), scene));
        }
        Ok(Sweep { file, scenes })
    }

    /// Runs every member in parallel into `out/<label>/` and writes `sweep.csv` and `sweep.md`
    /// into `out`. `report` is called as each member finishes. With `progress`, a member that
    /// runs longer than a minute prints a line a minute on stderr after `<sweep name>/<label>`.
    pub fn run(
        &self,
        out: &Path,
        progress: bool,
        report: impl Fn(&MemberResult) + Sync,
    ) -> std::io::Result<Vec<MemberResult>> {
        self.run_each(out, report, |label, scene| {
            let opts = RunOptions {
                progress,
                label: Some(format!("{}/{label}", self.file.name)),
                ..RunOptions::quiet(out.join(label))
            };
            let (summary, error) = match run(scene, &opts) {
                Ok(s) => (Some(s), None),
                Err(RunError::Unstable(msg, s)) => (Some(*s), Some(msg)),
                Err(e) => (None, Some(e.to_string())),
            };
            MemberResult {
                label: label.to_string(),
                summary,
                error,
                dir: opts.out_dir,
            }
        })
    }

    /// As [`Sweep::run`], but each member's run comes from (or goes into) `cache`; its outputs
    /// are in the cache entry ([`MemberResult::dir`]), and `out` receives only `sweep.csv` and
    /// `sweep.md`. Each member runs as `<sweep name>/<label>` ([`RunCache::run_member`]: progress
    /// lines after that name when the cache prints them).
    pub fn run_cached(
        &self,
        cache: &RunCache,
        out: &Path,
        report: impl Fn(&MemberResult) + Sync,
    ) -> std::io::Result<Vec<MemberResult>> {
        self.run_each(out, report, |label, scene| {
            let name = format!("{}/{label}", self.file.name);
            let (summary, error, dir) = match cache.run_member(scene, &name) {
                Ok(r) => (Some(r.summary), r.unstable, r.dir),
                Err(e) => (None, Some(e.to_string()), cache.entry(scene)),
            };
            MemberResult {
                label: label.to_string(),
                summary,
                error,
                dir,
            }
        })
    }

    /// Runs every member with `run_one` in parallel and writes the tables.
    fn run_each(
        &self,
        out: &Path,
        report: impl Fn(&MemberResult) + Sync,
        run_one: impl Fn(&str, &Scene) -> MemberResult + Sync,
    ) -> std::io::Result<Vec<MemberResult>> {
        std::fs::create_dir_all(out)?;
        let results: Vec<MemberResult> = self
            .scenes
            .par_iter()
            .map(|(label, scene)| {
                let r = run_one(label, scene);
                report(&r);
                r
            })
            .collect();
        std::fs::write(out.join("sweep.csv"), table_csv(&results))?;
        std::fs::write(out.join("sweep.md"), table_markdown(&self.file, &results))?;
        Ok(results)
    }
}

/// The columns of the summary table, from a member's summary.
fn row(r: &MemberResult) -> Vec<String> {
    let f = |v: f64| format!("{v:.5e}");
    let mut cells = vec![r.label.clone()];
    let Some(s) = &r.summary else {
        cells.push("error".into());
        cells.extend(std::iter::repeat_n(String::new(), HEADER.len() - 2));
        return cells;
    };
    cells.push(s.status.clone());
    cells.push(f(s.t_end));
    cells.push(f(s.reynolds));
    cells.push(f(s.deborah));
    let die = s.die.as_ref();
    cells.push(die.map(|d| f(d.body_force)).unwrap_or_default());
    cells.push(f(s.centerline_velocity));
    let ratios: Vec<f64> = s
        .swell_ratio
        .as_ref()
        .map(|w| w.ratio.clone())
        .unwrap_or_default();
    for k in 0..3 {
        cells.push(ratios.get(k).map(|&v| f(v)).unwrap_or_default());
    }
    cells.push(
        s.swell_ratio
            .as_ref()
            .map(|w| f(w.mean))
            .unwrap_or_default(),
    );
    cells.push(die.map(|d| d.steady.to_string()).unwrap_or_default());
    cells.push(die.map(|d| f(d.mass_flux_inlet)).unwrap_or_default());
    cells.push(die.map(|d| f(d.mass_flux_exit)).unwrap_or_default());
    cells.push(
        s.channel
            .as_ref()
            .map(|c| f(c.profile_error))
            .unwrap_or_default(),
    );
    cells.push(format!("{:.3}", s.wall_seconds));
    cells.push(s.steps.to_string());
    let n = s.particles.fluid + s.particles.wall + s.particles.dummy;
    cells.push(n.to_string());
    cells
}

const HEADER: [&str; 18] = [
    "label",
    "status",
    "t_end",
    "re",
    "de",
    "body_force",
    "centerline_velocity",
    "swell_1",
    "swell_2",
    "swell_3",
    "swell_mean",
    "steady",
    "mass_flux_inlet",
    "mass_flux_exit",
    "profile_error",
    "wall_seconds",
    "steps",
    "particles",
];

/// `sweep.csv`: one row per member, in file order; swell_1..3 at the scene's three stations (die
/// members), profile_error for channel members, the wall time of the loop, steps and particles.
pub fn table_csv(results: &[MemberResult]) -> String {
    let mut s = HEADER.join(",");
    s.push('\n');
    for r in results {
        s.push_str(&row(r).join(","));
        s.push('\n');
    }
    s
}

/// `sweep.md`: the same table in Markdown, with the sweep's description and each failure's
/// message.
pub fn table_markdown(file: &SweepFile, results: &[MemberResult]) -> String {
    let mut s = format!("# Sweep `{}`\n\n{}\n\n", file.name, file.description);
    let _ = writeln!(s, "| {} |", HEADER.join(" | "));
    let _ = writeln!(s, "|{}", "---|".repeat(HEADER.len()));
    for r in results {
        let _ = writeln!(s, "| {} |", row(r).join(" | "));
    }
    for r in results {
        if let Some(e) = &r.error {
            let _ = writeln!(s, "\n`{}`: {e}", r.label);
        }
    }
    s
}

//! A cache of finished runs, keyed by what determines their output: the resolved scene and the
//! code that ran it.
//!
//! A run's outputs depend only on its resolved scene (every parameter, after defaults and
//! overrides) and on the solver code (runs are deterministic whatever the thread count). The
//! cache stores each run in `<root>/<scene name>-<key>/`, where the key is a 64-bit FNV-1a hash
//! of the scene's canonical TOML ([`Scene::to_toml`]) and of [`CODE_ID`]. A scene or code change
//! gives a new key, so a stale result is never returned; old entries are simply not looked up
//! again (delete the folder to reclaim space).
//!
//! Each entry holds the run's own outputs, the resolved `scene.toml` and `summary.toml` (the
//! summary, written last). Runs are written into `<entry>.partial/` and renamed into place when finished, so an entry
//! that exists is complete. A run writes a checkpoint into its `.partial` folder every
//! [`RunCache::checkpoint_every`] of wall time (default [`CHECKPOINT_EVERY`]); a killed run
//! leaves its `.partial` folder, and the next attempt continues from its checkpoint (to the same
//! bits as an uninterrupted run: the key includes the code, and a checkpoint is only read by
//! the code that wrote it) or, without a usable one, replaces the folder. A run stopped by the
//! instability guard is a finished, deterministic result and is cached like any other; a run
//! that failed for another reason (an I/O error) is not.

use crate::run::{run, RunError, RunOptions, Summary};
use crate::scene::Scene;
use std::path::{Path, PathBuf};

pub use crate::code::CODE_ID;

/// 64-bit FNV-1a hash of `bytes` (stable across platforms and compiler versions, unlike
/// `std`'s hasher).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The cache key of a scene: 16 hex digits.
pub fn key(scene: &Scene) -> String {
    let text = format!("{}\n# code {CODE_ID}\n", scene.to_toml());
    format!("{:016x}", fnv1a64(text.as_bytes()))
}

/// A finished run, from the cache or just computed.
#[derive(Clone, Debug)]
pub struct CachedRun {
    /// Its output folder (`summary.json`, CSV tables, …).
    pub dir: PathBuf,
    /// Its summary.
    pub summary: Summary,
    /// The instability guard's diagnostic, if the run was stopped by it.
    pub unstable: Option<String>,
    /// True if the run was computed by this call, false if it came from the cache.
    pub fresh: bool,
    /// True if this call continued a killed attempt from its checkpoint.
    pub resumed: bool,
}

/// Why a run could not be produced.
#[derive(Debug, thiserror::Error)]
pub enum CacheError {
    /// The run failed (not by instability): I/O, an invalid scene.
    #[error("run {scene}: {source}")]
    Run {
        /// Scene name.
        scene: String,
        /// The run's error.
        source: RunError,
    },
    /// The cache folder cannot be written or read.
    #[error("cache {path}: {source}")]
    Io {
        /// The folder or file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// An environment setting of the cache has a value outside its range.
    #[error("{name} = {value:?}: expected {allowed}")]
    Setting {
        /// The variable.
        name: &'static str,
        /// Its value.
        value: String,
        /// What it may be.
        allowed: &'static str,
    },
    /// A cached `summary.json` cannot be parsed (written by an older code version with the
    /// same key, or damaged).
    #[error("cache {path}: {message}")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
}

/// Default wall time between the checkpoints of a cache run (five minutes: a run killed at any
/// moment loses at most that, and the shorter runs of the test suite write none).
pub const CHECKPOINT_EVERY: std::time::Duration = std::time::Duration::from_secs(300);

/// A run cache rooted at a folder.
#[derive(Clone, Debug)]
pub struct RunCache {
    root: PathBuf,
    checkpoint_every: std::time::Duration,
    progress: bool,
}

impl RunCache {
    /// A cache in `root` (created when the first run is stored), checkpointing its runs every
    /// [`CHECKPOINT_EVERY`].
    pub fn new(root: impl Into<PathBuf>) -> Self {
        RunCache {
            root: root.into(),
            checkpoint_every: CHECKPOINT_EVERY,
            progress: false,
        }
    }

    /// The same cache printing progress lines for the runs of [`RunCache::run_member`] (one a
    /// minute of wall time on stderr, each after the member's label; the runs' outputs are
    /// unchanged). Default: off.
    pub fn member_progress(mut self, on: bool) -> Self {
        self.progress = on;
        self
    }

    /// The same cache with runs checkpointed every `every` of wall time.
    pub fn checkpoint_every(mut self, every: std::time::Duration) -> Self {
        self.checkpoint_every = every;
        self
    }

    /// The folder a scene's run is (or would be) stored in.
    pub fn entry(&self, scene: &Scene) -> PathBuf {
        self.root.join(format!("{}-{}", scene.name, key(scene)))
    }

    /// The cached run of `scene`, if there is one.
    pub fn get(&self, scene: &Scene) -> Result<Option<CachedRun>, CacheError> {
        let dir = self.entry(scene);
        if !dir.join(SUMMARY).is_file() {
            return Ok(None);
        }
        let summary = read_summary(&dir)?;
        Ok(Some(CachedRun {
            unstable: summary.message.clone().filter(|_| summary.status != "ok"),
            dir,
            summary,
            fresh: false,
            resumed: false,
        }))
    }

    /// The run of `scene`: from the cache unless `rerun` is set or there is none, else run now
    /// (with a progress bar if `progress`; continued from the checkpoint of a killed attempt
    /// when its `.partial` folder holds one for this scene and code) and stored. With the
    /// environment variable [`RERUN_BEFORE`] set to a UNIX time \[s\], an entry finished before it
    /// is run again (once: the new entry is newer), e.g. `SWELLSPH_RERUN_BEFORE=$(date +%s) cargo test --release`
    /// recomputes every run the suite reads, each once.
    pub fn run(&self, scene: &Scene, rerun: bool, progress: bool) -> Result<CachedRun, CacheError> {
        self.run_labelled(scene, rerun, progress, None)
    }

    /// [`RunCache::run`] for a member of a study or sweep named `label`: with
    /// [`RunCache::member_progress`], progress lines after `label` (several members run at once).
    pub fn run_member(&self, scene: &Scene, label: &str) -> Result<CachedRun, CacheError> {
        self.run_labelled(scene, false, self.progress, Some(label))
    }

    fn run_labelled(
        &self,
        scene: &Scene,
        rerun: bool,
        progress: bool,
        label: Option<&str>,
    ) -> Result<CachedRun, CacheError> {
        let before = rerun_before()?;
        if !rerun {
            if let Some(r) = self.get(scene)? {
                let finished = std::fs::metadata(r.dir.join(SUMMARY))
                    .and_then(|m| m.modified())
                    .map_err(|source| CacheError::Io {
                        path: r.dir.join(SUMMARY),
                        source,
                    })?;
                if before.is_none_or(|t| finished >= t) {
                    return Ok(r);
                }
            }
        }
        let dir = self.entry(scene);
        let partial = dir.with_extension("partial");
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| CacheError::Io { path, source }
        };
        let opts = RunOptions {
            progress,
            checkpoint_every: Some(self.checkpoint_every),
            label: label.map(str::to_string),
            ..RunOptions::quiet(partial.clone())
        };
        // A killed attempt's checkpoint, if it is of this scene (a checkpoint of other code is
        // refused when read).
        let resumable = partial.join(crate::checkpoint::FILE).is_file()
            && crate::run::checkpoint_scene(&partial).is_ok_and(|s| key(&s) == key(scene));
        let outcome = if resumable {
            if progress {
                let by = label.map_or(String::new(), |l| format!("{l}: "));
                eprintln!("{by}continuing {} from its checkpoint", partial.display());
            }
            match crate::run::resume(&opts) {
                // A checkpoint that cannot be continued (damaged): start afresh.
                Err(RunError::Resume(_)) => {
                    std::fs::remove_dir_all(&partial).map_err(io(&partial))?;
                    run(scene, &opts)
                }
                other => other.map(|(_, summary)| summary),
            }
        } else {
            if partial.exists() {
                std::fs::remove_dir_all(&partial).map_err(io(&partial))?;
            }
            run(scene, &opts)
        };
        let (summary, unstable) = match outcome {
            Ok(s) => (s, None),
            Err(RunError::Unstable(msg, s)) => (*s, Some(msg)),
            Err(source) => {
                return Err(CacheError::Run {
                    scene: scene.name.clone(),
                    source,
                })
            }
        };
        // An unstable run keeps its last checkpoint; the finished entry does not need it.
        let left = partial.join(crate::checkpoint::FILE);
        if left.is_file() {
            std::fs::remove_file(&left).map_err(io(&left))?;
        }
        std::fs::write(partial.join("scene.toml"), scene.to_toml()).map_err(io(&partial))?;
        let text = toml::to_string(&summary).map_err(|e| CacheError::Corrupt {
            path: partial.join(SUMMARY),
            message: e.to_string(),
        })?;
        std::fs::write(partial.join(SUMMARY), text).map_err(io(&partial))?;
        if dir.exists() {
            std::fs::remove_dir_all(&dir).map_err(io(&dir))?;
        }
        std::fs::rename(&partial, &dir).map_err(io(&dir))?;
        Ok(CachedRun {
            dir,
            summary,
            unstable,
            fresh: true,
            resumed: resumable,
        })
    }
}

/// The environment variable that forces reruns: cache entries finished before this UNIX time
/// \[s\] are computed again.
pub const RERUN_BEFORE: &str = "SWELLSPH_RERUN_BEFORE";

/// The time of [`RERUN_BEFORE`], if set.
fn rerun_before() -> Result<Option<std::time::SystemTime>, CacheError> {
    match std::env::var(RERUN_BEFORE) {
        Err(_) => Ok(None),
        Ok(v) => v
            .trim()
            .parse::<u64>()
            .map(|s| Some(std::time::UNIX_EPOCH + std::time::Duration::from_secs(s)))
            .map_err(|_| CacheError::Setting {
                name: RERUN_BEFORE,
                value: v,
                allowed: "a UNIX time in whole seconds, e.g. $(date +%s)",
            }),
    }
}

/// The cache's copy of a run's summary. TOML, not the run's own `summary.json`: JSON has no NaN
/// (serde_json writes `null`, which does not read back as a number), TOML does.
const SUMMARY: &str = "summary.toml";

/// Reads a cache entry's summary.
pub fn read_summary(dir: &Path) -> Result<Summary, CacheError> {
    let path = dir.join(SUMMARY);
    let text = std::fs::read_to_string(&path).map_err(|source| CacheError::Io {
        path: path.clone(),
        source,
    })?;
    toml::from_str(&text).map_err(|e| CacheError::Corrupt {
        path,
        message: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a64_matches_the_published_test_vectors() {
        // Test vectors of the FNV reference (Fowler, Noll, Vo): "" and "a".
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
    }

    #[test]
    fn an_entry_is_reused_until_the_rerun_time_passes_it() {
        // The thesis Poiseuille for a few steps.
        let sets: Vec<String> = ["time.t_end=2e-4", "output.times=[]", "output.vtk=false"]
            .map(String::from)
            .to_vec();
        let scene = Scene::load("poiseuille-newtonian", &sets).unwrap();
        let root = std::env::temp_dir().join(format!("swellsph-cache-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let cache = RunCache::new(&root);
        // This test is the only one that sets the variable.
        std::env::remove_var(RERUN_BEFORE);
        assert!(cache.run(&scene, false, false).unwrap().fresh);
        assert!(!cache.run(&scene, false, false).unwrap().fresh, "reused");
        let later = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_secs()
            + 2;
        std::env::set_var(RERUN_BEFORE, later.to_string());
        assert!(
            cache.run(&scene, false, false).unwrap().fresh,
            "older: rerun"
        );
        std::env::set_var(RERUN_BEFORE, "0");
        assert!(
            !cache.run(&scene, false, false).unwrap().fresh,
            "newer: reused"
        );
        std::env::set_var(RERUN_BEFORE, "yesterday");
        let e = cache.run(&scene, false, false).unwrap_err();
        assert!(e.to_string().contains(RERUN_BEFORE), "{e}");
        std::env::remove_var(RERUN_BEFORE);
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn the_key_changes_with_any_parameter() {
        let a = Scene::load("poiseuille-newtonian", &[]).unwrap();
        let b = Scene::load("poiseuille-newtonian", &["fluid.viscosity=2e-6".into()]).unwrap();
        assert_eq!(key(&a), key(&a.clone()));
        assert_ne!(key(&a), key(&b));
    }
}

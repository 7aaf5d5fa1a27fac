//! Checkpoint files: the whole state of a run (scene, solver, run loop) in one JSON file,
//! written atomically, read back to continue the run to the same bits.
//!
//! A checkpoint is `<out>/checkpoint.json`: `{ "format", "code", "state" }` with `format` =
//! [`FORMAT`], `code` the [`crate::code::CODE_ID`] of the build that wrote it, and `state` the
//! run's: the resolved scene, the [`crate::solver::SolverState`] and the run loop's own state
//! (observers, controller, output series, next output time; defined by [`crate::run`]). A file written by another build
//! is refused: the same code is what makes the continuation bit-identical. Floats round-trip
//! exactly (serde_json's `float_roundtrip`); a NaN (JSON has none) is written as `null` and read
//! back as NaN by [`nan_as_null`].
//!
//! Nothing here knows about SPH: [`write`](fn@write) and [`read`] move any serde value.

use serde::{de::DeserializeOwned, Deserialize, Deserializer, Serialize, Serializer};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// File name of a run's checkpoint in its output directory.
pub const FILE: &str = "checkpoint.json";

/// Version of the file layout (2: the solver state keeps the fluid model's per-particle state as
/// `model`, and the run loop's scene-family state is `case`; 3: a die sample keeps the smoothed
/// swell ratios, `smoothed`).
pub const FORMAT: u32 = 3;

/// Why a checkpoint could not be used.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// No checkpoint where one was looked for.
    #[error("no checkpoint {}: {source} (a run writes one every `--checkpoint-every` seconds)", path.display())]
    Missing {
        /// File.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// The file is not a checkpoint of this layout.
    #[error("checkpoint {} is unreadable: {reason}", path.display())]
    Unreadable {
        /// File.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// Written by another build of swellsph.
    #[error("checkpoint {} was written by code {found}, this build is code {expected}: resume it with the build that wrote it (the same code is what makes the continuation exact)", path.display())]
    OtherCode {
        /// File.
        path: PathBuf,
        /// Code id in the file.
        found: String,
        /// Code id of this build.
        expected: String,
    },
    /// The state does not fit the scene it claims to be of.
    #[error("checkpoint {}: {reason}", path.display())]
    Inconsistent {
        /// File.
        path: PathBuf,
        /// What does not fit.
        reason: String,
    },
}

/// The envelope of a checkpoint: layout version and code id first, so a reader can refuse a file
/// of another layout or build before reading the rest.
#[derive(Deserialize)]
struct Header {
    format: u32,
    code: String,
}

/// Writes `value` atomically as `path` (a reader or a crash never sees half a file), as
/// `{"format": FORMAT, "code": CODE_ID, "state": value}`.
pub fn write<T: Serialize>(path: &Path, value: &T) -> std::io::Result<()> {
    #[derive(Serialize)]
    struct Envelope<'a, T> {
        format: u32,
        code: &'a str,
        state: &'a T,
    }
    let text = serde_json::to_vec(&Envelope {
        format: FORMAT,
        code: crate::code::CODE_ID,
        state: value,
    })
    .map_err(std::io::Error::other)?;
    crate::output::write_atomic(path, &text)
}

/// Reads a checkpoint written by [`write`](fn@write) with the same layout and code.
pub fn read<T: DeserializeOwned>(path: &Path) -> Result<T, CheckpointError> {
    let text = std::fs::read(path).map_err(|source| CheckpointError::Missing {
        path: path.to_path_buf(),
        source,
    })?;
    let unreadable = |reason: String| CheckpointError::Unreadable {
        path: path.to_path_buf(),
        reason,
    };
    let header: Header = serde_json::from_slice(&text).map_err(|e| unreadable(e.to_string()))?;
    if header.format != FORMAT {
        return Err(unreadable(format!(
            "layout {} (this build reads layout {FORMAT})",
            header.format
        )));
    }
    if header.code != crate::code::CODE_ID {
        return Err(CheckpointError::OtherCode {
            path: path.to_path_buf(),
            found: header.code,
            expected: crate::code::CODE_ID.into(),
        });
    }
    #[derive(Deserialize)]
    struct Envelope<T> {
        state: T,
    }
    let e: Envelope<T> = serde_json::from_slice(&text).map_err(|e| unreadable(e.to_string()))?;
    Ok(e.state)
}

/// When the next checkpoint is due: every `every` of wall-clock time (`None`: never).
///
/// Wall-clock time decides only *when* a checkpoint is taken, never what a run computes: the
/// state it saves is read, not changed, so outputs do not depend on it.
#[derive(Debug)]
pub struct Schedule {
    every: Option<Duration>,
    last: Instant,
}

impl Schedule {
    /// A schedule starting now.
    pub fn new(every: Option<Duration>) -> Self {
        Schedule {
            every,
            last: Instant::now(),
        }
    }

    /// True once `every` has passed since the start or the last [`Schedule::done`].
    pub fn due(&self) -> bool {
        self.every.is_some_and(|e| self.last.elapsed() >= e)
    }

    /// Marks a checkpoint as taken now.
    pub fn done(&mut self) {
        self.last = Instant::now();
    }
}

/// Serde helper for an `f64` that may be NaN: written as a number, NaN (and ±∞, which JSON
/// lacks too) as `null`; `null` reads back as NaN. Use as `#[serde(with = "nan_as_null")]`.
pub mod nan_as_null {
    use super::*;

    /// Serialises `v` (non-finite as `null`).
    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else {
            s.serialize_none()
        }
    }

    /// Deserialises a number, or `null` as NaN.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    struct S {
        #[serde(with = "nan_as_null")]
        a: f64,
        b: Vec<f64>,
    }

    fn dir(tag: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("swellsph-checkpoint-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn a_value_round_trips_to_the_last_bit_and_nan_survives() {
        let d = dir("roundtrip");
        let path = d.join(FILE);
        // Values whose shortest decimal form is long: exact only with `float_roundtrip`.
        let s = S {
            a: f64::NAN,
            b: vec![
                0.1 + 0.2,
                1.0 / 3.0,
                2.0f64.sqrt() * 1e-300,
                -5e-324,
                1.7976931348623157e308,
            ],
        };
        write(&path, &s).unwrap();
        let r: S = read(&path).unwrap();
        assert!(r.a.is_nan());
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&r.b), bits(&s.b));
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn another_code_or_layout_or_no_file_is_refused() {
        let d = dir("refused");
        let path = d.join(FILE);
        assert!(matches!(
            read::<S>(&path),
            Err(CheckpointError::Missing { .. })
        ));
        std::fs::create_dir_all(&d).unwrap();
        let body = r#""a": 1.0, "b": []"#;
        std::fs::write(
            &path,
            format!(r#"{{"format": {FORMAT}, "code": "0000", "state": {{{body}}}}}"#),
        )
        .unwrap();
        assert!(matches!(
            read::<S>(&path),
            Err(CheckpointError::OtherCode { .. })
        ));
        let code = crate::code::CODE_ID;
        std::fs::write(
            &path,
            format!(r#"{{"format": 9, "code": "{code}", "state": {{{body}}}}}"#),
        )
        .unwrap();
        let e = read::<S>(&path).unwrap_err();
        assert!(e.to_string().contains("layout 9"), "{e}");
        std::fs::write(
            &path,
            format!(r#"{{"format": {FORMAT}, "code": "{code}", "state": {{{body}}}}}"#),
        )
        .unwrap();
        assert_eq!(read::<S>(&path).unwrap(), S { a: 1.0, b: vec![] });
        std::fs::write(&path, "{\"format\": 1, \"co").unwrap();
        assert!(matches!(
            read::<S>(&path),
            Err(CheckpointError::Unreadable { .. })
        ));
        let _ = std::fs::remove_dir_all(&d);
    }
}

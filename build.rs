//! Build script: the code identity of the library for the run cache and the checkpoints
//! (`swellsph::code::CODE_ID`).
//!
//! An FNV-1a hash of every library source under `src/` (not the front ends `src/main.rs` and
//! `src/bin/`, which do not change what a run writes), of `Cargo.lock` (dependency versions),
//! `Cargo.toml` (features, profiles), this script and `.cargo/config.toml` (build flags), in sorted
//! path order, and of the compiler's version, the build profile and the flags and features the
//! build is actually given (floating-point results are the compiler's).

use std::path::{Path, PathBuf};

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            if p.file_name().is_some_and(|n| n != "bin") {
                sources(&p, out);
            }
        } else if p.extension().is_some_and(|x| x == "rs") && p != Path::new("src/main.rs") {
            out.push(p);
        }
    }
}

fn main() {
    let mut files = vec![];
    sources(Path::new("src"), &mut files);
    for f in ["Cargo.lock", "Cargo.toml", "build.rs", ".cargo/config.toml"] {
        if Path::new(f).is_file() {
            files.push(PathBuf::from(f));
        }
    }
    files.sort();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for f in &files {
        println!("cargo:rerun-if-changed={}", f.display());
        let bytes = std::fs::read(f).unwrap_or_default();
        for &b in f.to_string_lossy().as_bytes().iter().chain(&bytes) {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let version = std::process::Command::new(rustc)
        .arg("-vV")
        .output()
        .map(|o| o.stdout)
        .unwrap_or_default();
    // The flags and features of this build (from the environment or any config file).
    println!("cargo:rerun-if-env-changed=RUSTFLAGS");
    println!("cargo:rerun-if-env-changed=CARGO_ENCODED_RUSTFLAGS");
    let mut features: Vec<String> = std::env::vars()
        .map(|(k, _)| k)
        .filter(|k| k.starts_with("CARGO_FEATURE_"))
        .collect();
    features.sort();
    let profile = format!(
        "{}{}\n{}\n{}\n{}",
        std::env::var("PROFILE").unwrap_or_default(),
        std::env::var("OPT_LEVEL").unwrap_or_default(),
        std::env::var("DEBUG").unwrap_or_default(),
        std::env::var("CARGO_ENCODED_RUSTFLAGS").unwrap_or_default(),
        features.join(",")
    );
    for &b in version.iter().chain(profile.as_bytes()) {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    // A new library module is added through lib.rs, which is listed above.
    println!("cargo:rustc-env=SWELLSPH_CODE_ID={h:016x}");
}

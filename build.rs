//! Build script: the code identity of the library for the run cache (`swellsph::cache::CODE_ID`).
//!
//! An FNV-1a hash of every library source under `src/` (not the front ends `src/main.rs` and
//! `src/bin/`, which do not change what a run writes) and of `Cargo.lock` (dependency versions),
//! in sorted path order, and of the compiler's version and the build profile (floating-point
//! results are the compiler's).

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
    files.push(PathBuf::from("Cargo.lock"));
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
    let profile = format!(
        "{}{}",
        std::env::var("PROFILE").unwrap_or_default(),
        std::env::var("OPT_LEVEL").unwrap_or_default()
    );
    for &b in version.iter().chain(profile.as_bytes()) {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    // A new library module is added through lib.rs, which is listed above.
    println!("cargo:rustc-env=SWELLSPH_CODE_ID={h:016x}");
}

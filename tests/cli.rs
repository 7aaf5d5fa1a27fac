//! The `swellsph` binary: the default command does real work and exits 0.

use std::process::Command;

#[test]
fn default_command_runs_the_foundation_report() {
    let out = Command::new(env!("CARGO_BIN_EXE_swellsph"))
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
    let out = Command::new(env!("CARGO_BIN_EXE_swellsph"))
        .arg("register")
        .output()
        .unwrap();
    assert!(out.status.success());
    let committed = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/verification/CLAIMS.md"
    ))
    .unwrap();
    assert_eq!(String::from_utf8(out.stdout).unwrap(), committed);
}

#[test]
fn unknown_subcommand_exits_2() {
    let out = Command::new(env!("CARGO_BIN_EXE_swellsph"))
        .arg("frobnicate")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

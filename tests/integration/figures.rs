//! Smoke test of the figure generator (the figures): `figures --quick` draws every figure
//! from reduced-resolution runs. Checks that each figure's PNGs are written and are not blank,
//! and that the index lists them. The numbers in quick figures mean nothing physically; the
//! physics is checked by the verification with explicit tolerances.

use std::process::Command;

#[test]
fn figures_quick_draws_every_figure() {
    let bin = env!("CARGO_BIN_EXE_figures");
    let out = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("figures-quick-test");
    let _ = std::fs::remove_dir_all(&out);
    let list = Command::new(bin)
        .arg("--list")
        .output()
        .expect("figures runs");
    assert!(list.status.success());
    let list = String::from_utf8(list.stdout).unwrap();
    let expected: Vec<String> = list
        .lines()
        .flat_map(|l| {
            l.split(": ")
                .nth(1)
                .unwrap_or("")
                .split(' ')
                .map(str::to_string)
                .collect::<Vec<_>>()
        })
        .filter(|f| !f.is_empty())
        .collect();
    // Every listed thesis figure has a file.
    for n in [
        "3_1", "4_4", "4_5", "4_6", "4_7", "4_8", "4_9", "4_10", "4_11", "4_12", "4_13", "4_14",
        "4_15", "4_16", "4_17",
    ] {
        assert!(
            expected.iter().any(|f| f.starts_with(&format!("fig{n}_"))),
            "no file for thesis fig. {n} in {expected:?}"
        );
    }
    let run = Command::new(bin)
        .args(["--quick", "--out"])
        .arg(&out)
        .output()
        .expect("figures runs");
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "figures --quick failed:\n{stderr}");
    let index = std::fs::read_to_string(out.join("README.md")).expect("index written");
    // The report is rendered too (into the quick output, not over paper/README.md).
    let paper = std::fs::read_to_string(out.join("paper.md")).expect("report written");
    assert!(paper.starts_with("# Reproduction report") && !paper.contains("{{"));
    for f in &expected {
        let size = std::fs::metadata(out.join(f)).map(|m| m.len()).unwrap_or(0);
        // A blank white PNG of these sizes compresses to a few kB; axes, labels and data give
        // tens of kB (measured: 30-110 kB).
        assert!(size > 15_000, "{f}: {size} bytes\n{stderr}");
        assert!(
            index.contains(&format!("]({f})")),
            "index does not link {f}"
        );
    }
}

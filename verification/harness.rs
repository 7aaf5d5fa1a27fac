//! The verification harness: runs every registered claim's check, compares with the register
//! (`verification/claims.toml`), prints the summary and exits non-zero on any failure.
//!
//! Rules enforced here (each a failure, not a warning):
//! - every claim that is not pending has a check, and every check has a registered claim;
//! - the claim's `test` names the file that holds its check, and that file opens with the header
//!   block (Source, Goal, Setup, Parameters, Acceptance);
//! - the check passes, supports the registered status and uses the registered tolerance;
//! - the freshly measured value agrees with the recorded one, and was recorded by this build's code
//!   (`swellsph::code::CODE_ID`), so the register never goes stale; claims not run (slow ones, by
//!   default) whose value another code measured are listed, and so are those never measured;
//! - a claim without a measured value can only be registered as "not reproduced";
//! - `verification/CLAIMS.md` is the rendering of `claims.toml`, and `paper/README.md` the
//!   rendering of `paper/template.md` with it (no number in the report typed by hand).
//!
//! Arguments (as `cargo test` passes them): substrings select claims by id or file; `--ignored`
//! runs only the slow checks, `--include-ignored` runs all; `--list` lists. Other flags are
//! accepted and ignored. `SWELLSPH_UPDATE_REGISTER=1` writes the fresh measured values, with the
//! code id and the date that measured them, into `claims.toml` and re-renders `CLAIMS.md` instead
//! of failing on drift; a check that fails any of its other conditions records nothing.

use std::io::Write;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::Instant;
use swellsph::code::CODE_ID;
use swellsph::register::{
    fmt_num, provenance, reconcile, render_markdown, render_template, today, Register, Status,
};

/// What a check returns: the primary metric, its acceptance bound, the status it supports and
/// readable details (secondary numbers).
#[derive(Debug, Clone)]
pub struct Measurement {
    pub value: f64,
    pub tolerance: f64,
    /// `true`: pass means `value ≥ tolerance` (a lower bound); otherwise `value ≤ tolerance`.
    pub at_least: bool,
    /// The bound classifies rather than accepts: the status is `Reproduced` when the bound
    /// holds and `NotReproduced` otherwise, and the check passes either way (its further
    /// conditions and the register's status still apply).
    pub classify: bool,
    pub status: Status,
    pub details: Vec<String>,
    pub failures: Vec<String>,
}

impl Measurement {
    /// Pass when `value ≤ tolerance`.
    pub fn at_most(value: f64, tolerance: f64, status: Status) -> Self {
        Measurement {
            value,
            tolerance,
            at_least: false,
            classify: false,
            status,
            details: vec![],
            failures: vec![],
        }
    }

    /// Pass when `value ≥ tolerance`.
    pub fn at_least(value: f64, tolerance: f64, status: Status) -> Self {
        Measurement {
            at_least: true,
            ..Self::at_most(value, tolerance, status)
        }
    }

    /// A claim that is an ordering or a trend: `value ≥ threshold` reproduces it, anything else
    /// means not reproduced. The register's status must match the outcome.
    pub fn classify_at_least(value: f64, threshold: f64) -> Self {
        Self::classify(value, threshold, true)
    }

    /// A claim about a value: `value ≤ threshold` (e.g. a relative deviation from the thesis's
    /// number) reproduces it, anything else means not reproduced.
    pub fn classify_at_most(value: f64, threshold: f64) -> Self {
        Self::classify(value, threshold, false)
    }

    fn classify(value: f64, threshold: f64, at_least: bool) -> Self {
        let holds = if at_least {
            value >= threshold
        } else {
            value <= threshold
        };
        let status = if holds {
            Status::Reproduced
        } else {
            Status::NotReproduced
        };
        Measurement {
            classify: true,
            at_least,
            ..Self::at_most(value, threshold, status)
        }
    }

    /// Adds a line of detail.
    pub fn detail(&mut self, line: impl Into<String>) -> &mut Self {
        self.details.push(line.into());
        self
    }

    /// A further acceptance condition; a false one fails the check with `what`.
    pub fn require(&mut self, ok: bool, what: impl Into<String>) -> &mut Self {
        let what = what.into();
        if !ok {
            self.failures.push(what.clone());
        }
        self.details
            .push(format!("{} {what}", if ok { "[ok]" } else { "[FAIL]" }));
        self
    }

    /// Whether the primary bound holds (a NaN never does).
    pub fn primary_ok(&self) -> bool {
        if self.classify {
            self.value.is_finite()
        } else if self.at_least {
            self.value >= self.tolerance
        } else {
            self.value <= self.tolerance
        }
    }
}

/// A claim's check: its register id, the file it lives in, and the function.
pub struct Check {
    pub id: &'static str,
    pub file: &'static str,
    pub run: fn() -> Measurement,
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn header_ok(path: &Path) -> Result<(), String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let header: String = text
        .lines()
        .take_while(|l| l.starts_with("//!"))
        .collect::<Vec<_>>()
        .join("\n");
    for key in ["Source:", "Goal:", "Setup:", "Parameters:", "Acceptance:"] {
        if !header.contains(key) {
            return Err(format!(
                "{} lacks `{key}` in its opening //! header",
                path.display()
            ));
        }
    }
    Ok(())
}

/// Runs the harness; returns the process exit code.
pub fn run(checks: &[Check]) -> i32 {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let only_slow = args.iter().any(|a| a == "--ignored");
    let include_slow = only_slow || args.iter().any(|a| a == "--include-ignored");
    let list = args.iter().any(|a| a == "--list");
    let update = std::env::var("SWELLSPH_UPDATE_REGISTER").is_ok_and(|v| v == "1");
    let date = today();
    let mut skip_value = false;
    let filters: Vec<&String> = args
        .iter()
        .filter(|a| {
            // `--test-threads N`, `--format X` etc. take a value.
            if skip_value {
                skip_value = false;
                return false;
            }
            if a.starts_with('-') {
                skip_value = !a.contains('=')
                    && matches!(
                        a.as_str(),
                        "--test-threads"
                            | "--format"
                            | "--color"
                            | "--skip"
                            | "-Z"
                            | "--logfile"
                            | "--shuffle-seed"
                            | "--report-time"
                    );
                return false;
            }
            true
        })
        .collect();

    let toml_path = root().join("verification/claims.toml");
    let md_path = root().join("verification/CLAIMS.md");
    let mut register = match std::fs::read_to_string(&toml_path)
        .map_err(|e| e.to_string())
        .and_then(|t| Register::parse(&t).map_err(|e| e.to_string()))
    {
        Ok(r) => r,
        Err(e) => {
            eprintln!("verification: cannot read {}: {e}", toml_path.display());
            return 1;
        }
    };

    if list {
        for c in checks {
            println!("{}: test ({})", c.id, c.file);
        }
        return 0;
    }

    // 1. Register consistency.
    let mut problems: Vec<String> = vec![];
    let mut seen = std::collections::HashSet::new();
    for claim in &register.claim {
        if !seen.insert(claim.id.clone()) {
            problems.push(format!("claim {} is registered twice", claim.id));
        }
        let check = checks.iter().find(|c| c.id == claim.id);
        match (claim.status, check) {
            (Status::Pending, Some(_)) => problems.push(format!(
                "claim {} has a check but is registered as pending",
                claim.id
            )),
            (Status::Pending, None) => {
                if !claim.test.is_empty() {
                    problems.push(format!("pending claim {} names a test file", claim.id));
                }
            }
            (_, None) => problems.push(format!(
                "claim {} ({}) has no check",
                claim.id, claim.status
            )),
            (_, Some(c)) => {
                if claim.measured.is_none() && claim.status != Status::NotReproduced {
                    problems.push(format!(
                        "claim {} is registered as {} but has no measured value",
                        claim.id, claim.status
                    ));
                }
                if claim.test != c.file {
                    problems.push(format!(
                        "claim {}: register names `{}`, check lives in `{}`",
                        claim.id, claim.test, c.file
                    ));
                }
                if let Err(e) = header_ok(&root().join(c.file)) {
                    problems.push(e);
                }
            }
        }
    }
    for c in checks {
        if !register.claim.iter().any(|k| k.id == c.id) {
            problems.push(format!(
                "check {} ({}) is missing from the register",
                c.id, c.file
            ));
        }
    }

    // 2. Run the selected checks.
    let selected = |c: &Check, slow: bool| {
        (filters.is_empty()
            || filters
                .iter()
                .any(|f| c.id.contains(f.as_str()) || c.file.contains(f.as_str())))
            && (if only_slow {
                slow
            } else {
                include_slow || !slow
            })
    };
    let (mut passed, mut failed, mut skipped) = (0usize, 0usize, 0usize);
    let mut rows: Vec<[String; 6]> = vec![];
    let mut detail_lines: Vec<String> = vec![];
    // Claims not run here whose registered value another code measured.
    let mut other_code: Vec<String> = vec![];
    // Claims not run here that have never been measured.
    let mut never_measured: Vec<String> = vec![];
    for claim in register.claim.iter_mut() {
        let Some(check) = checks.iter().find(|c| c.id == claim.id) else {
            continue;
        };
        if !selected(check, claim.slow) {
            skipped += 1;
            if claim.measured.is_some() && claim.measured_by != CODE_ID {
                other_code.push(format!("{} ({})", claim.id, provenance(claim)));
            }
            if claim.measured.is_none() {
                never_measured.push(claim.id.clone());
            }
            continue;
        }
        let t0 = Instant::now();
        let outcome = catch_unwind(AssertUnwindSafe(check.run));
        let secs = t0.elapsed().as_secs_f64();
        let mut why: Vec<String> = vec![];
        let (measured, m) = match outcome {
            Ok(m) => (m.value, Some(m)),
            Err(p) => {
                let msg = p
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_else(|| "panic".into());
                why.push(format!("panicked: {msg}"));
                (f64::NAN, None)
            }
        };
        if let Some(m) = &m {
            if !m.primary_ok() {
                why.push(format!(
                    "measured {} against {} {}",
                    fmt_num(Some(m.value)),
                    if m.at_least {
                        "lower bound"
                    } else {
                        "tolerance"
                    },
                    fmt_num(Some(m.tolerance))
                ));
            }
            why.extend(m.failures.iter().cloned());
            if m.status != claim.status {
                why.push(format!(
                    "check supports status `{}`, register says `{}`",
                    m.status, claim.status
                ));
            }
            if claim.tolerance != Some(m.tolerance) {
                why.push(format!(
                    "check uses tolerance {}, register says {}",
                    m.tolerance,
                    fmt_num(claim.tolerance)
                ));
            }
            why = reconcile(claim, m.value, m.tolerance, why, update, CODE_ID, &date);
            for d in &m.details {
                detail_lines.push(format!("  {:<5} {d}", claim.id));
            }
        }
        let ok = why.is_empty();
        if ok {
            passed += 1;
        } else {
            failed += 1;
            for w in &why {
                detail_lines.push(format!("  {:<5} FAILED: {w}", claim.id));
            }
        }
        rows.push([
            claim.id.clone(),
            claim.title.clone(),
            fmt_num(Some(measured)),
            format!(
                "{}{}",
                if m.as_ref().is_some_and(|m| m.at_least) {
                    "≥ "
                } else {
                    "≤ "
                },
                fmt_num(claim.tolerance)
            ),
            claim.status.to_string(),
            format!("{}{:.2}s", if ok { "ok " } else { "FAIL " }, secs),
        ]);
    }

    // 3. The rendered register and the report generated from it.
    let rendered = render_markdown(&register);
    let paper_path = root().join("paper/README.md");
    let paper = std::fs::read_to_string(root().join("paper/template.md"))
        .map_err(|e| format!("paper/template.md: {e}"))
        .and_then(|t| {
            render_template(&t, &register).map_err(|e| format!("paper/template.md: {e}"))
        });
    if let Err(e) = &paper {
        problems.push(e.clone());
    }
    if update {
        let text = register.to_toml();
        let written = std::fs::write(&toml_path, text)
            .and_then(|_| std::fs::write(&md_path, &rendered))
            .and_then(|_| match &paper {
                Ok(p) => std::fs::write(&paper_path, p),
                Err(_) => Ok(()),
            });
        if let Err(e) = written {
            problems.push(format!("cannot write the register: {e}"));
        }
    } else {
        if std::fs::read_to_string(&md_path).ok().as_deref() != Some(rendered.as_str()) {
            problems.push("verification/CLAIMS.md is not the rendering of claims.toml (SWELLSPH_UPDATE_REGISTER=1 rewrites it)".into());
        }
        if let Ok(p) = &paper {
            if std::fs::read_to_string(&paper_path).ok().as_deref() != Some(p.as_str()) {
                problems.push("paper/README.md is not the rendering of paper/template.md with claims.toml (SWELLSPH_UPDATE_REGISTER=1 or `cargo run --release --bin figures -- --paper` rewrites it)".into());
            }
        }
    }

    // 4. Summary.
    let out = std::io::stdout();
    let mut o = out.lock();
    let _ = writeln!(
        o,
        "\nswellsph verification summary ({} claims registered)",
        register.claim.len()
    );
    let _ = writeln!(
        o,
        "{:<5} {:<44} {:>11} {:>12} {:<15} result",
        "claim", "title", "measured", "tolerance", "status"
    );
    for r in &rows {
        let title: String = r[1].chars().take(44).collect();
        let _ = writeln!(
            o,
            "{:<5} {:<44} {:>11} {:>12} {:<15} {}",
            r[0], title, r[2], r[3], r[4], r[5]
        );
    }
    let pending: Vec<&str> = register
        .claim
        .iter()
        .filter(|c| c.status == Status::Pending)
        .map(|c| c.id.as_str())
        .collect();
    if !pending.is_empty() {
        let _ = writeln!(o, "pending (tested by later work): {}", pending.join(", "));
    }
    if !detail_lines.is_empty() {
        let _ = writeln!(o, "details:");
        for d in &detail_lines {
            let _ = writeln!(o, "{d}");
        }
    }
    if !other_code.is_empty() {
        let _ = writeln!(
            o,
            "not run here, their registered values measured by another code than this build's {CODE_ID}:"
        );
        for c in &other_code {
            let _ = writeln!(o, "  {c}");
        }
    }
    if !never_measured.is_empty() {
        let _ = writeln!(
            o,
            "not run here and never measured: {}",
            never_measured.join(", ")
        );
    }
    for p in &problems {
        let _ = writeln!(o, "REGISTER PROBLEM: {p}");
    }
    if !problems.is_empty() {
        failed += 1;
    }
    let _ = writeln!(
        o,
        "\nverification: {passed} passed, {failed} failed, {skipped} skipped"
    );
    if failed > 0 {
        1
    } else {
        0
    }
}

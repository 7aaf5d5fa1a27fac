//! The claims register: every numerical claim of the thesis, its test, tolerance, last measured
//! value and status. The source of truth is `verification/claims.toml`; `verification/CLAIMS.md`
//! is rendered from it by [`render_markdown`]. The verification harness (`cargo test --release`)
//! checks that both agree with what the tests measure.

use serde::{Deserialize, Serialize};

/// Outcome of checking a thesis claim.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Status {
    /// The claim holds within the stated tolerance.
    #[serde(rename = "reproduced")]
    Reproduced,
    /// The claim is wrong; the test shows what is true instead.
    #[serde(rename = "refuted")]
    Refuted,
    /// The claim could not be reproduced (evidence in the note).
    #[serde(rename = "not reproduced")]
    NotReproduced,
    /// Not yet tested.
    #[serde(rename = "pending")]
    Pending,
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Status::Reproduced => "reproduced",
            Status::Refuted => "refuted",
            Status::NotReproduced => "not reproduced",
            Status::Pending => "pending",
        })
    }
}

/// One registered claim.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Claim {
    /// Identifier, e.g. `"C6a"`.
    pub id: String,
    /// Short title.
    pub title: String,
    /// The claim as the thesis makes it (or as this register restates it).
    pub statement: String,
    /// Where it comes from: thesis section, equation, figure; physics.md section.
    pub source: String,
    /// The verification file that tests it (empty while pending).
    #[serde(default)]
    pub test: String,
    /// What the measured number is.
    #[serde(default)]
    pub metric: String,
    /// Acceptance tolerance on the metric (absent while pending).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    /// Why that tolerance.
    #[serde(default)]
    pub tolerance_reason: String,
    /// Last measured value of the metric.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub measured: Option<f64>,
    /// The code id ([`crate::code::CODE_ID`]) of the build that measured `measured` (empty: not
    /// recorded, measured before provenance was kept).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub measured_by: String,
    /// The date (UTC, `YYYY-MM-DD`) it was measured on (empty: not recorded).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub measured_on: String,
    /// Status.
    pub status: Status,
    /// True for checks too slow for the default suite (run with `-- --include-ignored`).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub slow: bool,
    /// Findings, caveats, evidence.
    #[serde(default)]
    pub note: String,
}

/// The whole register.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Register {
    /// Claims in order.
    pub claim: Vec<Claim>,
}

/// The register as committed, embedded at build time.
pub const REGISTER_TOML: &str = include_str!("../verification/claims.toml");

impl Register {
    /// Parses a register from TOML.
    pub fn parse(text: &str) -> Result<Self, toml::de::Error> {
        toml::from_str(text)
    }

    /// The register embedded in the binary.
    pub fn embedded() -> Self {
        Self::parse(REGISTER_TOML).expect("verification/claims.toml is checked by the test suite")
    }

    /// Writes the register back as TOML, one `[[claim]]` table per claim, numbers in scientific
    /// notation with 4 significant digits (what the tables show), strings escaped by `toml`.
    pub fn to_toml(&self) -> String {
        let q = |s: &str| toml::Value::String(s.to_string()).to_string();
        let num = |v: f64| {
            if v == 0.0 {
                "0.0".to_string()
            } else {
                format!("{v:.3e}")
            }
        };
        let mut out = String::new();
        for c in &self.claim {
            out.push_str("[[claim]]\n");
            out.push_str(&format!("id = {}\n", q(&c.id)));
            out.push_str(&format!("title = {}\n", q(&c.title)));
            out.push_str(&format!("statement = {}\n", q(&c.statement)));
            out.push_str(&format!("source = {}\n", q(&c.source)));
            if !c.test.is_empty() {
                out.push_str(&format!("test = {}\n", q(&c.test)));
            }
            if !c.metric.is_empty() {
                out.push_str(&format!("metric = {}\n", q(&c.metric)));
            }
            if let Some(t) = c.tolerance {
                out.push_str(&format!("tolerance = {}\n", num(t)));
            }
            if !c.tolerance_reason.is_empty() {
                out.push_str(&format!("tolerance_reason = {}\n", q(&c.tolerance_reason)));
            }
            if let Some(m) = c.measured {
                out.push_str(&format!("measured = {}\n", num(m)));
            }
            if !c.measured_by.is_empty() {
                out.push_str(&format!("measured_by = {}\n", q(&c.measured_by)));
            }
            if !c.measured_on.is_empty() {
                out.push_str(&format!("measured_on = {}\n", q(&c.measured_on)));
            }
            out.push_str(&format!("status = {}\n", q(&c.status.to_string())));
            if c.slow {
                out.push_str("slow = true\n");
            }
            if !c.note.is_empty() {
                out.push_str(&format!("note = {}\n", q(&c.note)));
            }
            out.push('\n');
        }
        out
    }

    /// Count of claims per status, in the order reproduced, refuted, not reproduced, pending.
    pub fn counts(&self) -> [usize; 4] {
        let mut c = [0; 4];
        for claim in &self.claim {
            c[match claim.status {
                Status::Reproduced => 0,
                Status::Refuted => 1,
                Status::NotReproduced => 2,
                Status::Pending => 3,
            }] += 1;
        }
        c
    }
}

/// Formats a number for tables: 4 significant digits.
pub fn fmt_num(v: Option<f64>) -> String {
    match v {
        None => "–".into(),
        Some(0.0) => "0".into(),
        Some(v) if (1e-3..1e4).contains(&v.abs()) => {
            let digits = (3 - v.abs().log10().floor() as i32).max(0) as usize;
            format!("{v:.digits$}")
        }
        Some(v) => format!("{v:.3e}"),
    }
}

/// Two measured values agree when they match to 0.5 % (the register keeps 4 significant digits)
/// or both lie three orders of magnitude below the tolerance, where only rounding noise remains.
pub fn agrees(recorded: f64, fresh: f64, tolerance: f64) -> bool {
    let floor = 1e-3 * tolerance.abs();
    (recorded - fresh).abs() <= 5e-3 * recorded.abs().max(fresh.abs())
        || (recorded.abs() <= floor && fresh.abs() <= floor)
}

/// Which code measured a claim's registered value, and when, in words.
pub fn provenance(claim: &Claim) -> String {
    if claim.measured_by.is_empty() {
        "an unrecorded code (measured before provenance was kept)".into()
    } else {
        format!("code {} on {}", claim.measured_by, claim.measured_on)
    }
}

/// Reconciles a claim's register entry with a fresh measurement `value` (acceptance bound
/// `tolerance`) of a check that found the problems `failing` (bound, conditions, status,
/// tolerance); returns every problem, `failing` first.
///
/// With `update`, a check without problems records its value, `code` and `date`; a failing check
/// records nothing and says so. Without, the registered value must agree with the fresh one
/// ([`agrees`]) and have been measured by `code`.
pub fn reconcile(
    claim: &mut Claim,
    value: f64,
    tolerance: f64,
    mut failing: Vec<String>,
    update: bool,
    code: &str,
    date: &str,
) -> Vec<String> {
    if update {
        if failing.is_empty() {
            claim.measured = Some(value);
            claim.measured_by = code.to_string();
            claim.measured_on = date.to_string();
        } else {
            failing.push(format!(
                "not recorded: the check fails, so its value {value} is not written to the register"
            ));
        }
        return failing;
    }
    if !claim
        .measured
        .is_some_and(|rec| agrees(rec, value, tolerance))
    {
        failing.push(format!(
            "measured {value} but the register records {} (update it: SWELLSPH_UPDATE_REGISTER=1)",
            fmt_num(claim.measured)
        ));
    }
    if claim.measured_by != code {
        failing.push(format!(
            "the register's value was measured by {} and this build is code {code} (re-measure it: SWELLSPH_UPDATE_REGISTER=1)",
            provenance(claim)
        ));
    }
    failing
}

/// Which code measured a claim's value and when, for tables: `` `code` date ``, or "not recorded".
pub fn fmt_provenance(c: &Claim) -> String {
    match (c.measured_by.as_str(), c.measured_on.as_str()) {
        ("", _) if c.measured.is_none() => "–".into(),
        ("", _) => "not recorded".into(),
        (code, date) => format!("`{code}` {date}"),
    }
}

/// Today's date in UTC as `YYYY-MM-DD` (from the system clock; the civil calendar of
/// Howard Hinnant's `civil_from_days`).
pub fn today() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    civil_date(secs / 86_400)
}

/// The date `days` days after 1970-01-01, as `YYYY-MM-DD`.
fn civil_date(days: u64) -> String {
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}")
}

/// Renders `verification/CLAIMS.md`.
pub fn render_markdown(reg: &Register) -> String {
    let esc = |s: &str| s.replace('|', "\\|").replace('\n', " ");
    let [rep, refu, notr, pend] = reg.counts();
    let mut s = String::new();
    s.push_str("# Claims register\n\n");
    s.push_str(
        "Generated from `verification/claims.toml` (do not edit by hand): \
         `SWELLSPH_UPDATE_REGISTER=1 cargo test --release --test verification` rewrites the measured \
         values and this file.\n\n",
    );
    s.push_str(&format!(
        "{} claims: {rep} reproduced, {refu} refuted, {notr} not reproduced, {pend} pending.\n\n",
        reg.claim.len()
    ));
    s.push_str(
        "| id | claim | source | test | metric | tolerance | measured | measured by | status |\n",
    );
    s.push_str("|---|---|---|---|---|---|---|---|---|\n");
    for c in &reg.claim {
        let test = if c.test.is_empty() {
            "–".to_string()
        } else {
            format!(
                "[`{}`]({})",
                c.test.trim_start_matches("verification/"),
                c.test.trim_start_matches("verification/")
            )
        };
        s.push_str(&format!(
            "| {} | **{}**: {} | {} | {} | {} | {} | {} | {} | {}{} |\n",
            c.id,
            esc(&c.title),
            esc(&c.statement),
            esc(&c.source),
            test,
            esc(&c.metric),
            fmt_num(c.tolerance),
            fmt_num(c.measured),
            fmt_provenance(c),
            c.status,
            if c.slow { " (slow)" } else { "" },
        ));
    }
    s.push_str("\n## Tolerances and notes\n\n");
    for c in &reg.claim {
        if c.tolerance_reason.is_empty() && c.note.is_empty() {
            continue;
        }
        s.push_str(&format!("- **{}** ({}).", c.id, c.title));
        if !c.tolerance_reason.is_empty() {
            s.push_str(&format!(" Tolerance: {}", c.tolerance_reason.trim()));
        }
        if !c.note.is_empty() {
            s.push_str(&format!(" Note: {}", c.note.trim()));
        }
        s.push('\n');
    }
    s
}

/// Renders a report template: the text as written, with every `{{…}}` placeholder replaced
/// from the register, so that no number in the report is typed by hand.
///
/// Placeholders:
/// - `{{claims:C1,C2,…}}`: a table of those claims (id, statement, source, tolerance, measured,
///   the code and date that measured it, status) with links to their tests (paths relative to `paper/`);
/// - `{{measured:ID}}`, `{{tolerance:ID}}`, `{{status:ID}}`, `{{note:ID}}`: one field of a claim;
/// - `{{measured_by:ID}}`: the code id and date that measured the claim's value;
/// - `{{counts}}`: the number of claims per status;
/// - `{{figure:NAME}}`: the image `../figures/NAME.png`.
///
/// An unknown placeholder or claim id is an error naming it.
pub fn render_template(template: &str, reg: &Register) -> Result<String, String> {
    let claim = |id: &str| {
        reg.claim
            .iter()
            .find(|c| c.id == id)
            .ok_or_else(|| format!("no claim `{id}` in the register"))
    };
    let esc = |s: &str| s.replace('|', "\\|").replace('\n', " ");
    let mut out = String::with_capacity(template.len() * 2);
    let mut rest = template;
    while let Some(start) = rest.find("{{") {
        out.push_str(&rest[..start]);
        let after = &rest[start + 2..];
        let end = after.find("}}").ok_or_else(|| {
            format!(
                "unclosed placeholder at `{}`",
                &rest[start..].chars().take(30).collect::<String>()
            )
        })?;
        let body = after[..end].trim();
        let (kind, arg) = body.split_once(':').unwrap_or((body, ""));
        match kind {
            "claims" => {
                out.push_str("| id | claim | source | tolerance | measured | measured by | status |\n|---|---|---|---|---|---|---|\n");
                for id in arg.split(',').map(str::trim) {
                    let c = claim(id)?;
                    let title = if c.test.is_empty() {
                        format!("**{}**", esc(&c.title))
                    } else {
                        format!("[**{}**](../{})", esc(&c.title), c.test)
                    };
                    out.push_str(&format!(
                        "| {} | {}: {} | {} | {} | {} | {} | {} |\n",
                        c.id,
                        title,
                        esc(&c.statement),
                        esc(&c.source),
                        fmt_num(c.tolerance),
                        fmt_num(c.measured),
                        fmt_provenance(c),
                        c.status
                    ));
                }
            }
            "measured" => out.push_str(&fmt_num(claim(arg.trim())?.measured)),
            "measured_by" => out.push_str(&fmt_provenance(claim(arg.trim())?)),
            "tolerance" => out.push_str(&fmt_num(claim(arg.trim())?.tolerance)),
            "status" => out.push_str(&claim(arg.trim())?.status.to_string()),
            "note" => out.push_str(claim(arg.trim())?.note.trim()),
            "counts" => {
                let [rep, refu, notr, pend] = reg.counts();
                out.push_str(&format!(
                    "{} claims: {rep} reproduced, {refu} refuted, {notr} not reproduced, {pend} pending",
                    reg.claim.len()
                ));
            }
            "figure" => {
                let name = arg.trim();
                out.push_str(&format!("![{name}](../figures/{name}.png)"));
            }
            _ => return Err(format!("unknown placeholder `{{{{{body}}}}}`")),
        }
        rest = &after[end + 2..];
    }
    out.push_str(rest);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn templates_take_every_number_from_the_register() {
        let reg = Register::embedded();
        let c1 = reg.claim.iter().find(|c| c.id == "C1").unwrap();
        let text = render_template("C1 is {{status:C1}} at {{measured:C1}}.", &reg).unwrap();
        assert_eq!(
            text,
            format!("C1 is {} at {}.", c1.status, fmt_num(c1.measured))
        );
        let table = render_template("{{claims:C1,C6a}}", &reg).unwrap();
        assert_eq!(table.lines().count(), 4);
        assert!(render_template("{{measured:C999}}", &reg)
            .unwrap_err()
            .contains("C999"));
        assert!(render_template("{{nonsense}}", &reg)
            .unwrap_err()
            .contains("nonsense"));
        assert!(render_template("{{counts", &reg).is_err());
    }

    #[test]
    fn embedded_register_parses_and_round_trips() {
        let reg = Register::embedded();
        assert!(reg.claim.len() >= 26);
        assert_eq!(Register::parse(&reg.to_toml()).unwrap(), reg);
    }

    #[test]
    fn update_mode_records_only_a_passing_check_and_stamps_its_code() {
        let mut c = Register::embedded().claim[0].clone();
        c.measured = Some(1.0);
        c.measured_by = "old".into();
        c.measured_on = "2026-01-01".into();
        let before = c.clone();
        // A failing check records nothing, in update mode too.
        let why = reconcile(
            &mut c,
            2.0,
            1.0,
            vec!["bound".into()],
            true,
            "new",
            "2026-12-17",
        );
        assert_eq!(c, before);
        assert_eq!(why.len(), 2);
        assert!(why[1].contains("not recorded"));
        // Without update: the old code is a problem even where the value agrees.
        let why = reconcile(&mut c, 1.001, 1.0, vec![], false, "new", "2026-12-17");
        assert_eq!(why.len(), 1);
        assert!(
            why[0].contains("measured by code old on 2026-01-01"),
            "{why:?}"
        );
        // A passing check in update mode records value, code and date.
        assert!(reconcile(&mut c, 1.5, 1.0, vec![], true, "new", "2026-12-17").is_empty());
        assert_eq!(
            (c.measured, c.measured_by.as_str(), c.measured_on.as_str()),
            (Some(1.5), "new", "2026-12-17")
        );
        // Then it agrees, and a drifted value does not.
        assert!(reconcile(&mut c, 1.5, 1.0, vec![], false, "new", "x").is_empty());
        let why = reconcile(&mut c, 1.6, 1.0, vec![], false, "new", "x");
        assert!(
            why.len() == 1 && why[0].contains("register records"),
            "{why:?}"
        );
        c.measured = None;
        assert_eq!(
            reconcile(&mut c, 1.5, 1.0, vec![], false, "new", "x").len(),
            1
        );
    }

    #[test]
    fn dates_follow_the_civil_calendar() {
        assert_eq!(civil_date(0), "1970-01-01");
        assert_eq!(civil_date(11_016), "2000-02-29");
        assert_eq!(civil_date(20_804), "2026-12-17");
        assert_eq!(today().len(), 10);
    }

    #[test]
    fn numbers_keep_four_significant_digits() {
        assert_eq!(fmt_num(Some(0.02548)), "0.02548");
        assert_eq!(fmt_num(Some(1.23456)), "1.235");
        assert_eq!(fmt_num(Some(2.627e-13)), "2.627e-13");
        assert_eq!(fmt_num(Some(0.0)), "0");
        assert_eq!(fmt_num(None), "–");
    }
}

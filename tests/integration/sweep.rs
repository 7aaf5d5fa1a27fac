//! Sweeps: a bad sweep file is refused with the member or key named; the members of a sweep run
//! in parallel give the same table as when run one by one, in file order.

use std::path::PathBuf;
use swellsph::sweep::{Sweep, SweepError};

fn write(name: &str, text: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/test-sweeps");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn bad_sweep_files_name_the_problem() {
    let cases: &[(&str, &str)] = &[
        // unknown key
        (
            "name = \"s\"\nbase = \"die-swell\"\nfrobnicate = 1\n[[member]]\nlabel = \"a\"\n",
            "frobnicate",
        ),
        // no members
        ("name = \"s\"\nbase = \"die-swell\"\nmember = []\n", "member"),
        // a label that is not a directory name
        (
            "name = \"s\"\nbase = \"die-swell\"\n[[member]]\nlabel = \"a/b\"\n",
            "member[0].label",
        ),
        // duplicate labels
        (
            "name = \"s\"\nbase = \"die-swell\"\n[[member]]\nlabel = \"a\"\n[[member]]\nlabel = \"a\"\n",
            "member[1].label",
        ),
        // a member's bad override names the member and the key
        (
            "name = \"s\"\nbase = \"die-swell\"\n[[member]]\nlabel = \"hot\"\nset = [\"fluid.viscosity=-1\"]\n",
            "fluid.viscosity",
        ),
        // a base that is neither built in nor a file
        (
            "name = \"s\"\nbase = \"no-such-scene\"\n[[member]]\nlabel = \"a\"\n",
            "no-such-scene",
        ),
    ];
    for (k, (text, needle)) in cases.iter().enumerate() {
        let path = write(&format!("bad{k}.toml"), text);
        let e = Sweep::load(&path).expect_err("must be refused");
        let msg = e.to_string();
        assert!(msg.contains(needle), "case {k}: `{needle}` not in: {msg}");
        if k == 4 {
            assert!(matches!(e, SweepError::Scene { .. }), "{msg}");
            assert!(msg.contains("`hot`"), "{msg}");
        }
    }
}

#[test]
fn parallel_members_match_single_runs_in_file_order() {
    // Two cheap channel members (a few steps each), run as a sweep and one by one.
    let text = "name = \"tiny\"\ndescription = \"two short channels\"\nbase = \"poiseuille-newtonian\"\n\
                set = [\"resolution.nx=10\", \"resolution.ny=20\", \"time.t_end=0.002\", \"output.times=[]\", \"output.vtk=false\"]\n\
                [[member]]\nlabel = \"slow\"\nset = [\"forcing.body_force=1e-4\"]\n\
                [[member]]\nlabel = \"fast\"\nset = [\"forcing.body_force=4e-4\"]\n";
    let path = write("tiny.toml", text);
    let sweep = Sweep::load(&path).unwrap();
    let out = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/test-sweeps/tiny-out");
    let results = sweep.run(&out, false, |_| {}).unwrap();
    assert_eq!(
        results.iter().map(|r| r.label.as_str()).collect::<Vec<_>>(),
        ["slow", "fast"]
    );
    let table = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let rows: Vec<&str> = table.lines().collect();
    assert_eq!(rows.len(), 3, "{table}");
    assert!(
        rows[1].starts_with("slow,ok,") && rows[2].starts_with("fast,ok,"),
        "{table}"
    );
    for (label, scene) in &sweep.scenes {
        let single = swellsph::run::run(
            scene,
            &swellsph::run::RunOptions::quiet(out.join(format!("single-{label}"))),
        )
        .unwrap();
        let member = results
            .iter()
            .find(|r| &r.label == label)
            .and_then(|r| r.summary.as_ref())
            .unwrap();
        assert_eq!(single.steps, member.steps, "{label}");
        assert_eq!(
            single.centerline_velocity.to_bits(),
            member.centerline_velocity.to_bits(),
            "{label}: the sweep's result differs from the single run"
        );
    }
    // The faster member is faster: the table is not the same row twice.
    let v = |r: &swellsph::sweep::MemberResult| r.summary.as_ref().unwrap().centerline_velocity;
    assert!(v(&results[1]) > 3.0 * v(&results[0]));
}

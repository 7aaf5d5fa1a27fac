//! Every invalid value is refused before anything is allocated, with a message naming the key.

use swellsph::scene::{Scene, SceneError};

fn err(scene: &str, sets: &[&str]) -> SceneError {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scene::load(scene, &sets).expect_err("the scene must be refused")
}

/// Each `(--set, key)` case is refused as an invalid value with a message naming the key.
fn each_refused_naming_its_key(scene: &str, cases: &[(&str, &str)]) {
    for (set, key) in cases {
        let e = err(scene, &[set]);
        let msg = e.to_string();
        assert!(
            msg.contains(key),
            "--set {set}: message does not name `{key}`: {msg}"
        );
        assert!(
            matches!(e, SceneError::Invalid { .. }),
            "--set {set}: {msg}"
        );
    }
}

#[test]
fn each_bad_value_names_its_key() {
    let cases: &[(&str, &str)] = &[
        ("geometry.width=0", "geometry.width"),
        ("geometry.length=-1", "geometry.length"),
        ("geometry.length=1e-5", "geometry.length"),
        ("fluid.density=0", "fluid.density"),
        ("fluid.viscosity=-3", "fluid.viscosity"),
        ("fluid.psi1=nan", "fluid.psi1"),
        ("fluid.psi2_ratio=inf", "fluid.psi2_ratio"),
        ("forcing.body_force=nan", "forcing.body_force"),
        ("resolution.nx=0", "resolution.nx"),
        ("resolution.ny=1", "resolution.ny"),
        ("resolution.h_factor=0.5", "resolution.h_factor"),
        ("resolution.wall_layers=2", "resolution.wall_layers"),
        ("resolution.wall_layers=100", "resolution.wall_layers"),
        ("resolution.nx=1000000", "resolution.nx"),
        ("solver.isph_cfl=0", "solver.isph_cfl"),
        ("solver.ppe.tolerance=0.5", "solver.ppe.tolerance"),
        ("solver.ppe.max_iterations=0", "solver.ppe.max_iterations"),
        (
            "solver.ppe.density_invariance=-0.1",
            "solver.ppe.density_invariance",
        ),
        (
            "solver.ppe.density_invariance=1.5",
            "solver.ppe.density_invariance",
        ),
        (
            "solver.ppe.density_invariance=nan",
            "solver.ppe.density_invariance",
        ),
        ("solver.stress_divergence=5", "solver.stress_divergence"),
        ("solver.xsph_epsilon=1.5", "solver.xsph_epsilon"),
        ("solver.density_diffusion=-0.1", "solver.density_diffusion"),
        ("solver.density_diffusion=2", "solver.density_diffusion"),
        ("solver.density_diffusion=nan", "solver.density_diffusion"),
        ("solver.shifting=-1", "solver.shifting"),
        ("solver.shifting=11", "solver.shifting"),
        ("solver.reorder_interval=1000001", "solver.reorder_interval"),
        ("solver.cfl=0", "solver.cfl"),
        ("solver.delta=0.5", "solver.delta"),
        ("solver.sound_speed=-1", "solver.sound_speed"),
        (
            "solver.max_density_deviation=0",
            "solver.max_density_deviation",
        ),
        ("time.t_end=0", "time.t_end"),
        ("time.dt=-1e-6", "time.dt"),
        ("output.times=[0.3,0.1]", "output.times"),
        ("output.times=[-1.0]", "output.times"),
    ];
    each_refused_naming_its_key("poiseuille-newtonian", cases);
    // Case 3's own keys: the full-stress viscous term (Cases 1 and 2 differentiate μ(L + Lᵀ)
    // already) and the implicit viscous step (it takes Case 3's Laplacian μ∇²v implicitly).
    for (set, key) in [
        ("solver.viscous_term=full-stress", "solver.viscous_term"),
        ("solver.viscous_step=implicit", "solver.viscous_step"),
    ] {
        for case in ["1", "2", "4"] {
            let case = format!("solver.stress_divergence={case}");
            let e = err("poiseuille-newtonian", &[&case, set]);
            assert!(matches!(e, SceneError::Invalid { .. }), "{e}");
            assert!(e.to_string().contains(key), "{e}");
        }
        assert!(Scene::load("poiseuille-newtonian", &[set.to_string()]).is_ok());
    }
    // The multigrid preconditioner is BiCGSTAB's: a direct solve takes none.
    let e = err(
        "die-swell-benchmark",
        &["solver.ppe.method=lu", "solver.ppe.preconditioner=amg"],
    );
    assert!(matches!(e, SceneError::Invalid { .. }), "{e}");
    assert!(e.to_string().contains("solver.ppe.preconditioner"), "{e}");
    for sets in [
        &["solver.ppe.method=lu"][..],
        &["solver.ppe.preconditioner=amg"][..],
    ] {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        assert!(
            Scene::load("die-swell-benchmark", &sets).is_ok(),
            "{sets:?}"
        );
    }
    // The developed start belongs to the benchmark die.
    for scene in ["die-swell", "poiseuille-newtonian"] {
        let e = err(scene, &["forcing.initial_velocity=developed"]).to_string();
        assert!(e.contains("forcing.initial_velocity"), "{e}");
    }
    // The implicit step lifts the viscous bound on Δt: the ISPH channel's dt is then its CFL one.
    let d = |sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        Scene::load("channel-second-order-coarse", &sets)
            .unwrap()
            .derived()
    };
    let explicit = d(&["solver.kind=isph", "fluid.model=newtonian"]);
    let implicit = d(&[
        "solver.kind=isph",
        "fluid.model=newtonian",
        "solver.viscous_step=implicit",
    ]);
    assert_eq!(explicit.dt_bound, "viscous");
    assert_eq!(implicit.dt_bound, "cfl");
    assert_eq!(implicit.dt, implicit.dt_cfl);
    assert!(implicit.dt > explicit.dt);
    // `dt_bounds` is the step the bounds give (the projection's `divergence_time = "scene-step"`),
    // also where `time.dt` sets a shorter one.
    assert_eq!(explicit.dt_bounds, explicit.dt_viscous);
    assert_eq!(implicit.dt_bounds, implicit.dt_cfl);
    let dt_half = format!("time.dt={:e}", 0.5 * explicit.dt);
    let halved = d(&[
        "solver.kind=isph",
        "fluid.model=newtonian",
        dt_half.as_str(),
    ]);
    assert_eq!(halved.dt_bound, "scene");
    assert_eq!(halved.dt, 0.5 * explicit.dt);
    assert_eq!(halved.dt_bounds, explicit.dt_bounds);
}

#[test]
fn unknown_keys_and_wrong_types_are_refused() {
    let e = err("poiseuille-newtonian", &["fluid.colour=1"]).to_string();
    assert!(e.contains("fluid.colour"), "{e}");
    let e = err("poiseuille-newtonian", &["resolution.nx=\"many\""]).to_string();
    assert!(e.contains("resolution.nx"), "{e}");
    let e = err("poiseuille-newtonian", &["fluid.model=\"maxwell\""]).to_string();
    assert!(e.contains("fluid.model") && e.contains("maxwell"), "{e}");
    // An unknown variant of a method key: the error names the key and the value.
    for (scene, key, value) in [
        ("poiseuille-newtonian", "solver.viscous_term", "quadratic"),
        ("poiseuille-newtonian", "solver.viscous_step", "crank"),
        ("poiseuille-newtonian", "solver.helmholtz_method", "qr"),
        // CG needs a symmetric matrix; the PPE's wall rows are not (`ppe::Cg`).
        ("die-swell-benchmark", "solver.ppe.method", "cg"),
        ("die-swell-benchmark", "solver.ppe.preconditioner", "ilu"),
        (
            "die-swell-benchmark",
            "solver.density_diffusion_form",
            "shepard",
        ),
        ("die-swell-benchmark", "forcing.initial_velocity", "moving"),
        (
            "die-swell-benchmark",
            "solver.ppe.divergence_time",
            "forever",
        ),
    ] {
        let e = err(scene, &[&format!("{key}=\"{value}\"")]).to_string();
        assert!(e.contains(key) && e.contains(value), "{e}");
    }
    let e = err("poiseuille-newtonian", &["novalue"]).to_string();
    assert!(e.contains("KEY=VALUE"), "{e}");
    let text = "[fluid]\ndensity = 1000.0\nviscosity = 1.0\nshininess = 3\n";
    let e = Scene::parse(text, "inline").unwrap_err().to_string();
    assert!(e.contains("shininess"), "{e}");
}

#[test]
fn every_built_in_scene_is_valid() {
    for (name, _) in swellsph::scene::BUILT_IN {
        Scene::load(name, &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

#[test]
fn each_bad_die_value_names_its_key() {
    let cases: &[(&str, &str)] = &[
        ("observers.swell_stations=[]", "observers.swell_stations"),
        (
            "observers.swell_stations=[0.03,0.01]",
            "observers.swell_stations",
        ),
        (
            "observers.swell_stations=[-0.01]",
            "observers.swell_stations",
        ),
        ("geometry.outflow_length=0.05", "geometry.outflow_length"),
        ("observers.profile_station=0.3", "observers.profile_station"),
        ("observers.sample_interval=0", "observers.sample_interval"),
        ("observers.steady_window=1e-6", "observers.steady_window"),
        (
            "observers.steady_tolerance=1.5",
            "observers.steady_tolerance",
        ),
        ("forcing.target_velocity=-1", "forcing.target_velocity"),
        ("forcing.controller_gain=0", "forcing.controller_gain"),
        (
            "forcing.controller_tolerance=0.9",
            "forcing.controller_tolerance",
        ),
        ("time.t_max=0", "time.t_max"),
        ("time.t_end=-1", "time.t_end"),
        ("output.times=[0.5]", "output.times"),
    ];
    each_refused_naming_its_key("die-swell", cases);
    // Die-only keys are refused on a channel, and t_end = 0 (until steady) too.
    let sets = ["forcing.target_velocity=5".to_string()];
    let e = Scene::load("poiseuille-newtonian", &sets)
        .unwrap_err()
        .to_string();
    assert!(e.contains("forcing.target_velocity"), "{e}");
    let sets = ["time.t_end=0".to_string()];
    let e = Scene::load("poiseuille-newtonian", &sets)
        .unwrap_err()
        .to_string();
    assert!(e.contains("time.t_end"), "{e}");
    // The die-swell scene itself is valid.
    Scene::load("die-swell", &[]).expect("die-swell is valid");
}

#[test]
fn each_bad_benchmark_value_names_its_key() {
    let cases: &[(&str, &str)] = &[
        ("resolution.ny=3", "resolution.ny"),
        ("geometry.die_length=0", "geometry.die_length"),
        ("geometry.die_length=-5", "geometry.die_length"),
        ("geometry.die_length=5.03", "geometry.die_length"),
        ("forcing.mean_velocity=0", "forcing.mean_velocity"),
        ("forcing.mean_velocity=-1", "forcing.mean_velocity"),
        ("forcing.mean_velocity=nan", "forcing.mean_velocity"),
        ("geometry.extrudate_length=6", "geometry.extrudate_length"),
        ("observers.plateau=[8.0,4.0]", "observers.plateau"),
        ("observers.plateau=[0.0,4.0]", "observers.plateau"),
        // The thesis's die's keys are not the benchmark's (they would be ignored).
        ("geometry.length=0.1", "geometry.length"),
        ("geometry.outflow_length=0.2", "geometry.outflow_length"),
        ("resolution.nx=50", "resolution.nx"),
        ("forcing.target_velocity=2", "forcing.target_velocity"),
        ("forcing.body_force=100", "forcing.body_force"),
        (
            "observers.swell_stations=[0.05]",
            "observers.swell_stations",
        ),
        (
            "observers.profile_station=0.01",
            "observers.profile_station",
        ),
    ];
    each_refused_naming_its_key("die-swell-benchmark", cases);
    // And the benchmark's keys are not the thesis's die's or a channel's.
    for scene in ["die-swell", "poiseuille-newtonian"] {
        each_refused_naming_its_key(
            scene,
            &[
                ("geometry.die_length=4", "geometry.die_length"),
                ("geometry.extrudate_length=12", "geometry.extrudate_length"),
                ("forcing.mean_velocity=1", "forcing.mean_velocity"),
                ("observers.plateau=[3.0,6.0]", "observers.plateau"),
            ],
        );
    }
    // The benchmark's derived numbers: an isotropic lattice, the Poiseuille force of its mean
    // velocity, Re = ρUH/η.
    let s = Scene::load("die-swell-benchmark", &[]).expect("the benchmark die is valid");
    let d = s.derived();
    assert_eq!(s.nx(), 100);
    assert!((d.dx - d.dy).abs() < 1e-15 && (d.dy - 0.01 / 20.0).abs() < 1e-15);
    assert!((s.initial_body_force() - 1200.0).abs() < 1e-9);
    assert!((d.reynolds - 1.0).abs() < 1e-12);
    let stations = s.swell_stations_x();
    assert_eq!(stations.len(), 9);
    assert!((stations[0] - 0.09).abs() < 1e-12 && (stations[8] - 0.13).abs() < 1e-12);
}

//! The case file: the paper's numbers, the defaults, and one test per check of
//! docs/CASE_FORMAT.md (each message names the file, the key and the value).

#[macro_use]
mod case_common;

use capsule_case::case::{Case, CaseErrorKind, Inertia};
use case_common::*;
use std::path::{Path, PathBuf};

#[test]
fn fig3_derived_quantities_match_design() {
    let case = fig3();
    assert_eq!(case.name, "fig3");
    assert!(rel(case.flow.mean_velocity, 1.0e-3) < 1e-12);
    let c = case.capsules.first().copied().expect("fig3 has a capsule");
    assert!(rel(c.shear_modulus, 1.6666666666666667e-5) < 1e-12);
    assert!(rel(c.youngs_modulus, 4.996666666666667) < 1e-12);
    assert!(rel(c.radius, 0.35045e-3) < 1e-12);
    assert!(rel(c.unstressed_radius, 0.35045e-3 / 1.1) < 1e-12);
    let k = c.youngs_modulus / (1.0 - 0.499f64.powi(2));
    assert!(rel(c.pre_stress, 0.1 * k) < 1e-12);
    assert!(
        rel(c.line_stiffness, 6.6534e-5) < 1e-4,
        "{}",
        c.line_stiffness
    );
    assert!(
        rel(c.laplace_pressure(), 0.018985) < 1e-4,
        "{}",
        c.laplace_pressure()
    );
    assert!(rel(c.pre_tension(), c.pre_stress * 1e-5) < 1e-15);
    assert_eq!(c.points, 238);
    // cases/paper/fig3.toml starts the capsule at 0.55 mm (not the default L/6) so that it is
    // still in the channel at t = 2 s.
    assert!(rel(c.centre_x, 0.55e-3) < 1e-12);
    assert!(rel(c.capillary_number, 0.06) < 1e-15);
    assert!(rel(case.channel.beta(), 0.43) < 1e-12);
    assert_eq!((case.mesh.nx, case.mesh.ny), (243, 27));
}

#[test]
fn fig3_time_scales_and_stability_estimate() {
    let case = fig3();
    assert!(rel(case.viscous_time(), 0.25) < 1e-12);
    assert!(rel(case.transit_time(), 4.5) < 1e-12);
    let tm = case.membrane_time().unwrap();
    // 0.021 s
    assert!(rel(tm, 1e-3 * 0.35045e-3 / 1.6666666666666667e-5) < 1e-12);
    // (8/π) μ Δx / K with Δx from H0/27 to L/243: docs/PHYSICS.md §6's "3–7e-4 s".
    let (lo, hi) = case.explicit_stability_dt();
    let k = case.capsules[0].line_stiffness;
    let s = 8.0 / std::f64::consts::PI * 1e-3 / k;
    assert!(rel(lo, s * 0.215e-3 / 27.0) < 1e-12, "{lo}");
    assert!(rel(hi, s * 4.5e-3 / 243.0) < 1e-12, "{hi}");
    assert!(
        lo > 3.0e-4 && lo < 3.1e-4 && hi > 7.0e-4 && hi < 7.1e-4,
        "{lo} {hi}"
    );
    assert_eq!(case.resolved_inertia().0, Inertia::Unsteady);
}

#[test]
fn every_shipped_case_is_valid() {
    for rel_path in [
        "cases/paper/fig3.toml",
        "cases/paper/single_phase.toml",
        "cases/ci/fig3_coarse.toml",
        "cases/ci/single_phase_coarse.toml",
    ] {
        let case = Case::from_file(repo_file(rel_path)).unwrap_or_else(|e| panic!("{e}"));
        let stem = Path::new(rel_path).file_stem().unwrap().to_str().unwrap();
        assert_eq!(case.name, stem);
        assert_eq!(case.output.dir, PathBuf::from("results").join(stem));
        assert_eq!(!case.capsules.is_empty(), rel_path.contains("fig3"));
    }
    let single = Case::from_file(repo_file("cases/paper/single_phase.toml")).unwrap();
    assert_eq!(single.explicit_stability_dt().0, f64::INFINITY);
    let coarse = Case::from_file(repo_file("cases/ci/fig3_coarse.toml")).unwrap();
    assert_eq!((coarse.mesh.nx, coarse.mesh.ny), (81, 9));
    assert_eq!(coarse.capsules[0].points, 80);
    assert_eq!(coarse.time.end, 0.03);
}

// ---------------------------------------------------------------------------------------------
#[test]
fn defaults_are_those_of_case_format() {
    let case = parse(&[]).unwrap();
    assert_eq!(case.name, "test_case");
    assert_eq!(case.output.dir, PathBuf::from("results/test_case"));
    // The paper's channel, its domain left to `"auto"` (the default).
    assert_eq!(
        case.channel,
        capsule_case::case::PAPER_CHANNEL.with_domain(capsule_case::channel::Domain::Auto)
    );
    let c = case.capsules[0];
    assert!(rel(c.centre_x, 4.5e-3 / 6.0) < 1e-15);
    assert_eq!(c.points, 238);
    assert_eq!(
        (c.poisson_ratio, c.thickness, c.pre_inflation),
        (0.499, 1.0e-5, 0.1)
    );
    assert!(!c.area_correction);
    let json = serde_json::to_value(&case).unwrap();
    assert_eq!(json["channel"]["domain"], "auto");
    assert_eq!(json["fluid"]["discretisation"], "q2-p1disc");
    assert_eq!(json["fluid"]["viscous_form"], "gradient");
    assert_eq!(json["fluid"]["inertia"], "unsteady");
    assert_eq!(json["fluid"]["time_scheme"], "bdf1");
    assert_eq!(json["flow"]["initial"], "rest");
    assert_eq!(json["coupling"]["scheme"], "iqn-imvj");
    assert_eq!(json["coupling"]["sampling"], "stream-function");
    assert_eq!(json["coupling"]["spreading"], "adjoint");
    assert_eq!(json["coupling"]["stream_spline"], "interpolating");
    assert_eq!(json["coupling"]["kink_correction"], "none");
    assert_eq!(json["coupling"]["predictor"], "constant-velocity");
    assert_eq!(case.coupling.tolerance, 1.0e-3);
    assert_eq!(case.coupling.max_iterations, 50);
    assert_eq!(case.coupling.relaxation, 0.5);
    assert_eq!(case.coupling.reuse, 8);
    assert_eq!(case.coupling.filter, 1.0e-10);
    assert_eq!(case.coupling.max_retries, 4);
    assert_eq!(case.output.fields_every, 100);
    assert_eq!(case.output.snapshots_every, 10);
    assert_eq!(case.output.checkpoint_every, 0);
}

#[test]
fn alternatives_give_the_same_case() {
    let by_ratio = parse(&[]).unwrap();
    let by_values = parse(&[
        ("flow.reynolds", None),
        ("flow.mean_velocity", Some("1.0e-3")),
        ("capsule.radius_ratio", None),
        ("capsule.radius", Some("0.35045e-3")),
        ("capsule.capillary_number", None),
        ("capsule.youngs_modulus", Some("4.996666666666667")),
    ])
    .unwrap();
    assert!(rel(by_values.flow.reynolds, 1.0) < 1e-12);
    let (a, b) = (by_ratio.capsules[0], by_values.capsules[0]);
    assert!(rel(b.radius_ratio, a.radius_ratio) < 1e-12);
    assert!(rel(b.capillary_number, a.capillary_number) < 1e-12);
    assert!(rel(b.shear_modulus, a.shear_modulus) < 1e-12);
    assert!(rel(b.line_stiffness, a.line_stiffness) < 1e-12);
}

#[test]
fn enums_are_kebab_case_strings() {
    let case = parse(&[
        ("fluid.discretisation", Some("\"q1-q1-gls\"")),
        ("fluid.viscous_form", Some("\"symmetric\"")),
        ("fluid.inertia", Some("\"full\"")),
        ("fluid.time_scheme", Some("\"bdf2\"")),
        ("flow.initial", Some("\"steady\"")),
        ("coupling.scheme", Some("\"aitken\"")),
    ])
    .unwrap();
    use capsule_case::case::{CouplingScheme, Discretisation, InitialFlow, TimeScheme};
    assert_eq!(case.fluid.discretisation, Discretisation::Q1Q1Gls);
    assert_eq!(case.fluid.time_scheme, TimeScheme::Bdf2);
    assert_eq!(case.flow.initial, InitialFlow::Steady);
    assert_eq!(case.coupling.scheme, CouplingScheme::Aitken);
    assert_eq!(
        case.resolved_inertia(),
        (Inertia::Full, "as set in the case file".into())
    );
}

#[test]
fn single_phase_case_has_no_capsule() {
    let mut t = text(&[]);
    t = t.replace(
        "[capsule]\nradius_ratio = 1.63\ncapillary_number = 0.06\n",
        "",
    );
    let case = Case::from_str(&t, "sp.toml").unwrap();
    assert!(case.capsules.is_empty());
    assert!(case.membrane_time().is_none());
}

#[test]
fn channel_table_needs_all_three_keys() {
    let msg = error(&[
        ("channel.hs", Some("0.5e-3")),
        ("channel.h0", Some("0.215e-3")),
    ]);
    assert!(
        msg.contains("`channel.length`") && msg.contains("missing"),
        "{msg}"
    );
}

// ---------------------------------------------------------------------------------------------
// Auto inertia.

#[test]
fn auto_inertia_follows_reynolds_and_time_scales() {
    let auto = ("fluid.inertia", Some("\"auto\""));
    let (i, why) = parse(&[auto]).unwrap().resolved_inertia();
    assert_eq!(i, Inertia::Unsteady, "{why}");
    assert!(why.contains("viscous time"), "{why}");
    let (i, why) = parse(&[auto, ("flow.reynolds", Some("20.0"))])
        .unwrap()
        .resolved_inertia();
    assert_eq!(i, Inertia::Full, "{why}");
    assert!(why.contains("Re = 20"), "{why}");
    // A viscous liquid (μ = 10 Pa·s: t_ν = 2.5e-5 s) over a long run, with a capsule whose
    // membrane time is long too (Ca_s = 1e-3 at the same V̄... kept by giving E): quasi-steady.
    let (i, why) = parse(&[
        auto,
        ("fluid.viscosity", Some("10.0")),
        ("flow.reynolds", None),
        ("flow.mean_velocity", Some("1.0e-3")),
        ("capsule.capillary_number", None),
        ("capsule.youngs_modulus", Some("5.0")),
        ("time.end", Some("2.0")),
    ])
    .unwrap()
    .resolved_inertia();
    assert_eq!(i, Inertia::None, "{why}");
}

// One test per check: the message names the file (see `error`), the key and the value.

const CHANNEL: [(&str, Option<&str>); 3] = [
    ("channel.hs", Some("0.5e-3")),
    ("channel.h0", Some("0.215e-3")),
    ("channel.length", Some("4.5e-3")),
];

fn channel_with(
    key: &'static str,
    value: &'static str,
) -> Vec<(&'static str, Option<&'static str>)> {
    let mut e = CHANNEL.to_vec();
    e.push((key, Some(value)));
    e
}

rejects!(
    rejects_beta_above_one,
    channel_with("channel.h0", "0.6e-3"),
    "channel.h0",
    "6e-4"
);
rejects!(
    rejects_zero_beta,
    channel_with("channel.h0", "0.0"),
    "channel.h0",
    "= 0"
);
rejects!(
    rejects_negative_hs,
    channel_with("channel.hs", "-0.5e-3"),
    "channel.hs",
    "-5e-4"
);
rejects!(
    rejects_zero_length,
    channel_with("channel.length", "0.0"),
    "channel.length",
    "= 0"
);
rejects!(rejects_zero_nx, set("mesh.nx", "0"), "mesh.nx", "= 0");
rejects!(rejects_negative_ny, set("mesh.ny", "-3"), "mesh.ny", "-3");
rejects!(
    rejects_negative_density,
    set("fluid.density", "-1000.0"),
    "fluid.density",
    "-1000"
);
rejects!(
    rejects_zero_viscosity,
    set("fluid.viscosity", "0.0"),
    "fluid.viscosity",
    "= 0"
);
rejects!(
    rejects_nan_viscosity,
    set("fluid.viscosity", "nan"),
    "fluid.viscosity",
    "NaN"
);
rejects!(
    rejects_negative_reynolds,
    set("flow.reynolds", "-1.0"),
    "flow.reynolds",
    "-1"
);
rejects!(
    rejects_zero_mean_velocity,
    [("flow.reynolds", None), ("flow.mean_velocity", Some("0.0"))],
    "flow.mean_velocity",
    "= 0"
);
rejects!(
    rejects_poisson_half,
    set("capsule.poisson_ratio", "0.5"),
    "capsule.poisson_ratio",
    "0.5"
);
rejects!(
    rejects_poisson_minus_one,
    set("capsule.poisson_ratio", "-1.0"),
    "capsule.poisson_ratio",
    "-1"
);
rejects!(
    rejects_zero_thickness,
    set("capsule.thickness", "0.0"),
    "capsule.thickness",
    "= 0"
);
rejects!(
    rejects_negative_pre_inflation,
    set("capsule.pre_inflation", "-0.1"),
    "capsule.pre_inflation",
    "-0.1"
);
rejects!(
    rejects_seven_points,
    set("capsule.points", "7"),
    "capsule.points",
    "7"
);
rejects!(
    rejects_negative_radius_ratio,
    set("capsule.radius_ratio", "-1.63"),
    "capsule.radius_ratio",
    "-1.63"
);
rejects!(
    rejects_zero_radius,
    [
        ("capsule.radius_ratio", None),
        ("capsule.radius", Some("0.0"))
    ],
    "capsule.radius",
    "= 0"
);
rejects!(
    rejects_zero_capillary_number,
    set("capsule.capillary_number", "0.0"),
    "capsule.capillary_number",
    "= 0"
);
rejects!(
    rejects_negative_youngs_modulus,
    [
        ("capsule.capillary_number", None),
        ("capsule.youngs_modulus", Some("-5.0"))
    ],
    "capsule.youngs_modulus",
    "-5"
);
rejects!(
    rejects_capsule_crossing_the_inlet,
    set("capsule.centre_x", "0.3e-3"),
    "capsule.centre_x",
    "3e-4"
);
rejects!(
    rejects_capsule_crossing_the_outlet,
    set("capsule.centre_x", "4.3e-3"),
    "capsule.centre_x",
    "4.3e-3"
);
rejects!(rejects_zero_dt, set("time.dt", "0.0"), "time.dt", "= 0");
rejects!(
    rejects_negative_end,
    set("time.end", "-1.0"),
    "time.end",
    "-1"
);
rejects!(
    rejects_end_before_dt,
    set("time.end", "5.0e-4"),
    "time.end",
    "5e-4"
);
rejects!(
    rejects_zero_tolerance,
    set("coupling.tolerance", "0.0"),
    "coupling.tolerance",
    "= 0"
);
rejects!(
    rejects_zero_max_iterations,
    set("coupling.max_iterations", "0"),
    "coupling.max_iterations",
    "= 0"
);
rejects!(
    rejects_relaxation_above_one,
    set("coupling.relaxation", "1.5"),
    "coupling.relaxation",
    "1.5"
);
rejects!(
    rejects_negative_reuse,
    set("coupling.reuse", "-1"),
    "coupling.reuse",
    "-1"
);
rejects!(
    rejects_negative_filter,
    set("coupling.filter", "-1.0"),
    "coupling.filter",
    "-1"
);
rejects!(
    rejects_negative_max_retries,
    set("coupling.max_retries", "-2"),
    "coupling.max_retries",
    "-2"
);
rejects!(
    rejects_negative_fields_every,
    set("output.fields_every", "-1"),
    "output.fields_every",
    "-1"
);
rejects!(
    rejects_negative_snapshots_every,
    set("output.snapshots_every", "-1"),
    "output.snapshots_every",
    "-1"
);
rejects!(
    rejects_negative_checkpoint_every,
    set("output.checkpoint_every", "-1"),
    "output.checkpoint_every",
    "-1"
);
rejects!(rejects_empty_name, set("name", "\"\""), "name", "\"\"");

#[test]
fn rejects_capsule_touching_the_wall_and_says_how_far_it_is() {
    // At the throat the wall is H0 = 0.215 mm from the axis; a = 0.35045 mm.
    let msg = error(&set("capsule.centre_x", "2.25e-3"));
    assert_names(&msg, "capsule.centre_x", "2.25e-3");
    assert!(msg.contains("wall") && msg.contains("2.15e-4"), "{msg}");
}

#[test]
fn touching_is_distance_equal_to_radius() {
    // A radius equal to the distance to the wall from the default centre is rejected; one a
    // hair smaller is accepted.
    let c = capsule_case::case::PAPER_CHANNEL;
    let (d, _) = capsule_case::case::distance_to_wall(&c, c.length / 6.0, 0.0);
    let at = format!("{d:e}");
    let below = format!("{:e}", d * (1.0 - 1e-9));
    let edits = |r: &str| {
        vec![
            ("capsule.radius_ratio", None),
            ("capsule.radius", Some(r.to_string())),
        ]
    };
    let owned = edits(&at);
    let borrowed: Vec<(&str, Option<&str>)> =
        owned.iter().map(|(k, v)| (*k, v.as_deref())).collect();
    let msg = error(&borrowed);
    assert!(
        msg.contains("`capsule.centre_x`") && msg.contains("default, ℓ/6"),
        "{msg}"
    );
    let owned = edits(&below);
    let borrowed: Vec<(&str, Option<&str>)> =
        owned.iter().map(|(k, v)| (*k, v.as_deref())).collect();
    parse(&borrowed).expect("a capsule just clear of the wall is valid");
}

#[test]
fn rejects_both_reynolds_and_mean_velocity() {
    let msg = error(&[("flow.mean_velocity", Some("1.0e-3"))]);
    assert!(
        msg.contains("`flow.reynolds`") && msg.contains("`flow.mean_velocity`"),
        "{msg}"
    );
    assert!(msg.contains("both"), "{msg}");
}

#[test]
fn rejects_neither_radius_nor_radius_ratio() {
    let msg = error(&[("capsule.radius_ratio", None)]);
    assert!(
        msg.contains("`capsule.radius_ratio`") && msg.contains("`capsule.radius`"),
        "{msg}"
    );
    assert!(msg.contains("neither"), "{msg}");
}

#[test]
fn rejects_both_capillary_number_and_youngs_modulus() {
    let msg = error(&[("capsule.youngs_modulus", Some("5.0"))]);
    assert!(
        msg.contains("`capsule.capillary_number`") && msg.contains("both"),
        "{msg}"
    );
}

// ---------------------------------------------------------------------------------------------
// toml's errors: file, line, column and key.

#[test]
fn type_error_names_key_line_and_value() {
    let msg = error(&set("capsule.poisson_ratio", "\"half\""));
    assert!(msg.contains("`capsule.poisson_ratio`"), "{msg}");
    assert!(msg.contains("\"half\""), "{msg}");
    let line = text(&set("capsule.poisson_ratio", "\"half\""))
        .lines()
        .position(|l| l.starts_with("poisson_ratio"))
        .unwrap()
        + 1;
    assert!(
        msg.starts_with(&format!("cases/test_case.toml:{line}:")),
        "{msg}"
    );
}

#[test]
fn unknown_key_is_an_error_naming_it() {
    let msg = error(&set("capsule.radiuss", "1.0"));
    assert!(
        msg.contains("`capsule.radiuss`") && msg.contains("unknown field"),
        "{msg}"
    );
    let msg = error(&set("colour", "\"red\""));
    assert!(
        msg.contains("`colour`") && msg.contains("unknown field"),
        "{msg}"
    );
}

#[test]
fn unknown_variant_is_an_error_naming_key_and_value() {
    let msg = error(&set("fluid.discretisation", "\"q2-p1\""));
    assert!(
        msg.contains("`fluid.discretisation`") && msg.contains("q2-p1"),
        "{msg}"
    );
    assert!(
        msg.contains("q2-p1disc"),
        "the expected values are listed: {msg}"
    );
}

#[test]
fn missing_key_is_an_error_naming_it() {
    let msg = error(&[("time.dt", None)]);
    assert!(
        msg.contains("`time.dt`") && msg.contains("missing"),
        "{msg}"
    );
    let t = text(&[]).replace("[mesh]\nnx = 24\nny = 4\n", "");
    let msg = Case::from_str(&t, "x.toml").unwrap_err().to_string();
    assert!(msg.starts_with("x.toml: `mesh`: missing"), "{msg}");
}

#[test]
fn syntax_error_gives_line_and_key() {
    let t = text(&[]).replace("viscosity = 1.0e-3", "viscosity = 1.0e-3 Pa");
    let line = t.lines().position(|l| l.starts_with("viscosity")).unwrap() + 1;
    let e = Case::from_str(&t, "bad.toml").unwrap_err();
    let msg = e.to_string();
    assert!(msg.starts_with(&format!("bad.toml:{line}:")), "{msg}");
    assert!(msg.contains("`fluid.viscosity`"), "{msg}");
    assert!(matches!(e.kind, CaseErrorKind::Toml { .. }));
}

#[test]
fn validation_errors_point_at_the_line_of_the_key() {
    let t = text(&set("capsule.poisson_ratio", "0.7"));
    let line = t
        .lines()
        .position(|l| l.starts_with("poisson_ratio"))
        .unwrap()
        + 1;
    let msg = Case::from_str(&t, "p.toml").unwrap_err().to_string();
    assert!(
        msg.starts_with(&format!("p.toml:{line}:1: `capsule.poisson_ratio` = 0.7")),
        "{msg}"
    );
}

#[test]
fn missing_file_names_it() {
    let msg = Case::from_file("no/such/case.toml")
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("no/such/case.toml") && msg.contains("cannot read"),
        "{msg}"
    );
}

#[test]
fn invalid_case_files_in_tests_data() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    for (file, key) in [
        ("poisson_ratio_half.toml", "capsule.poisson_ratio"),
        ("unknown_key.toml", "fluid.viscosty"),
        ("capsule_at_throat.toml", "capsule.centre_x"),
    ] {
        let e = Case::from_file(data.join(file)).unwrap_err();
        assert_eq!(e.key(), Some(key), "{e}");
        assert!(e.to_string().contains(file), "{e}");
        assert!(e.position.is_some(), "{e}");
    }
}

// The membrane law and the bending modulus: tests/case_laws.rs.

/// A tool's `--spline NAME` takes the names the case file takes (serde's kebab-case).
#[test]
fn the_stream_splines_names_are_the_case_files() {
    use capsule_case::case::StreamSpline;
    for s in [
        StreamSpline::Interpolating,
        StreamSpline::QuasiInterpolating,
    ] {
        let json = serde_json::to_value(s).unwrap();
        assert_eq!(json, s.name());
        assert_eq!(StreamSpline::from_name(s.name()), Some(s));
    }
    assert_eq!(StreamSpline::from_name("b-spline"), None);
}

/// `coupling.kink_correction = "field"` is the Rust fluid's membrane-frame kink field: one
/// half ring on the axis, quasi-steady Stokes, the stream-function transfer. Each other
/// scene is refused by the key, with why.
#[test]
fn the_kink_field_is_accepted_for_one_capsule_on_the_axis_in_stokes_flow_only() {
    let field = |extra: &[(&'static str, Option<&'static str>)]| {
        let mut edits = vec![
            ("fluid.inertia", Some("\"none\"")),
            ("coupling.kink_correction", Some("\"field\"")),
        ];
        edits.extend_from_slice(extra);
        edits
    };
    let case = parse(&field(&[])).expect("one capsule on the axis in Stokes flow");
    assert_eq!(case.coupling.kink_correction.name(), "field");
    for (edits, why) in [
        (
            field(&[("fluid.inertia", Some("\"unsteady\""))]),
            "unsteady",
        ),
        (field(&[("capsule.centre_y", Some("0.05e-3"))]), "axis"),
        (
            field(&[("coupling.sampling", Some("\"basis\""))]),
            "stream-function",
        ),
    ] {
        let msg = error(&edits);
        assert_names(&msg, "coupling.kink_correction", "\"field\"");
        assert!(msg.contains(why), "{why} not in: {msg}");
    }
    // Two capsules on the axis: the field carries one ring's load.
    let two = text(&field(&[]))
        + "\n[[capsule]]\nradius_ratio = 1.0\ncapillary_number = 0.06\ncentre_x = 3.0e-3\n";
    let two = two.replacen("[capsule]\n", "[[capsule]]\n", 1);
    let msg = Case::from_str(&two, "cases/test_case.toml")
        .expect_err("two capsules")
        .to_string();
    assert!(
        msg.contains("coupling.kink_correction") && msg.contains("has 2"),
        "{msg}"
    );
}

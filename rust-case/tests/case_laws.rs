//! The membrane-law keys of the case file: `capsule.law`, `capsule.skalak_c`,
//! `capsule.bending_modulus` (docs/CASE_FORMAT.md): defaults, each law's pre-stress and moduli,
//! bending in the stability estimate, and the errors.

#[macro_use]
mod case_common;

use capsule_case::case::Case;
use case_common::*;

#[test]
fn membrane_law_defaults_to_the_papers_hookean_without_bending() {
    use capsule_case::case::MembraneLaw;
    let c = parse(&[]).unwrap().capsules[0];
    assert_eq!(c.law, MembraneLaw::Hookean);
    assert_eq!((c.skalak_c, c.bending_modulus), (1.0, 0.0));
    assert_eq!(
        c.pre_stress,
        c.pre_inflation * (c.youngs_modulus / (1.0 - 0.499 * 0.499))
    );
    assert_eq!(c.tangent_line_stiffness(), c.line_stiffness);
    let json = serde_json::to_value(parse(&[]).unwrap()).unwrap();
    assert_eq!(json["capsules"][0]["law"], "hookean");
    assert_eq!(json["capsules"][0]["skalak_c"], 1.0);
    assert_eq!(json["capsules"][0]["bending_modulus"], 0.0);
}

#[test]
fn each_law_has_its_pre_stress_and_tangent_modulus() {
    use capsule_case::case::MembraneLaw;
    let hooke = parse(&[]).unwrap().capsules[0];
    let g = hooke.shear_modulus / hooke.thickness;
    let l: f64 = 1.1;
    let nh = parse(&set("capsule.law", "\"neo-hookean\""))
        .unwrap()
        .capsules[0];
    assert_eq!(nh.law, MembraneLaw::NeoHookean);
    assert!(rel(nh.pre_stress, g * (l - l.powi(-3))) < 1e-14);
    assert!(
        rel(
            nh.tangent_line_stiffness(),
            g * (1.0 + 3.0 * l.powi(-4)) * 1e-5
        ) < 1e-14
    );
    assert!(rel(nh.small_strain_line_stiffness(), 4.0 * hooke.shear_modulus) < 1e-14);
    let sk = parse(&[
        ("capsule.law", Some("\"skalak\"")),
        ("capsule.skalak_c", Some("0.4")),
    ])
    .unwrap()
    .capsules[0];
    assert!(rel(sk.pre_stress, g * 1.4 * l * (l * l - 1.0)) < 1e-14);
    assert!(rel(sk.small_strain_line_stiffness(), 2.8 * hooke.shear_modulus) < 1e-14);
    // the Laplace load of the law: T0·h/a
    assert!(rel(sk.laplace_pressure(), sk.pre_stress * 1e-5 / sk.radius) < 1e-14);
}

#[test]
fn bending_enters_the_explicit_stability_estimate() {
    // dt ≲ 8μ/(K k + κ k³), k = π/Δx: κ = 0 gives the (8/π)μΔx/K of before; a κ with
    // κ k² = K at the smallest cell halves the estimate there.
    let base = parse(&[]).unwrap();
    let (lo0, hi0) = base.explicit_stability_dt();
    let c = base.capsules[0];
    let (dx_min, _) = base.quad_mesh().cell_size_range();
    let k = std::f64::consts::PI / dx_min;
    let kappa = c.line_stiffness / (k * k);
    let text = format!("{kappa:e}");
    let bent = Case::from_str(
        &text_with_owned("capsule.bending_modulus", &text),
        "cases/test_case.toml",
    )
    .unwrap();
    let (lo, hi) = bent.explicit_stability_dt();
    assert!(rel(lo, 0.5 * lo0) < 1e-12, "{lo} vs {lo0}");
    assert!(hi < hi0 && hi > 0.5 * hi0);
}

fn text_with_owned(key: &str, value: &str) -> String {
    let (table, k) = key.rsplit_once('.').unwrap();
    text(&[]).replace(
        &format!("[{table}]\n"),
        &format!("[{table}]\n{k} = {value}\n"),
    )
}

#[test]
fn unknown_law_is_an_error_naming_key_value_and_choices() {
    let msg = error(&set("capsule.law", "\"mooney-rivlin\""));
    assert!(
        msg.contains("`capsule.law`") && msg.contains("mooney-rivlin"),
        "{msg}"
    );
    for choice in ["hookean", "neo-hookean", "skalak"] {
        assert!(msg.contains(choice), "{choice} not listed: {msg}");
    }
}

rejects!(
    rejects_negative_bending_modulus,
    set("capsule.bending_modulus", "-1e-18"),
    "capsule.bending_modulus",
    "-1e-18"
);
rejects!(
    rejects_skalak_c_at_minus_one_half,
    [
        ("capsule.law", Some("\"skalak\"")),
        ("capsule.skalak_c", Some("-0.5"))
    ],
    "capsule.skalak_c",
    "-0.5"
);
rejects!(
    rejects_skalak_c_not_finite,
    set("capsule.skalak_c", "nan"),
    "capsule.skalak_c",
    "NaN"
);

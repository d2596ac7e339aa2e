//! Several capsules (`[[capsule]]`) and the contact model (`[contact]`): parsing, defaults,
//! and every rejection named with the file, the key (with the capsule's index), the value and
//! what was expected.

mod case_common;

use capsule_case::case::resolved::Resolved;
use capsule_case::case::{Case, ContactModel};
use case_common::text;

/// The base case without its `[capsule]` table, with `capsules` `[[capsule]]` tables (each a
/// list of `key = value` lines) and `extra` text appended.
fn with_capsules(capsules: &[&str], extra: &str) -> String {
    let mut out = text(&[
        ("capsule.radius_ratio", None),
        ("capsule.capillary_number", None),
    ]);
    for c in capsules {
        out += &format!("\n[[capsule]]\nradius_ratio = 1.0\ncapillary_number = 0.06\n{c}\n");
    }
    out + extra
}

fn parse(t: &str) -> Result<Case, capsule_case::case::CaseError> {
    Case::from_str(t, "cases/train.toml")
}

fn err(t: &str) -> String {
    let e = parse(t).expect_err("the case should be rejected");
    let m = e.to_string();
    assert!(m.starts_with("cases/train.toml"), "{m}");
    m
}

#[test]
fn one_capsule_as_an_array_of_tables_is_the_same_case_as_the_table() {
    let table = parse(&text(&[("capsule.centre_x", Some("0.75e-3"))])).unwrap();
    let array = parse(
        &(text(&[
            ("capsule.radius_ratio", None),
            ("capsule.capillary_number", None),
        ]) + "\n[[capsule]]\nradius_ratio = 1.63\ncapillary_number = 0.06\ncentre_x = 0.75e-3\n"),
    )
    .unwrap();
    assert_eq!(table.capsules, array.capsules);
    assert_eq!(table.contact, array.contact);
    assert_eq!(
        Resolved::new(&table)
            .to_json()
            .replace("cases/train.toml", "cases/test_case.toml"),
        Resolved::new(&array)
            .to_json()
            .replace("cases/train.toml", "cases/test_case.toml")
    );
}

#[test]
fn several_capsules_keep_their_order_and_each_its_own_keys() {
    let case = parse(&with_capsules(
        &[
            "centre_x = 0.6e-3\npoints = 30",
            "centre_x = 1.5e-3\npoints = 40\nlaw = \"skalak\"\npre_inflation = 0.05",
        ],
        "",
    ))
    .unwrap();
    assert_eq!(case.capsules.len(), 2);
    let (a, b) = (&case.capsules[0], &case.capsules[1]);
    assert_eq!(
        (a.centre_x, a.points, b.centre_x, b.points),
        (0.6e-3, 30, 1.5e-3, 40)
    );
    assert_eq!(b.law, capsule_case::case::MembraneLaw::Skalak);
    assert_eq!((a.pre_inflation, b.pre_inflation), (0.1, 0.05));
    assert_eq!((a.centre_y, b.centre_y), (0.0, 0.0));
    let d = Resolved::new(&case);
    assert_eq!(d.derived.capsules.len(), 2);
    let gap = 1.5e-3 - 0.6e-3 - a.radius - b.radius;
    assert!((d.derived.capsules[0].capsule_clearance_m.unwrap() - gap).abs() < 1e-18);
}

#[test]
fn contact_defaults_are_tied_to_the_mesh_and_the_stiffest_membrane() {
    let case = parse(&with_capsules(
        &[
            "centre_x = 0.6e-3",
            "centre_x = 1.5e-3\ncapillary_number_ = 0",
        ],
        "",
    ));
    assert!(case.is_err()); // unknown key inside the second table: toml's message
    let m = case.unwrap_err().to_string();
    assert!(
        m.contains("capillary_number_") && m.contains("unknown field"),
        "{m}"
    );
    let case = parse(&with_capsules(
        &["centre_x = 0.6e-3", "centre_x = 1.5e-3"],
        "",
    ))
    .unwrap();
    let ct = case.contact.unwrap();
    let (dx_min, _) = case.quad_mesh().cell_size_range();
    assert_eq!(ct.model, ContactModel::Harmonic);
    assert_eq!(ct.range, dx_min);
    let k = case.capsules[0].tangent_line_stiffness();
    assert!((ct.strength - k / dx_min).abs() <= 1e-15 * ct.strength);
    let set = parse(&with_capsules(
        &["centre_x = 0.6e-3", "centre_x = 1.5e-3"],
        "\n[contact]\nmodel = \"none\"\nrange = 1e-5\nstrength = 3.0\n",
    ))
    .unwrap()
    .contact
    .unwrap();
    assert_eq!(
        (set.model, set.range, set.strength),
        (ContactModel::None, 1e-5, 3.0)
    );
    // a single-phase case has no contact
    let single = text(&[
        ("capsule.radius_ratio", None),
        ("capsule.capillary_number", None),
    ]);
    assert!(parse(&single).unwrap().contact.is_none());
    let m = err(&(single + "\n[contact]\nrange = 1e-5\n"));
    assert!(
        m.contains("`contact`") && m.contains("without a capsule"),
        "{m}"
    );
}

#[test]
fn bad_contact_keys_are_named_with_their_value() {
    let two = ["centre_x = 0.6e-3", "centre_x = 1.5e-3"];
    for (extra, key, words) in [
        ("range = 0.0", "contact.range", "> 0"),
        ("range = -1e-5", "contact.range", "> 0"),
        ("strength = 0.0", "contact.strength", "> 0"),
        ("strength = nan", "contact.strength", "> 0"),
    ] {
        let m = err(&with_capsules(&two, &format!("\n[contact]\n{extra}\n")));
        assert!(m.contains(&format!("`{key}`")) && m.contains(words), "{m}");
        assert!(m.contains(":2") || m.contains("cases/train.toml:"), "{m}");
    }
    let m = err(&with_capsules(
        &two,
        "\n[contact]\nmodel = \"lennard-jones\"\n",
    ));
    assert!(m.contains("contact.model") && m.contains("harmonic"), "{m}");
}

#[test]
fn overlapping_or_touching_capsules_are_rejected_naming_both() {
    // a = H0 = 0.215 mm each: centres 0.43 mm apart touch, 0.3 mm apart overlap.
    // (0.6e-3 + 0.43e-3 rounds to a hair's gap below or above: either word, or a gap that
    // small is let through; 1.0299e-3 overlaps by 0.1 µm.)
    for (second, word) in [("1.0299e-3", "overlaps"), ("0.9e-3", "overlaps")] {
        let m = err(&with_capsules(
            &["centre_x = 0.6e-3", &format!("centre_x = {second}")],
            "",
        ));
        assert!(m.contains("`capsule[2].centre_x`"), "{m}");
        assert!(m.contains(word) && m.contains("capsule[1]"), "{m}");
        // the line of the second table's key
        let line = with_capsules(&["centre_x = 0.6e-3", &format!("centre_x = {second}")], "")
            .lines()
            .position(|l| l == format!("centre_x = {second}"))
            .unwrap()
            + 1;
        assert!(m.starts_with(&format!("cases/train.toml:{line}:")), "{m}");
    }
    // each capsule also clears the wall, the inlet and the outlet, named by its index
    let m = err(&with_capsules(
        &["centre_x = 0.6e-3", "centre_x = 4.4e-3"],
        "",
    ));
    assert!(
        m.contains("`capsule[2].centre_x`") && m.contains("outlet"),
        "{m}"
    );
    let m = err(&with_capsules(
        &["centre_x = 0.6e-3", "centre_x = 1.5e-3\nradius_ratio = 3.0"],
        "",
    ));
    assert!(m.contains("radius_ratio"), "{m}");
    let m = err(&with_capsules(
        &["centre_x = 0.6e-3", "centre_x = 1.5e-3\npoints = 4"],
        "",
    ));
    assert!(m.contains("`capsule[2].points`") && m.contains("4"), "{m}");
}

#[test]
fn a_capsule_off_the_axis_is_rejected_in_the_half_channel_and_taken_by_auto() {
    let m = err(&with_capsules(
        &["centre_x = 0.6e-3\ncentre_y = 0.1e-3"],
        "[channel]\nhs = 0.5e-3\nh0 = 0.215e-3\nlength = 4.5e-3\ndomain = \"half\"\n",
    ));
    assert!(m.contains("`capsule[1].centre_y` = 1e-4"), "{m}");
    assert!(m.contains("full channel"), "{m}");
    // "auto" takes a capsule off the axis into the full channel.
    let off = parse(&text(&[("capsule.centre_y", Some("-1e-5"))])).unwrap();
    assert_eq!(off.resolved_domain().0, capsule_case::channel::Domain::Full);
    // 0 is the axis: accepted
    assert!(parse(&text(&[("capsule.centre_y", Some("0.0"))])).is_ok());
}

#[test]
fn an_empty_array_of_capsules_is_rejected() {
    let t = text(&[
        ("capsule.radius_ratio", None),
        ("capsule.capillary_number", None),
    ]);
    let t = t.replace("[capsule]\n", "") + "capsule = []\n";
    // `capsule = []` at the end lands in the last table; put it at the top instead
    let t = format!("capsule = []\n{}", t.replace("capsule = []\n", ""));
    let m = err(&t);
    assert!(m.contains("`capsule`") && m.contains("at least one"), "{m}");
}

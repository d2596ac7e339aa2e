//! The wall-profile keys of the case file: `channel.profile`, `channel.throats`,
//! `channel.profile_file` (docs/CASE_FORMAT.md `[channel]`): what they build, the mesh they
//! give, the mesh file that reads back, and the errors.

#[macro_use]
mod case_common;

use capsule_case::case::{Case, MeshSpec};
use capsule_case::channel::Profile;
use capsule_case::mesh::QuadMesh;
use case_common::*;
use std::path::{Path, PathBuf};

const L: f64 = 4.5e-3;

fn cosine_edits(
    extra: &[(&'static str, Option<&'static str>)],
) -> Vec<(&'static str, Option<&'static str>)> {
    let mut e = vec![
        ("channel.hs", Some("0.5e-3")),
        ("channel.h0", Some("0.215e-3")),
        ("channel.length", Some("4.5e-3")),
    ];
    e.extend_from_slice(extra);
    e
}

/// A fresh directory for the wall files of one test.
fn dir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("capsule-walls-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The case of `edits` as if written at `dir/case.toml` (so a relative wall file is in
/// `dir`).
fn parse_in(
    dir: &Path,
    edits: &[(&str, Option<&str>)],
) -> Result<Case, capsule_case::case::CaseError> {
    Case::from_str(&text(edits), dir.join("case.toml"))
}

/// The seed cosine written as a wall file at the `n + 1` points `x_k = kL/n`.
fn cosine_file(dir: &Path, n: usize) -> PathBuf {
    let c = capsule_case::Channel::cosine(0.5e-3, 0.215e-3, L, 1);
    let mut s = String::from("# the seed channel's cosine (Eq. 1)\nx, H\n");
    for k in 0..=n {
        let x = if k == n { L } else { k as f64 * L / n as f64 };
        s += &format!("{x:e}, {:e}\n", c.height(x));
    }
    let path = dir.join("cosine.csv");
    std::fs::write(&path, s).unwrap();
    path
}

#[test]
fn the_cosine_is_the_default_profile_with_one_throat() {
    let case = parse(&cosine_edits(&[])).unwrap();
    assert_eq!(case.channel.profile, Profile::Cosine { throats: 1 });
    assert_eq!(case.channel.throats(), vec![0.5 * L]);
    let json = serde_json::to_value(&case).unwrap();
    assert_eq!(json["channel"]["profile"]["kind"], "cosine");
    assert_eq!(json["channel"]["profile"]["throats"], 1);
}

#[test]
fn throats_repeat_the_cosine_over_the_length() {
    // Three pores of the seed channel's length.
    let case = parse(&cosine_edits(&[
        ("channel.throats", Some("3")),
        ("channel.length", Some("1.35e-2")),
    ]))
    .unwrap();
    let ch = &case.channel;
    let l = 3.0 * L;
    assert!((ch.period() - L).abs() < 1e-18);
    let t = ch.throats();
    assert_eq!(t.len(), 3);
    for (k, x) in t.iter().enumerate() {
        assert!((x - (k as f64 + 0.5) * l / 3.0).abs() < 1e-15);
        assert!((ch.height(*x) - 0.215e-3).abs() < 1e-18);
    }
    // The default capsule sits at ℓ/6, upstream of the first throat, not at L/6 (a throat).
    assert!((case.capsules[0].centre_x - l / 18.0).abs() < 1e-15);
}

#[test]
fn a_wall_file_of_the_cosine_gives_the_cosine_mesh() {
    let d = dir("cosine-mesh");
    let nx = 24;
    cosine_file(&d, nx);
    let case = parse_in(&d, &[("channel.profile_file", Some("\"cosine.csv\""))]).unwrap();
    let ch = &case.channel;
    assert!(matches!(ch.profile, Profile::Table(_)));
    // Length from the last row; Hs = H(0), H0 = min H.
    assert_eq!(ch.length, L);
    assert_eq!(ch.hs, 0.5e-3);
    assert!((ch.h0 - 0.215e-3).abs() < 1e-18);
    assert_eq!(ch.throats(), vec![0.5 * L]);
    let cosine = QuadMesh::channel(
        &capsule_case::Channel::cosine(0.5e-3, 0.215e-3, L, 1),
        &MeshSpec { nx, ny: 4 },
    );
    let table = case.quad_mesh();
    for (a, b) in table.nodes.iter().zip(&cosine.nodes) {
        assert!((a[0] - b[0]).abs() <= 1e-12 * L && (a[1] - b[1]).abs() <= 1e-12 * L);
    }
    let lub = |c: &capsule_case::Channel| c.lubrication_pressure_drop(1e-3, 1e-3);
    // 25 rows: PCHIP is close to the cosine, not equal (the estimate integrates H between rows).
    let r = lub(ch) / lub(&cosine.channel);
    assert!((r - 1.0).abs() < 5e-3, "{r}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn mesh_files_of_every_profile_read_back() {
    let d = dir("msh");
    cosine_file(&d, 30);
    for edits in [
        cosine_edits(&[("channel.throats", Some("2"))]),
        vec![("channel.profile_file", Some("\"cosine.csv\""))],
    ] {
        let case = parse_in(&d, &edits).unwrap();
        let mesh = case.quad_mesh();
        let path = d.join("mesh.msh");
        mesh.write_msh(&path).unwrap();
        assert_eq!(QuadMesh::read_msh(&path).unwrap(), mesh);
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_given_length_must_be_covered_by_the_file() {
    let d = dir("cover");
    cosine_file(&d, 12);
    let file = ("channel.profile_file", Some("\"cosine.csv\""));
    let short = parse_in(&d, &[file, ("channel.length", Some("3.0e-3"))]).unwrap();
    assert_eq!(short.channel.length, 3.0e-3);
    let e = parse_in(&d, &[file, ("channel.length", Some("5.0e-3"))])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`channel.profile_file`") && e.contains("not the channel [0, 0.005]"),
        "{e}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn bad_wall_files_name_the_file_and_the_line() {
    let d = dir("bad");
    let file = ("channel.profile_file", Some("\"wall.csv\""));
    let case_err = |body: &str| {
        std::fs::write(d.join("wall.csv"), body).unwrap();
        parse_in(&d, &[file]).unwrap_err().to_string()
    };
    let e = case_err("x,H\n0,5e-4\n1e-3,4e-4\n1e-3,3e-4\n");
    assert!(
        e.contains("wall.csv: line 4") && e.contains("increase strictly"),
        "{e}"
    );
    let e = case_err("0,5e-4\n1e-3,-4e-4\n");
    assert!(e.contains("line 2") && e.contains("must be > 0"), "{e}");
    let e = case_err("0,5e-4\n1e-3,4e-4,1\n");
    assert!(e.contains("line 2") && e.contains("two columns"), "{e}");
    let e = case_err("# only a comment\n0,5e-4\n");
    assert!(e.contains("at least two rows"), "{e}");
    std::fs::remove_file(d.join("wall.csv")).unwrap();
    let e = parse_in(&d, &[file]).unwrap_err().to_string();
    assert!(
        e.contains("`channel.profile_file` = \"wall.csv\"") && e.contains("cannot read"),
        "{e}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

rejects!(
    rejects_zero_throats,
    cosine_edits(&[("channel.throats", Some("0"))]),
    "channel.throats",
    "= 0"
);
rejects!(
    rejects_too_many_throats,
    cosine_edits(&[("channel.throats", Some("1001"))]),
    "channel.throats",
    "1001"
);
rejects!(
    rejects_a_file_profile_without_a_file,
    cosine_edits(&[("channel.profile", Some("\"file\""))]),
    "channel.profile",
    "\"file\""
);
rejects!(
    rejects_a_file_with_the_cosine_profile,
    cosine_edits(&[
        ("channel.profile", Some("\"cosine\"")),
        ("channel.profile_file", Some("\"w.csv\""))
    ]),
    "channel.profile_file",
    "\"w.csv\""
);
rejects!(
    rejects_hs_with_a_wall_file,
    vec![
        ("channel.hs", Some("0.5e-3")),
        ("channel.profile_file", Some("\"w.csv\""))
    ],
    "channel.hs",
    "5e-4"
);
rejects!(
    rejects_throats_with_a_wall_file,
    vec![
        ("channel.throats", Some("2")),
        ("channel.profile_file", Some("\"w.csv\""))
    ],
    "channel.throats",
    "2"
);

#[test]
fn the_cosine_needs_its_three_keys_even_with_throats() {
    let msg = error(&[
        ("channel.throats", Some("2")),
        ("channel.hs", Some("0.5e-3")),
    ]);
    assert!(
        msg.contains("`channel.h0`") && msg.contains("missing"),
        "{msg}"
    );
}

#[test]
fn check_warns_of_a_wall_the_mesh_does_not_resolve() {
    use capsule_case::case::resolved::Resolved;
    let warnings = |edits: &[(&str, Option<&str>)]| Resolved::new(&parse(edits).unwrap()).warnings;
    let three = cosine_edits(&[
        ("channel.throats", Some("3")),
        ("channel.length", Some("1.35e-2")),
    ]);
    // BASE has nx = 24: 8 cells a period, and 24 is a multiple of 3.
    let w = warnings(&three);
    assert!(w.iter().any(|m| m.contains("8 cells a period")), "{w:?}");
    assert!(!w.iter().any(|m| m.contains("not a multiple")), "{w:?}");
    let mut odd = three.clone();
    odd.push(("mesh.nx", Some("49")));
    let w = warnings(&odd);
    assert!(
        w.iter()
            .any(|m| m.contains("not a multiple") && m.contains("use 48 or 51")),
        "{w:?}"
    );
    let mut fine = three;
    fine.push(("mesh.nx", Some("48")));
    assert!(!warnings(&fine)
        .iter()
        .any(|m| m.contains("channel.throats")));
}

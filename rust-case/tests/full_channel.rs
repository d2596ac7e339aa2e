//! The full channel `−H(x) ≤ y ≤ H(x)` (`channel.domain = "full"`): its mesh is the half
//! mesh and its mirror image, with the wall on both sides; its mesh file records the domain
//! and reads back; its checksum; and the case key (default `"auto"`, resolved to half with
//! its reason when every capsule is on the axis, to full when one is not; a capsule off the
//! axis refused in `"half"`, one that reaches either wall refused).

#[macro_use]
mod case_common;

use capsule_case::case::{MeshSpec, PAPER_CHANNEL};
use capsule_case::channel::Domain;
use capsule_case::mesh::{FacetMarker, MeshChecksum, MeshError, QuadMesh};
use case_common::*;
use std::path::{Path, PathBuf};

fn mesh(domain: Domain, nx: usize, ny: usize) -> QuadMesh {
    QuadMesh::channel(&PAPER_CHANNEL.with_domain(domain), &MeshSpec { nx, ny })
}

fn tmp(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("full_channel");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn the_full_mesh_is_the_half_mesh_and_its_exact_mirror_image() {
    let (nx, ny) = (24, 5);
    let half = mesh(Domain::Half, nx, ny);
    let full = mesh(Domain::Full, nx, ny);
    assert_eq!(
        (full.rows(), full.axis_row(), full.domain()),
        (2 * ny, ny, Domain::Full)
    );
    assert_eq!(
        (half.rows(), half.axis_row(), half.domain()),
        (ny, 0, Domain::Half)
    );
    assert_eq!(full.nodes.len(), (nx + 1) * (2 * ny + 1));
    assert_eq!(full.cells.len(), 2 * nx * ny);
    let n = |j: usize, i: usize| j * (nx + 1) + i;
    for j in 0..=ny {
        for i in 0..=nx {
            // Upper half: the half mesh, bit for bit; lower half: its mirror, bit for bit.
            assert_eq!(full.nodes[n(ny + j, i)], half.nodes[n(j, i)]);
            let [x, y] = half.nodes[n(j, i)];
            assert_eq!(full.nodes[n(ny - j, i)], [x, -y]);
        }
    }
    // Cells counter-clockwise (positive area) in both halves.
    for c in &full.cells {
        let p: Vec<[f64; 2]> = c.iter().map(|&k| full.nodes[k]).collect();
        let a: f64 = (0..4)
            .map(|k| p[k][0] * p[(k + 1) % 4][1] - p[(k + 1) % 4][0] * p[k][1])
            .sum();
        assert!(a > 0.0, "cell {c:?} not counter-clockwise");
    }
}

#[test]
fn the_wall_is_on_both_sides_and_there_is_no_symmetry_plane() {
    let (nx, ny) = (30, 4);
    let m = mesh(Domain::Full, nx, ny);
    let count = |mk: FacetMarker| m.facets.iter().filter(|f| f.1 == mk).count();
    assert_eq!(count(FacetMarker::Wall), 2 * nx);
    assert_eq!(count(FacetMarker::Symmetry), 0);
    assert_eq!(count(FacetMarker::Inlet), 2 * ny);
    assert_eq!(count(FacetMarker::Outlet), 2 * ny);
    for ([a, b], mk) in &m.facets {
        if *mk == FacetMarker::Wall {
            for k in [a, b] {
                let [x, y] = m.nodes[*k];
                assert_eq!(y.abs(), m.channel.height(x), "wall node off y = ±H(x)");
            }
        }
    }
    // The boundary walk is closed and counter-clockwise: each facet starts where the last ended.
    for w in m.facets.windows(2) {
        assert_eq!(w[0].0[1], w[1].0[0]);
    }
    assert_eq!(m.facets.last().unwrap().0[1], m.facets[0].0[0]);
}

#[test]
fn locate_inverts_the_map_below_the_axis_too() {
    let m = mesh(Domain::Full, 10, 3);
    for (c, cell) in m.cells.iter().enumerate() {
        for &(xi, eta) in &[(0.25, 0.5), (0.9, 0.1), (0.5, 0.99), (0.0, 0.5)] {
            let p: Vec<[f64; 2]> = cell.iter().map(|&n| m.nodes[n]).collect();
            let w = [
                (1.0 - xi) * (1.0 - eta),
                xi * (1.0 - eta),
                xi * eta,
                (1.0 - xi) * eta,
            ];
            let x: f64 = (0..4).map(|k| w[k] * p[k][0]).sum();
            let y: f64 = (0..4).map(|k| w[k] * p[k][1]).sum();
            let loc = m.locate(x, y).expect("inside");
            assert_eq!(loc.cell, c, "({x}, {y})");
            assert!((loc.xi - xi).abs() < 1e-12 && (loc.eta - eta).abs() < 1e-12);
        }
    }
    let x = 1e-3;
    let h = m.channel.height(x);
    assert!(m.locate(x, -h * 0.999).is_some());
    // The axis belongs to the upper half's first row.
    let on_axis = m.locate(x, 0.0).unwrap();
    assert_eq!((on_axis.cell / m.nx, on_axis.eta), (m.axis_row(), 0.0));
    assert!(m.locate(x, -h * 1.01).is_none());
    assert!(m.locate(x, h * 1.01).is_none());
    // The half channel still refuses y < 0.
    assert!(mesh(Domain::Half, 10, 3).locate(x, -1e-6).is_none());
}

#[test]
fn the_mesh_file_records_the_domain_and_reads_back() {
    for domain in [Domain::Half, Domain::Full] {
        let m = mesh(domain, 27, 3);
        let path = tmp(&format!("{}.msh", domain.name()));
        m.write_msh(&path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains(&format!("\ndomain {}\n$EndCapsuleChannel", domain.name())));
        assert_eq!(QuadMesh::read_msh(&path).unwrap(), m);
    }
    // A file of before the key: no `domain` line, the half channel.
    let half = mesh(Domain::Half, 9, 2);
    let old = half.to_msh_string().replace("domain half\n", "");
    assert_eq!(QuadMesh::from_msh_str(&old, "old.msh").unwrap(), half);
    // A full mesh said to be half (or the reverse) is refused, naming the domain.
    let full = mesh(Domain::Full, 9, 2);
    let lie = full.to_msh_string().replace("domain full", "domain half");
    let e = QuadMesh::from_msh_str(&lie, "lie.msh").unwrap_err();
    assert!(matches!(e, MeshError::Mismatch { .. }), "{e}");
    assert!(e.to_string().contains("half channel"), "{e}");
    let bad = full
        .to_msh_string()
        .replace("domain full", "domain quarter");
    let e = QuadMesh::from_msh_str(&bad, "bad.msh").unwrap_err();
    assert!(
        e.to_string().contains("`domain half` or `domain full`"),
        "{e}"
    );
}

#[test]
fn the_full_checksum_has_both_walls_and_the_mirror_sums() {
    let (nx, ny) = (81, 9);
    let h = MeshChecksum::of(&mesh(Domain::Half, nx, ny));
    let f = MeshChecksum::of(&mesh(Domain::Full, nx, ny));
    assert_eq!((f.facets.wall, f.facets.symmetry), (2 * nx, 0));
    assert_eq!((f.facets.inlet, f.facets.outlet), (2 * ny, 2 * ny));
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    // Σx over 2ny+1 rows; Σy and Σxy vanish by the mirror; Σy² is twice the half's (the
    // axis row adds nothing); the two walls' midpoints cancel in y.
    assert!(rel(f.sum_x, (2 * ny + 1) as f64 * (nx + 1) as f64 * 4.5 / 2.0) < 1e-14);
    assert!(f.sum_y.abs() < 1e-13 && f.sum_xy.abs() < 1e-12, "{f:?}");
    assert!(rel(f.sum_yy, 2.0 * h.sum_yy) < 1e-14);
    assert!(f.facet_midpoint_sum.wall[1].abs() < 1e-13);
    assert!(
        rel(
            f.facet_midpoint_sum.wall[0],
            2.0 * h.facet_midpoint_sum.wall[0]
        ) < 1e-14
    );
    assert!(!f.differences(&h, 1e-12).is_empty());
}

// The case key.

const CHANNEL: [(&str, Option<&str>); 3] = [
    ("channel.hs", Some("0.5e-3")),
    ("channel.h0", Some("0.215e-3")),
    ("channel.length", Some("4.5e-3")),
];

fn with_domain(value: &'static str, capsule: bool) -> Vec<(&'static str, Option<&'static str>)> {
    let mut e = CHANNEL.to_vec();
    e.push(("channel.domain", Some(value)));
    if !capsule {
        e.push(("capsule.radius_ratio", None));
        e.push(("capsule.capillary_number", None));
    }
    e
}

#[test]
fn auto_is_the_default_and_resolves_to_half_saying_why() {
    let case = parse(&CHANNEL).unwrap();
    assert_eq!(case.channel.domain, Domain::Auto);
    let (d, why) = case.resolved_domain();
    assert_eq!(d, Domain::Half);
    assert!(
        why.starts_with("auto:") && why.contains("capsule's centre is on the axis"),
        "{why}"
    );
    assert_eq!(case.quad_mesh().domain(), Domain::Half);
    let single = parse(&with_domain("\"auto\"", false)).unwrap();
    let (d, why) = single.resolved_domain();
    assert_eq!(d, Domain::Half);
    assert!(why.contains("no capsule"), "{why}");
    // Without a [channel] table (the paper's channel) too.
    assert_eq!(fig3().resolved_domain().0, Domain::Half);
}

#[test]
fn full_single_phase_is_meshed_full_and_in_the_resolved_json() {
    let case = parse(&with_domain("\"full\"", false)).unwrap();
    let (d, why) = case.resolved_domain();
    assert_eq!((d, why.as_str()), (Domain::Full, "as set in the case file"));
    let m = case.quad_mesh();
    assert_eq!((m.domain(), m.rows()), (Domain::Full, 2 * case.mesh.ny));
    let json: serde_json::Value =
        serde_json::from_str(&capsule_case::case::resolved::Resolved::new(&case).to_json())
            .unwrap();
    assert_eq!(
        json["schema_version"],
        capsule_case::case::resolved::SCHEMA_VERSION
    );
    assert_eq!(json["channel"]["domain"], "full");
    assert_eq!(json["derived"]["domain"], "full");
    assert_eq!(json["derived"]["domain_reason"], "as set in the case file");
    assert_eq!(json["derived"]["cells"], 2 * case.mesh.nx * case.mesh.ny);
    let half = parse(&with_domain("\"half\"", true)).unwrap();
    assert_eq!(
        half.resolved_domain(),
        (Domain::Half, "as set in the case file".into())
    );
}

rejects!(
    rejects_an_unknown_domain,
    with_domain("\"quarter\"", false),
    "channel.domain",
    "quarter"
);

/// A capsule of `a = H0` (ā = 1) at `centre_y` in the given domain.
fn off_axis(
    domain: &'static str,
    centre_y: &'static str,
) -> Vec<(&'static str, Option<&'static str>)> {
    let mut e = with_domain(domain, true);
    e.push(("capsule.radius_ratio", Some("1.0")));
    e.push(("capsule.centre_y", Some(centre_y)));
    e
}

#[test]
fn a_capsule_in_the_full_channel_is_accepted_on_and_off_the_axis() {
    let on = parse(&with_domain("\"full\"", true)).unwrap();
    assert_eq!(on.resolved_domain().0, Domain::Full);
    let off = parse(&off_axis("\"full\"", "-0.1e-3")).unwrap();
    assert_eq!(off.capsules[0].centre_y, -0.1e-3);
    assert_eq!(off.resolved_domain().0, Domain::Full);
}

#[test]
fn auto_picks_the_full_channel_for_a_capsule_off_the_axis_and_says_why() {
    let case = parse(&off_axis("\"auto\"", "0.1e-3")).unwrap();
    let (d, why) = case.resolved_domain();
    assert_eq!(d, Domain::Full);
    assert!(
        why.starts_with("auto:") && why.contains("capsule is off the axis (centre_y = 1e-4 m)"),
        "{why}"
    );
    assert_eq!(case.quad_mesh().domain(), Domain::Full);
    let json: serde_json::Value =
        serde_json::from_str(&capsule_case::case::resolved::Resolved::new(&case).to_json())
            .unwrap();
    assert_eq!(json["derived"]["domain"], "full");
    assert_eq!(json["capsules"][0]["centre_y"], 0.1e-3);
    // The wall clearance is to the nearer wall, the upper one here.
    let clear = json["derived"]["capsules"][0]["wall_clearance_m"]
        .as_f64()
        .unwrap();
    let on_axis = parse(&off_axis("\"auto\"", "0.0")).unwrap();
    let json0: serde_json::Value =
        serde_json::from_str(&capsule_case::case::resolved::Resolved::new(&on_axis).to_json())
            .unwrap();
    let clear0 = json0["derived"]["capsules"][0]["wall_clearance_m"]
        .as_f64()
        .unwrap();
    assert!(clear < clear0 - 0.05e-3 && clear > 0.0, "{clear} {clear0}");
}

rejects!(
    rejects_a_capsule_off_the_axis_in_the_half_channel,
    off_axis("\"half\"", "0.1e-3"),
    "capsule.centre_y",
    "1e-4"
);
rejects!(
    rejects_a_capsule_through_the_upper_wall,
    off_axis("\"auto\"", "0.25e-3"),
    "capsule.centre_y",
    "2.5e-4"
);
rejects!(
    rejects_a_capsule_through_the_lower_wall,
    off_axis("\"full\"", "-0.25e-3"),
    "capsule.centre_y",
    "-2.5e-4"
);

#[test]
fn the_refusals_off_the_axis_say_why() {
    let msg = error(&off_axis("\"half\"", "0.1e-3"));
    assert!(
        msg.contains("channel.domain = \"half\"") && msg.contains("full channel"),
        "{msg}"
    );
    // Inside the channel (|y| + a = 0.427 < H = 0.42875 mm) but nearer the converging wall
    // than its radius (0.2136 mm).
    let msg = error(&off_axis("\"full\"", "-0.212e-3"));
    assert!(msg.contains("y = ±H(x)"), "{msg}");
    let msg = error(&off_axis("\"auto\"", "0.212e-3"));
    assert!(
        msg.contains("`capsule.centre_y`") && msg.contains("nearer wall"),
        "{msg}"
    );
}

#[test]
fn the_vtu_files_of_the_full_mesh_have_both_walls() {
    let m = mesh(Domain::Full, 12, 3);
    let (cells, facets) = (tmp("full.vtu"), tmp("full_facets.vtu"));
    m.write_vtu(&cells).unwrap();
    m.write_facets_vtu(&facets).unwrap();
    let c = std::fs::read_to_string(&cells).unwrap();
    assert!(c.contains("NumberOfPoints=\"91\" NumberOfCells=\"72\""));
    let f = std::fs::read_to_string(&facets).unwrap();
    assert!(f.contains("NumberOfPoints=\"91\" NumberOfCells=\"36\""));
    let start = f.find("Name=\"marker\"").unwrap();
    let body = &f[start..];
    let body = &body[body.find('\n').unwrap() + 1..body.find("</DataArray>").unwrap()];
    let markers: Vec<&str> = body.lines().collect();
    for (tag, count) in [("1", 6), ("2", 6), ("3", 24), ("4", 0)] {
        assert_eq!(
            markers.iter().filter(|&&t| t.trim() == tag).count(),
            count,
            "marker {tag}"
        );
    }
}

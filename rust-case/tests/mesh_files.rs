//! The mesh files: MSH 2.2 write → read, the checksum of the paper mesh, the facet counts, the
//! checks of the reader, the VTU files, and meshio reading what we write.

use capsule_case::case::{MeshSpec, PAPER_CHANNEL};
use capsule_case::mesh::{FacetMarker, MeshChecksum, MeshError, QuadMesh};
use std::path::{Path, PathBuf};
use std::process::Command;

fn mesh(nx: usize, ny: usize) -> QuadMesh {
    QuadMesh::channel(&PAPER_CHANNEL, &MeshSpec { nx, ny })
}

fn tmp(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("mesh_files");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn write_then_read_gives_the_same_mesh() {
    for (nx, ny) in [(243, 27), (81, 9), (7, 1), (1, 3)] {
        let m = mesh(nx, ny);
        let path = tmp(&format!("roundtrip_{nx}x{ny}.msh"));
        m.write_msh(&path).unwrap();
        let back = QuadMesh::read_msh(&path).unwrap();
        assert_eq!(back, m, "{nx} × {ny}: not identical (bit for bit)");
    }
}

#[test]
fn facets_per_marker() {
    for (nx, ny) in [(243, 27), (81, 9), (5, 2)] {
        let c = MeshChecksum::of(&mesh(nx, ny));
        assert_eq!(c.facets.inlet, ny);
        assert_eq!(c.facets.outlet, ny);
        assert_eq!(c.facets.wall, nx);
        assert_eq!(c.facets.symmetry, nx);
        assert_eq!(c.nodes, (nx + 1) * (ny + 1));
        assert_eq!(c.cells, nx * ny);
    }
}

#[test]
fn paper_mesh_checksum_is_stable() {
    // tests/data/paper_mesh_checksum.json was written by `capsule mesh cases/paper/fig3.toml`
    // and agrees with the checksum dolfinx computes from the same file (fenicsx_fluid.mesh).
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/paper_mesh_checksum.json");
    let stored = MeshChecksum::read_json(data).unwrap();
    let now = MeshChecksum::of(&mesh(243, 27));
    assert_eq!(now.differences(&stored, 1e-12), Vec::<String>::new());
}

#[test]
fn checksum_sums_match_closed_forms() {
    // Lengths in mm. Σx over the nodes = (ny+1)(nx+1)L/2; the inlet and outlet facet midpoints
    // sum to ny·Hs/2 in y; the wall midpoints to Σ_{i<nx} H(x_i) = nx·Hs(1+β)/2 (the cosine
    // sums to zero over a period).
    let (nx, ny) = (243usize, 27usize);
    let c = MeshChecksum::of(&mesh(nx, ny));
    let (hs, l, beta) = (0.5, 4.5, 0.43);
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    assert!(rel(c.sum_x, (ny + 1) as f64 * (nx + 1) as f64 * l / 2.0) < 1e-14);
    assert!(rel(c.facet_midpoint_sum.inlet[1], ny as f64 * hs / 2.0) < 1e-14);
    assert!(rel(c.facet_midpoint_sum.outlet[1], ny as f64 * hs / 2.0) < 1e-14);
    assert!(rel(c.facet_midpoint_sum.outlet[0], ny as f64 * l) < 1e-14);
    assert_eq!(c.facet_midpoint_sum.inlet[0], 0.0);
    assert_eq!(c.facet_midpoint_sum.symmetry[1], 0.0);
    assert!(rel(c.facet_midpoint_sum.symmetry[0], nx as f64 * l / 2.0) < 1e-14);
    assert!(
        rel(
            c.facet_midpoint_sum.wall[1],
            nx as f64 * hs * (1.0 + beta) / 2.0
        ) < 1e-12
    );
}

#[test]
fn checksum_does_not_depend_on_node_order_and_sees_a_moved_node() {
    let m = mesh(81, 9);
    let c = MeshChecksum::of(&m);
    let mut reversed = m.clone();
    reversed.nodes.reverse();
    let n = m.nodes.len();
    for cell in reversed.cells.iter_mut() {
        cell.iter_mut().for_each(|v| *v = n - 1 - *v);
    }
    for (f, _) in reversed.facets.iter_mut() {
        f.iter_mut().for_each(|v| *v = n - 1 - *v);
    }
    assert_eq!(
        MeshChecksum::of(&reversed).differences(&c, 1e-12),
        Vec::<String>::new()
    );
    let mut moved = m.clone();
    moved.nodes[100][1] *= 1.0 + 1e-6;
    let d = MeshChecksum::of(&moved).differences(&c, 1e-12);
    assert!(d.iter().any(|s| s.starts_with("sum_y")), "{d:?}");
}

#[test]
fn checksum_json_has_the_keys_of_architecture() {
    let j = serde_json::to_value(MeshChecksum::of(&mesh(4, 2))).unwrap();
    for key in [
        "nodes", "cells", "facets", "sum_x", "sum_y", "sum_xx", "sum_xy", "sum_yy",
    ] {
        assert!(j.get(key).is_some(), "{key}");
    }
    for m in FacetMarker::ALL {
        assert!(j["facets"][m.name()].is_u64());
        assert_eq!(
            j["facet_midpoint_sum"][m.name()].as_array().unwrap().len(),
            2
        );
    }
}

// ---------------------------------------------------------------------------------------------
// The reader refuses what is not our mesh, naming the file and the line.

fn read_edited(name: &str, edit: impl Fn(String) -> String) -> MeshError {
    let text = edit(mesh(6, 2).to_msh_string());
    QuadMesh::from_msh_str(&text, name).expect_err("the edited file should be refused")
}

#[test]
fn reader_rejects_files_that_are_not_our_mesh() {
    type Edit = Box<dyn Fn(String) -> String>;
    let cases: Vec<(&str, Edit, &str)> = vec![
        (
            "no_channel.msh",
            Box::new(|t: String| {
                let a = t.find("$CapsuleChannel").unwrap();
                let b = t.find("$EndCapsuleChannel\n").unwrap() + "$EndCapsuleChannel\n".len();
                format!("{}{}", &t[..a], &t[b..])
            }),
            "no $CapsuleChannel",
        ),
        (
            "msh4.msh",
            Box::new(|t: String| t.replacen("2.2 0 8", "4.1 0 8", 1)),
            "expected MSH 2.2 ASCII",
        ),
        (
            "binary.msh",
            Box::new(|t: String| t.replacen("2.2 0 8", "2.2 1 8", 1)),
            "expected MSH 2.2 ASCII",
        ),
        (
            "cell_tag.msh",
            Box::new(|t: String| t.replacen(" 3 2 10 10 ", " 3 2 11 11 ", 1)),
            "quad with tag 11",
        ),
        (
            "facet_tag.msh",
            Box::new(|t: String| t.replacen(" 1 2 4 4 ", " 1 2 7 7 ", 1)),
            "boundary line with tag 7",
        ),
        (
            "wrong_marker.msh",
            Box::new(|t: String| t.replacen(" 1 2 4 4 ", " 1 2 3 3 ", 1)),
            "wall 7/6, symmetry 5/6",
        ),
        (
            "twisted_quad.msh",
            Box::new(|t: String| {
                let i = t.find(" 3 2 10 10 ").unwrap();
                let end = t[i..].find('\n').unwrap() + i;
                let mut f: Vec<String> = t[i..end].split(' ').map(str::to_string).collect();
                let n = f.len();
                f.swap(n - 1, n - 2);
                format!("{}{}{}", &t[..i], f.join(" "), &t[end..])
            }),
            "quad 1 has nodes",
        ),
        (
            "truncated.msh",
            Box::new(|t: String| {
                // The file ends two elements early, at a line boundary.
                let body = &t[..t.find("$EndElements").unwrap() - 1];
                let cut = body.rfind('\n').unwrap();
                body[..body[..cut].rfind('\n').unwrap() + 1].to_string()
            }),
            "the file ends",
        ),
        (
            "node_tag.msh",
            Box::new(|t: String| {
                let nodes = t.find("$Nodes").unwrap();
                format!("{}{}", &t[..nodes], t[nodes..].replacen("\n2 ", "\n5 ", 1))
            }),
            "node tag 5, expected 2",
        ),
        (
            "triangle.msh",
            Box::new(|t: String| t.replacen(" 3 2 10 10 1 2 9 8", " 2 2 10 10 1 2 9", 1)),
            "element type 2",
        ),
    ];
    for (name, edit, expected) in cases {
        let e = read_edited(name, edit);
        let msg = e.to_string();
        assert!(msg.starts_with(name), "{name}: {msg}");
        assert!(
            msg.contains(expected),
            "{name}: `{expected}` not in `{msg}`"
        );
    }
}

#[test]
fn format_errors_give_the_line() {
    let e = read_edited("x.msh", |t| t.replacen("2.2 0 8", "4.1 0 8", 1));
    assert!(e.to_string().starts_with("x.msh:2: "), "{e}");
}

#[test]
fn moved_node_is_named() {
    let m = mesh(6, 2);
    let mut text = m.to_msh_string();
    let line = format!("\n9 {:e} {:e} 0\n", m.nodes[8][0], m.nodes[8][1]);
    assert!(text.contains(&line));
    text = text.replacen(
        &line,
        &format!("\n9 {:e} {:e} 0\n", m.nodes[8][0], 1.1 * m.nodes[8][1]),
        1,
    );
    let msg = QuadMesh::from_msh_str(&text, "moved.msh")
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("node 9") && msg.contains("(i, j) = (1, 1)"),
        "{msg}"
    );
}

// ---------------------------------------------------------------------------------------------
// VTU files and meshio.

#[test]
fn vtu_files_have_the_mesh_and_the_markers() {
    let m = mesh(12, 3);
    let (cells, facets) = (tmp("mesh.vtu"), tmp("facets.vtu"));
    m.write_vtu(&cells).unwrap();
    m.write_facets_vtu(&facets).unwrap();
    // The values of the DataArray `name`, one per line.
    fn array<'a>(xml: &'a str, name: &str) -> Vec<&'a str> {
        let start = xml.find(&format!("Name=\"{name}\"")).unwrap();
        let body = &xml[start..];
        let body = &body[body.find('\n').unwrap() + 1..body.find("</DataArray>").unwrap()];
        body.lines().collect()
    }
    let c = std::fs::read_to_string(&cells).unwrap();
    assert!(
        c.contains("NumberOfPoints=\"52\" NumberOfCells=\"36\""),
        "{c}"
    );
    assert_eq!(array(&c, "types"), vec!["9"; 36]);
    assert_eq!(array(&c, "connectivity")[0], "0 1 14 13");
    assert_eq!(array(&c, "offsets").last(), Some(&"144"));
    assert_eq!(array(&c, "cell")[35], "35");
    let f = std::fs::read_to_string(&facets).unwrap();
    assert!(
        f.contains("NumberOfPoints=\"52\" NumberOfCells=\"30\""),
        "{f}"
    );
    assert_eq!(array(&f, "types"), vec!["3"; 30]);
    let markers = array(&f, "marker");
    for (tag, count) in [("1", 3), ("2", 3), ("3", 12), ("4", 12)] {
        assert_eq!(
            markers.iter().filter(|&&m| m == tag).count(),
            count,
            "marker {tag}"
        );
    }
}

/// Debian's interpreter with meshio (docs/PHYSICS.md §9). Without it the test FAILS with the reason,
/// unless the explicit switch `CAPSULE_ALLOW_SKIP=1` (README "Tests"; CI never sets it)
/// makes it a visible skip (`None`).
fn meshio() -> Option<&'static str> {
    let py = "/usr/bin/python3";
    let ok = Command::new(py)
        .args(["-c", "import meshio"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        let why = format!("{py} cannot import meshio (python3-meshio)");
        if std::env::var("CAPSULE_ALLOW_SKIP").as_deref() == Ok("1") {
            eprintln!("SKIPPED (CAPSULE_ALLOW_SKIP=1): {why}");
            return None;
        }
        panic!("{why}; set CAPSULE_ALLOW_SKIP=1 to skip instead");
    }
    Some(py)
}

#[test]
fn meshio_reads_the_msh_and_the_vtu_files() {
    let Some(py) = meshio() else { return };
    let m = mesh(243, 27);
    let (msh, vtu, facets) = (
        tmp("meshio.msh"),
        tmp("meshio.vtu"),
        tmp("meshio_facets.vtu"),
    );
    m.write_msh(&msh).unwrap();
    m.write_vtu(&vtu).unwrap();
    m.write_facets_vtu(&facets).unwrap();
    let script = r#"
import sys, collections, meshio, numpy as np
m = meshio.read(sys.argv[1])
tags = collections.Counter()
for block, phys in zip(m.cells, m.cell_data["gmsh:physical"]):
    for t in np.unique(phys):
        tags[(block.type, int(t))] += int(np.sum(phys == t))
print(len(m.points), ",".join(f"{k[0]}:{k[1]}:{v}" for k, v in sorted(tags.items())))
print(repr(float(m.points[:, 0].sum() * 1e3)), sorted(m.field_data))
v = meshio.read(sys.argv[2]); f = meshio.read(sys.argv[3])
print(len(v.points), v.cells[0].type, len(v.cells[0].data), f.cells[0].type,
      sorted(collections.Counter(f.cell_data["marker"][0].tolist()).items()))
"#;
    let out = Command::new(py)
        .args(["-c", script])
        .args([&msh, &vtu, &facets])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // meshio prints a blank line of its own.
    let lines: Vec<&str> = text.lines().filter(|l| !l.is_empty()).collect();
    assert_eq!(
        lines[0],
        "6832 line:1:27,line:2:27,line:3:243,line:4:243,quad:10:6561"
    );
    let sum_x: f64 = lines[1].split_whitespace().next().unwrap().parse().unwrap();
    let ours = MeshChecksum::of(&m).sum_x;
    assert!((sum_x - ours).abs() < 1e-12 * ours, "{sum_x} vs {ours}");
    assert!(
        lines[1].contains("'fluid', 'inlet', 'outlet', 'symmetry', 'wall'"),
        "{}",
        lines[1]
    );
    assert_eq!(
        lines[2],
        "6832 quad 6561 line [(1, 27), (2, 27), (3, 243), (4, 243)]"
    );
}

#[test]
fn fields_vtu_gives_meshio_the_point_data_bit_for_bit_and_the_time() {
    use capsule_case::mesh::vtu::PointArray;
    let Some(py) = meshio() else { return };
    let m = mesh(81, 9);
    // Values with all their digits: what is read back must be the same doubles.
    let p: Vec<f64> = m
        .nodes
        .iter()
        .map(|[x, y]| (x * 1e3).sin() / (1.0 + y))
        .collect();
    let u: Vec<[f64; 2]> = m.nodes.iter().map(|[x, y]| [x / 3.0, -y * 7.0]).collect();
    let mut grid = m.vtu_grid();
    grid.point_data = vec![("p", PointArray::Scalar(&p)), ("u", PointArray::Vector(&u))];
    grid.time = Some(0.123456789012345);
    let path = tmp("fields.vtu");
    grid.write(&path).unwrap();
    let xml = std::fs::read_to_string(&path).unwrap();
    assert!(xml.contains("Name=\"TimeValue\""), "{}", &xml[..400]);
    assert!(xml.contains(">1.23456789012345e-1<"), "{}", &xml[..400]);
    let script = r#"
import sys, meshio, numpy as np
v = meshio.read(sys.argv[1])
np.save(sys.argv[2], np.column_stack([v.point_data["p"], v.point_data["u"]]))
"#;
    let npy = tmp("fields_read.npy");
    let out = Command::new(py)
        .args(["-c", script])
        .args([&path, &npy])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The .npy of a float64 (N, 4) array: a header, then the doubles little-endian.
    let bytes = std::fs::read(&npy).unwrap();
    let header = u16::from_le_bytes([bytes[8], bytes[9]]) as usize + 10;
    let read: Vec<f64> = bytes[header..]
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .collect();
    assert_eq!(read.len(), 4 * m.nodes.len());
    for (k, row) in read.chunks_exact(4).enumerate() {
        assert_eq!(row, [p[k], u[k][0], u[k][1], 0.0], "point {k}");
    }
}

//! The composite quadrature of body forces (`Assembler::body_force_vector_composite`), which
//! the tangential-kink correction of docs/STUDIES.md §3 needs for a load on one side of a
//! membrane:
//! - on a smooth force it converges to the cell's 4×4 Gauss rule at the fourth order of the
//!   sub-cell size (2×2 Gauss per sub-cell on the cosine-mapped, non-affine cells);
//! - on a force that jumps inside cells (a half disc of load on the axis) its total converges
//!   to the exact integral, the area of the half disc, which the 4×4 rule misses.

use capsule_case::case::MeshSpec;
use capsule_case::mesh::QuadMesh;
use capsule_case::Channel;
use capsule_fluid::assembly::Assembler;
use capsule_fluid::space::{DofMap, Geometry, PressureSpace};

fn seed_assembler(nx: usize, ny: usize) -> Assembler {
    let channel = Channel::cosine(0.5e-3, 0.215e-3, 4.5e-3, 1);
    let mesh = QuadMesh::channel(&channel, &MeshSpec { nx, ny });
    Assembler::new(
        DofMap::new(&mesh, PressureSpace::P1Disc),
        Geometry::new(&mesh, 0.5e-3),
    )
}

fn max_difference(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn composite_rule_converges_to_the_cell_rule_on_a_smooth_force() {
    let a = seed_assembler(27, 3);
    // Scaled coordinates: the channel is 9 long and 1 high.
    let f = |x: f64, y: f64| [(0.7 * x).sin() * (1.0 + y * y), (0.3 * x).cos() * y];
    let reference = a.body_force_vector(&f);
    let scale = reference.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let errors: Vec<f64> = [1, 2, 4]
        .iter()
        .map(|&n| max_difference(&a.body_force_vector_composite(&f, &|_| n), &reference) / scale)
        .collect();
    let orders: Vec<f64> = errors.windows(2).map(|e| (e[0] / e[1]).log2()).collect();
    println!("relative errors {errors:?}, orders {orders:?}");
    assert!(
        errors[2] < 2e-5,
        "4×4 sub-cells off the 4×4 rule by {:.2e}",
        errors[2]
    );
    for p in orders {
        assert!(
            (3.5..4.5).contains(&p),
            "order {p:.2} of the 2×2 Gauss sub-cells, 4 expected"
        );
    }
}

#[test]
fn composite_rule_integrates_a_load_that_jumps_inside_cells() {
    let a = seed_assembler(81, 9);
    // A half disc of unit x-load on the axis, radius 0.4 (0.2 mm), centre x = 1.5 (0.75 mm).
    let (x0, radius) = (1.5, 0.4);
    let f = |x: f64, y: f64| {
        if (x - x0).hypot(y) < radius {
            [1.0, 0.0]
        } else {
            [0.0, 0.0]
        }
    };
    let exact = 0.5 * std::f64::consts::PI * radius * radius;
    // The Q2 basis sums to one, so the u_x loads sum to ∫ f_x = the half disc's area.
    let total = |b: &[f64]| -> f64 {
        let dofs = &a.dofs;
        (0..dofs.velocity_nodes)
            .map(|k| b[dofs.velocity_dof(k, 0)])
            .sum()
    };
    let cell_rule = (total(&a.body_force_vector(&f)) - exact).abs() / exact;
    let composite: Vec<f64> = [4, 16, 64]
        .iter()
        .map(|&n| (total(&a.body_force_vector_composite(&f, &|_| n)) - exact).abs() / exact)
        .collect();
    println!("relative error of the area: 4×4 rule {cell_rule:.2e}, composite {composite:?}");
    assert!(
        composite[2] < 1e-4,
        "64² sub-cells: area off by {:.2e}",
        composite[2]
    );
    assert!(
        composite[2] < cell_rule / 20.0,
        "no better than the 4×4 rule ({cell_rule:.2e})"
    );
    // Skipping cells where the force vanishes changes nothing.
    let centre_cell = |c: usize| {
        let p = a.geometry.map(c, 0.5, 0.5);
        if (p[0] - x0).hypot(p[1]) < radius + 0.2 {
            16
        } else {
            0
        }
    };
    let all = a.body_force_vector_composite(&f, &|_| 16);
    let some = a.body_force_vector_composite(&f, &centre_cell);
    assert_eq!(max_difference(&all, &some), 0.0);
}

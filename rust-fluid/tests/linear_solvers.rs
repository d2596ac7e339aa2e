//! The sparse `LDLᵀ` in the saddle-point order: one back-solve must already be accurate for
//! both pressure spaces (regression: with plain AMD the cell-local P1disc pressures were
//! eliminated first, got regularised pivots −δ, and one back-solve left a relative residual
//! of 3e-2 on the seed mesh).

mod common;

use capsule_case::case::{Inertia, ViscousForm};
use capsule_fluid::assembly::{Convection, OperatorSpec};
use capsule_fluid::linear::{Factorised, Symbolic};
use capsule_fluid::ordering::saddle_point_order;
use capsule_fluid::{ChannelFlow, PressureSpace};
use common::*;

#[test]
fn p1disc_ldlt_is_accurate_without_refinement_in_the_saddle_point_order() {
    let m = mesh(&seed_channel(), 81, 9);
    for (space, viscous) in [
        (PressureSpace::P1Disc, ViscousForm::Gradient),
        (PressureSpace::P1Disc, ViscousForm::Symmetric),
        (PressureSpace::Q1, ViscousForm::Gradient),
    ] {
        let f = ChannelFlow::new(&m, settings(space, viscous, Inertia::Unsteady)).unwrap();
        let a = &f.assembler;
        let n = a.dofs.len();
        let mut signs = vec![1i8; n];
        for k in 0..a.dofs.pressure_dofs {
            signs[a.dofs.pressure_dof(k)] = -1;
        }
        let pattern = a.pattern(&f.constraints, viscous == ViscousForm::Symmetric);
        for mass in [0.0, 250.0] {
            let spec = OperatorSpec {
                mass,
                viscous,
                convection: Convection::None,
            };
            let op = a.assemble_operator(&spec, &f.constraints, &pattern);
            let order = saddle_point_order(a, &f.constraints).unwrap();
            let sym = Symbolic::ldlt(&op.matrix, Some(&order)).unwrap();
            let fact = Factorised::new(op.matrix, &sym, &signs).unwrap();
            let b: Vec<f64> = (0..n).map(|k| ((k * 7919) % 1000) as f64 * 1e-3).collect();
            let (_, r) = fact.solve_unrefined(&b);
            assert!(
                r < 1e-11,
                "{space:?} {viscous:?} mass {mass}: residual {r:e}"
            );
        }
    }
}

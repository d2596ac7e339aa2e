//! The sparse `LDLᵀ` in the saddle-point order: one back-solve must already be accurate for
//! both pressure spaces (regression: with plain AMD the cell-local P1disc pressures were
//! eliminated first, got regularised pivots −δ, and one back-solve left a relative residual
//! of 3e-2 on the seed mesh).

mod common;

use capsule_case::case::{Inertia, ViscousForm};
use capsule_fluid::assembly::{Convection, OperatorSpec};
use capsule_fluid::linear::{Factorised, Symbolic};
use capsule_fluid::ordering::{saddle_point_order, saddle_point_order_with, SLOPES_AFTER};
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
            // Both factorisations of `linear::SIMPLICIAL_BELOW`: supernodal, simplicial.
            for below in [0, usize::MAX] {
                let sym = Symbolic::ldlt_simplicial_below(&op.matrix, Some(&order), below).unwrap();
                let fact = Factorised::new(op.matrix.clone(), &sym, &signs).unwrap();
                let b: Vec<f64> = (0..n).map(|k| ((k * 7919) % 1000) as f64 * 1e-3).collect();
                let (_, r) = fact.solve_unrefined(&b);
                assert!(
                    r < 1e-11,
                    "{space:?} {viscous:?} mass {mass}, simplicial below {below}: residual {r:e}"
                );
            }
        }
    }
}

/// The P1disc slopes may go early (after `SLOPES_AFTER` of their cell's velocities): the
/// factor shrinks (the separators' fronts no longer carry three pressures per straddling
/// cell) and one back-solve stays as accurate as with every pressure after all its cell's
/// velocities. Slopes after only 2 velocities are measurably worse (the rule is not vacuous).
#[test]
fn early_p1disc_slopes_shrink_the_factor_and_keep_the_accuracy() {
    let m = mesh(&seed_channel(), 81, 9);
    for viscous in [ViscousForm::Gradient, ViscousForm::Symmetric] {
        let f = ChannelFlow::new(
            &m,
            settings(PressureSpace::P1Disc, viscous, Inertia::Unsteady),
        )
        .unwrap();
        let a = &f.assembler;
        let n = a.dofs.len();
        let mut signs = vec![1i8; n];
        for k in 0..a.dofs.pressure_dofs {
            signs[a.dofs.pressure_dof(k)] = -1;
        }
        let pattern = a.pattern(&f.constraints, viscous == ViscousForm::Symmetric);
        let spec = OperatorSpec {
            mass: 250.0,
            viscous,
            convection: Convection::None,
        };
        let op = a.assemble_operator(&spec, &f.constraints, &pattern);
        let b: Vec<f64> = (0..n).map(|k| ((k * 7919) % 1000) as f64 * 1e-3).collect();
        let run = |slopes_after: usize| {
            let order = saddle_point_order_with(a, &f.constraints, slopes_after).unwrap();
            let sym = Symbolic::ldlt(&op.matrix, Some(&order)).unwrap();
            let entries = match &sym {
                Symbolic::Ldlt(s) => s.len_val(),
                Symbolic::Lu(_) => unreachable!(),
            };
            let fact = Factorised::new(op.matrix.clone(), &sym, &signs).unwrap();
            (entries, fact.solve_unrefined(&b).1)
        };
        let (old_entries, old_r) = run(usize::MAX);
        let (new_entries, new_r) = run(SLOPES_AFTER);
        let (_, bad_r) = run(2);
        eprintln!(
            "{viscous:?}: factor {old_entries} -> {new_entries} entries, residual {old_r:.2e} \
             -> {new_r:.2e} (slopes after 2: {bad_r:.2e})"
        );
        assert!(
            (new_entries as f64) < 0.7 * old_entries as f64,
            "{new_entries} vs {old_entries}"
        );
        assert!(
            new_r < 1e-11 && new_r < 3.0 * old_r,
            "{new_r:e} vs {old_r:e}"
        );
        assert!(bad_r > 1e3 * new_r, "slopes after 2 velocities: {bad_r:e}");
    }
}

/// The residual of every solve is checked once one solve of the factorisation needed
/// refinement, though otherwise only the first few and every `CHECK_EVERY`-th are: with a
/// poor elimination order (P1disc slopes after 2 velocities: one back-solve leaves ~2e-4)
/// every one of many solves still meets the tolerance.
#[test]
fn a_factorisation_that_needs_refinement_refines_every_solve() {
    use capsule_fluid::linear::{CHECKED_SOLVES, CHECK_EVERY, RESIDUAL_TOLERANCE};
    let m = mesh(&seed_channel(), 81, 9);
    let f = ChannelFlow::new(
        &m,
        settings(
            PressureSpace::P1Disc,
            ViscousForm::Gradient,
            Inertia::Unsteady,
        ),
    )
    .unwrap();
    let a = &f.assembler;
    let n = a.dofs.len();
    let mut signs = vec![1i8; n];
    for k in 0..a.dofs.pressure_dofs {
        signs[a.dofs.pressure_dof(k)] = -1;
    }
    let pattern = a.pattern(&f.constraints, false);
    let spec = OperatorSpec {
        mass: 250.0,
        viscous: ViscousForm::Gradient,
        convection: Convection::None,
    };
    let op = a.assemble_operator(&spec, &f.constraints, &pattern);
    let order = saddle_point_order_with(a, &f.constraints, 2).unwrap();
    let sym = Symbolic::ldlt(&op.matrix, Some(&order)).unwrap();
    let fact = Factorised::new(op.matrix.clone(), &sym, &signs).unwrap();
    for s in 0..CHECKED_SOLVES + CHECK_EVERY {
        let b: Vec<f64> = (0..n)
            .map(|k| ((k * 7919 + 31 * s) % 1000) as f64 * 1e-3)
            .collect();
        let x = fact.solve(&b).unwrap();
        let r = fact.relative_residual(&x, &b);
        assert!(r <= RESIDUAL_TOLERANCE, "solve {s}: residual {r:e}");
    }
}

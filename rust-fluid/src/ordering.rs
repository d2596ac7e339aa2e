//! A fill-reducing elimination order for the saddle-point systems that keeps the `LDLᵀ`
//! without pivoting stable: AMD on the velocity unknowns (with the cell cliques the pressure
//! coupling creates), and every pressure unknown placed after enough of its cells' velocity
//! unknowns that its pivot is a well-defined negative Schur complement.
//!
//! Why: eliminated first, a pressure unknown has a zero pivot (no pressure–pressure block).
//! Plain AMD on the whole matrix does that for the cell-local P1disc pressures, and the
//! regularised pivots `−δ` then wreck the accuracy (measured on 27×243: relative residual
//! 1e-4 to 3e-2).
//!
//! The rule. Let `S` be the velocity unknowns and `T` the pressure unknowns eliminated so
//! far. The leading block is `[A_SS B_TSᵀ; B_TS 0]`; with `A_SS` positive definite it is
//! nonsingular with |S| positive and |T| negative pivots exactly when `B_TS` has full row
//! rank (Sylvester: its Schur complement is `−B_TS A_SS⁻¹ B_TSᵀ`). So the order is stable when
//! every prefix keeps `B_TS` of full (and well-conditioned) row rank:
//! - a Q1 pressure, and the constant P1disc pressure `1` of a cell, follow the last free
//!   velocity unknown of every cell they touch. The constant cannot go earlier: on a patch of
//!   cells whose boundary velocities are not yet eliminated (or are wall/symmetry, no flux),
//!   `(1, ∇·v)_patch = ∮ v·n = 0` for every eliminated `v`, so the patch-wide constant is in
//!   the kernel of `B_TSᵀ` — an exactly singular prefix;
//! - the P1disc slopes `ξ`, `η` of a cell follow once [`SLOPES_AFTER`] of the cell's free
//!   velocity unknowns are eliminated. The patch-wide constant has no component on slopes,
//!   so the kernel argument does not apply; what is needed is that the eliminated unknowns
//!   of the cell already see both slopes. Measured on 27×243 (one back-solve, random right
//!   side): after 4 or more unknowns the relative residual is 1.9e-11 (as with all 18), after
//!   3 it is 4e-5, after 2 2e-4. [`SLOPES_AFTER`] = 8 keeps twice the margin.
//!
//! Why it pays: a cell straddling an AMD separator has its last velocity in the separator's
//! front, and all pressures waiting for it enter that front. With P1disc's 3 pressures per
//! cell the separator fronts more than doubled (factor 10.0M entries on 27×243 against 5.8M
//! for Q2–Q1); with only the constant waiting it is 5.7M.

use crate::assembly::{Assembler, Constraints};
use crate::sparse::pattern_from_lists;
use crate::FluidError;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::amd;

/// How many free velocity unknowns of a cell precede its P1disc slope pressures (or all of
/// them when the cell has fewer; see the module docs).
pub const SLOPES_AFTER: usize = 8;

/// The elimination order (`order[k]` = the unknown eliminated k-th) of the module docs.
pub fn saddle_point_order(a: &Assembler, c: &Constraints) -> Result<Vec<usize>, FluidError> {
    saddle_point_order_with(a, c, SLOPES_AFTER)
}

/// As [`saddle_point_order`] with the P1disc slopes (local pressures 1, 2) of a cell after
/// `slopes_after` of its free velocity unknowns; `usize::MAX` puts every pressure after all
/// its cells' velocities (the earlier rule, kept for the benchmark and the tests).
pub fn saddle_point_order_with(
    a: &Assembler,
    c: &Constraints,
    slopes_after: usize,
) -> Result<Vec<usize>, FluidError> {
    let dofs = &a.dofs;
    let nvel = 2 * dofs.velocity_nodes;
    // Free velocity unknowns, renumbered compactly.
    let mut compact = vec![usize::MAX; nvel];
    let mut free = Vec::new();
    for k in 0..nvel {
        if !c.fixed[k] {
            compact[k] = free.len();
            free.push(k);
        }
    }
    let cell_velocity = |cell: usize| {
        let nodes = dofs.cell_velocity_nodes(cell);
        let mut v = Vec::with_capacity(18);
        for d in 0..2 {
            for &n in &nodes {
                let k = dofs.velocity_dof(n, d);
                if !c.fixed[k] {
                    v.push(k);
                }
            }
        }
        v
    };
    let mut cols: Vec<Vec<usize>> = (0..free.len()).map(|k| vec![k]).collect();
    let mut cells_of = vec![Vec::new(); nvel];
    let mut remaining = vec![0usize; a.cells()];
    for cell in 0..a.cells() {
        let v = cell_velocity(cell);
        remaining[cell] = v.len();
        for &r in &v {
            cells_of[r].push(cell);
            for &s in &v {
                cols[compact[s]].push(compact[r]);
            }
        }
    }
    let g = pattern_from_lists(cols);
    let n = free.len();
    let mut perm = vec![0usize; n];
    let mut perm_inv = vec![0usize; n];
    let mut mem = MemBuffer::new(amd::order_scratch::<usize>(n, g.nnz()));
    amd::order(
        &mut perm,
        &mut perm_inv,
        g.as_faer().symbolic(),
        amd::Control::default(),
        MemStack::new(&mut mem),
    )
    .map_err(|e| FluidError::Factorisation(format!("AMD ordering: {e:?}")))?;
    // Pressure unknowns wait for all their cells.
    let mut p_waiting = vec![0usize; dofs.pressure_dofs];
    for cell in 0..a.cells() {
        let (p, np) = dofs.cell_pressure(cell);
        for &k in &p[..np] {
            p_waiting[k] += 1;
        }
    }
    let p1disc = dofs.pressure == crate::space::PressureSpace::P1Disc;
    let total = remaining.clone();
    let mut order: Vec<usize> = (0..dofs.len()).filter(|&k| c.fixed[k]).collect();
    for &k in &perm {
        let dof = free[k];
        order.push(dof);
        for &cell in &cells_of[dof] {
            remaining[cell] -= 1;
            let done = total[cell] - remaining[cell];
            if p1disc && done == slopes_after.min(total[cell]) && remaining[cell] > 0 {
                let (p, _) = dofs.cell_pressure(cell);
                for &q in &p[1..3] {
                    p_waiting[q] -= 1;
                    if !c.fixed[dofs.pressure_dof(q)] {
                        order.push(dofs.pressure_dof(q));
                    }
                }
            }
            if remaining[cell] == 0 {
                let (p, np) = dofs.cell_pressure(cell);
                for &q in &p[..np] {
                    if p_waiting[q] == 0 {
                        continue; // an early slope
                    }
                    p_waiting[q] -= 1;
                    if p_waiting[q] == 0 && !c.fixed[dofs.pressure_dof(q)] {
                        order.push(dofs.pressure_dof(q));
                    }
                }
            }
        }
    }
    if order.len() != dofs.len() {
        return Err(FluidError::Factorisation(format!(
            "saddle-point ordering covers {} of {} unknowns",
            order.len(),
            dofs.len()
        )));
    }
    Ok(order)
}

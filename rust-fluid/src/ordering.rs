//! A fill-reducing elimination order for the saddle-point systems that keeps the `LDLᵀ`
//! without pivoting stable: AMD on the velocity unknowns (with the cell cliques the pressure
//! coupling creates), and every pressure unknown placed right after the last free velocity
//! unknown of every cell it touches.
//!
//! Why: eliminated first, a pressure unknown has a zero pivot (no pressure–pressure block).
//! Plain AMD on the whole matrix does that for the cell-local P1disc pressures, and the
//! regularised pivots `−δ` then wreck the accuracy (measured on 27×243: relative residual
//! 1e-4 to 3e-2). Eliminated after its cells' velocities, its pivot is the Schur complement
//! `−B_c A_eff⁻¹ B_cᵀ`, negative definite since `B_c` has full row rank on a cell: the
//! factorisation is that of a quasi-definite matrix.

use crate::assembly::{Assembler, Constraints};
use crate::sparse::pattern_from_lists;
use crate::FluidError;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::amd;

/// The elimination order (`order[k]` = the unknown eliminated k-th).
pub fn saddle_point_order(a: &Assembler, c: &Constraints) -> Result<Vec<usize>, FluidError> {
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
    let mut order: Vec<usize> = (0..dofs.len()).filter(|&k| c.fixed[k]).collect();
    for &k in &perm {
        let dof = free[k];
        order.push(dof);
        for &cell in &cells_of[dof] {
            remaining[cell] -= 1;
            if remaining[cell] == 0 {
                let (p, np) = dofs.cell_pressure(cell);
                for &q in &p[..np] {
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

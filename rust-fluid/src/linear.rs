//! Sparse direct solvers (faer 0.24) for the constrained saddle-point systems.
//!
//! - Symmetric indefinite systems (Stokes, unsteady Stokes): sparse
//!   `LDLᵀ` (simplicial below [`SIMPLICIAL_BELOW`] factor entries, supernodal above) in the
//!   saddle-point order of [`crate::ordering`] (AMD on the velocities, each
//!   pressure after its cells' velocities) with signed dynamic regularisation (+1 expected on velocity and
//!   constrained rows, −1 on pressure rows; pivots that are tiny or of the wrong sign become
//!   `±δ`, δ = 1e-14, docs/PHYSICS.md §9). The symbolic factorisation depends only on the pattern and
//!   is shared between the operators of different time steps.
//! - Unsymmetric systems (Newton, and the semi-implicit Oseen step of `inertia = full`):
//!   sparse LU with partial pivoting (faer's COLAMD column order), symbolic part reused.
//!
//! A solve checks its relative residual `‖Ax − b‖/‖b‖`; above the tolerance it tries up to
//! three steps of iterative refinement, then returns an error instead of a bad answer. The
//! check costs a product with `A` (a third of a back-solve on the paper mesh), and the
//! backward error of a back-solve with one factor hardly depends on the right-hand side: so
//! the first [`CHECKED_SOLVES`] solves of a factorisation are checked, then every
//! [`CHECK_EVERY`]-th, and every one from the first that needed refinement on.

use crate::sparse::CscMatrix;
use crate::FluidError;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::linalg::solvers::SolveCore;
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LdltRef, SymbolicCholesky,
    SymmetricOrdering,
};
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::linalg::SupernodalThreshold;
use faer::{Conj, MatMut, Par, Side};
use std::sync::Arc;

/// Regularisation of the signed `LDLᵀ` (docs/PHYSICS.md §9).
pub const LDLT_DELTA: f64 = 1e-14;

/// Default bound on the relative residual of a solve.
pub const RESIDUAL_TOLERANCE: f64 = 1e-9;

/// Factors with fewer entries than this (as the supernodal factorisation would store them)
/// are factorised simplicially: its back-solve is faster there, its numeric factorisation
/// slower. Measured on the paper's 243×27 Q2–P1disc operator (5.7 M entries): back-solve
/// 15–20 ms simplicial against 24–27 ms supernodal, numeric 0.50–0.58 s against 0.20–0.23 s;
/// on 486×54 (31.5 M) the simplicial numeric factorisation is several times slower and a short
/// run 40 % slower (docs/BENCHMARKS.md, "2026-12-18: simplicial LDLᵀ").
pub const SIMPLICIAL_BELOW: usize = 12_000_000;

/// Solves of a factorisation whose residual is always checked.
pub const CHECKED_SOLVES: usize = 3;

/// After those, the residual of every this-many-th solve is checked.
pub const CHECK_EVERY: usize = 64;

/// The symbolic part of a factorisation, shareable between operators with one pattern.
#[derive(Clone, Debug)]
pub enum Symbolic {
    Ldlt(Arc<SymbolicCholesky<usize>>),
    Lu(SymbolicLu<usize>),
}

impl Symbolic {
    /// Symbolic `LDLᵀ` of a symmetric pattern, with the elimination order `order`
    /// (`order[k]` eliminated k-th; see [`crate::ordering`]) or plain AMD when `None`.
    pub fn ldlt(matrix: &CscMatrix, order: Option<&[usize]>) -> Result<Self, FluidError> {
        Self::ldlt_simplicial_below(matrix, order, SIMPLICIAL_BELOW)
    }

    /// [`Symbolic::ldlt`] with the simplicial/supernodal switch at `simplicial_below`
    /// entries (`0`: always supernodal, `usize::MAX`: always simplicial).
    pub fn ldlt_simplicial_below(
        matrix: &CscMatrix,
        order: Option<&[usize]>,
        simplicial_below: usize,
    ) -> Result<Self, FluidError> {
        let inverse = order.map(|o| {
            let mut inv = vec![0usize; o.len()];
            for (k, &d) in o.iter().enumerate() {
                inv[d] = k;
            }
            inv
        });
        let ordering = match (order, &inverse) {
            (Some(o), Some(inv)) => {
                SymmetricOrdering::Custom(PermRef::new_checked(o, inv, matrix.n))
            }
            _ => SymmetricOrdering::Amd,
        };
        let symbolic = |threshold| {
            factorize_symbolic_cholesky(
                matrix.as_faer().symbolic(),
                Side::Lower,
                ordering,
                CholeskySymbolicParams {
                    supernodal_flop_ratio_threshold: threshold,
                    ..Default::default()
                },
            )
            .map_err(|e| FluidError::Factorisation(format!("symbolic LDLᵀ: {e:?}")))
        };
        let mut sym = symbolic(SupernodalThreshold::AUTO)?;
        if sym.len_val() < simplicial_below {
            sym = symbolic(SupernodalThreshold::FORCE_SIMPLICIAL)?;
        }
        Ok(Symbolic::Ldlt(Arc::new(sym)))
    }

    /// Symbolic LU (COLAMD inside faer) of an unsymmetric matrix.
    pub fn lu(matrix: &CscMatrix) -> Result<Self, FluidError> {
        let sym = SymbolicLu::try_new(matrix.as_faer().symbolic())
            .map_err(|e| FluidError::Factorisation(format!("symbolic LU: {e:?}")))?;
        Ok(Symbolic::Lu(sym))
    }
}

enum Numeric {
    Ldlt {
        symbolic: Arc<SymbolicCholesky<usize>>,
        values: Vec<f64>,
    },
    Lu(Box<Lu<usize, f64>>),
}

/// A factorised matrix that solves `A x = b`.
pub struct Factorised {
    pub matrix: CscMatrix,
    numeric: Numeric,
    pub residual_tolerance: f64,
    /// Pivots the dynamic regularisation changed (LDLᵀ only).
    pub regularised_pivots: usize,
    /// Solves so far, and whether one of them needed refinement (then all are checked).
    solves: std::sync::atomic::AtomicUsize,
    check_all: std::sync::atomic::AtomicBool,
}

impl std::fmt::Debug for Factorised {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Factorised")
            .field("n", &self.matrix.n)
            .field("nnz", &self.matrix.nnz())
            .finish()
    }
}

impl Factorised {
    /// Numeric factorisation with a symbolic part from [`Symbolic`]. `signs` (for `LDLᵀ`):
    /// the expected sign of each pivot, +1 velocity / −1 pressure.
    pub fn new(matrix: CscMatrix, symbolic: &Symbolic, signs: &[i8]) -> Result<Self, FluidError> {
        let par = Par::Seq;
        let (numeric, regularised_pivots) = match symbolic {
            Symbolic::Ldlt(sym) => {
                let mut values = vec![0.0; sym.len_val()];
                let mut mem = MemBuffer::new(
                    sym.factorize_numeric_ldlt_scratch::<f64>(par, Default::default()),
                );
                let reg = LdltRegularization {
                    dynamic_regularization_signs: Some(signs),
                    dynamic_regularization_delta: LDLT_DELTA,
                    dynamic_regularization_epsilon: LDLT_DELTA,
                };
                sym.factorize_numeric_ldlt(
                    &mut values,
                    matrix.as_faer(),
                    Side::Lower,
                    reg,
                    par,
                    MemStack::new(&mut mem),
                    Default::default(),
                )
                .map_err(|e| FluidError::Factorisation(format!("numeric LDLᵀ: {e:?}")))?;
                (
                    Numeric::Ldlt {
                        symbolic: sym.clone(),
                        values,
                    },
                    0,
                )
            }
            Symbolic::Lu(sym) => {
                let lu = Lu::try_new_with_symbolic(sym.clone(), matrix.as_faer())
                    .map_err(|e| FluidError::Factorisation(format!("numeric LU: {e:?}")))?;
                (Numeric::Lu(Box::new(lu)), 0)
            }
        };
        Ok(Factorised {
            matrix,
            numeric,
            residual_tolerance: RESIDUAL_TOLERANCE,
            regularised_pivots,
            solves: Default::default(),
            check_all: Default::default(),
        })
    }

    fn back_solve(&self, x: &mut [f64]) {
        let n = self.matrix.n;
        let rhs = MatMut::from_column_major_slice_mut(x, n, 1);
        match &self.numeric {
            Numeric::Ldlt { symbolic, values } => {
                let par = Par::Seq;
                let mut mem = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(1, par));
                LdltRef::new(symbolic, values).solve_in_place_with_conj(
                    Conj::No,
                    rhs,
                    par,
                    MemStack::new(&mut mem),
                );
            }
            Numeric::Lu(lu) => lu.solve_in_place_with_conj(Conj::No, rhs),
        }
    }

    /// Relative residual `‖A x − b‖₂/‖b‖₂` (absolute when `b = 0`).
    pub fn relative_residual(&self, x: &[f64], b: &[f64]) -> f64 {
        let mut r = vec![0.0; b.len()];
        self.matrix.matvec(x, &mut r);
        let rn: f64 = r
            .iter()
            .zip(b)
            .map(|(ri, bi)| (ri - bi).powi(2))
            .sum::<f64>()
            .sqrt();
        let bn: f64 = b.iter().map(|v| v * v).sum::<f64>().sqrt();
        if bn > 0.0 {
            rn / bn
        } else {
            rn
        }
    }

    /// One back-solve without refinement and its relative residual (diagnostics).
    pub fn solve_unrefined(&self, b: &[f64]) -> (Vec<f64>, f64) {
        let mut x = b.to_vec();
        self.back_solve(&mut x);
        let r = self.relative_residual(&x, b);
        (x, r)
    }

    /// Solve `A x = b`, with the residual check and refinement of the module docs.
    pub fn solve(&self, b: &[f64]) -> Result<Vec<f64>, FluidError> {
        use std::sync::atomic::Ordering::Relaxed;
        let mut x = b.to_vec();
        self.back_solve(&mut x);
        let k = self.solves.fetch_add(1, Relaxed);
        let check = k < CHECKED_SOLVES || k % CHECK_EVERY == 0 || self.check_all.load(Relaxed);
        if !check {
            return Ok(x);
        }
        let mut res = self.relative_residual(&x, b);
        if res > self.residual_tolerance {
            self.check_all.store(true, Relaxed);
        }
        let mut steps = 0;
        while res > self.residual_tolerance && res.is_finite() && steps < 3 {
            let mut r = vec![0.0; b.len()];
            self.matrix.matvec(&x, &mut r);
            r.iter_mut().zip(b).for_each(|(ri, bi)| *ri = bi - *ri);
            self.back_solve(&mut r);
            x.iter_mut().zip(&r).for_each(|(xi, di)| *xi += di);
            res = self.relative_residual(&x, b);
            steps += 1;
        }
        if res <= self.residual_tolerance {
            Ok(x)
        } else {
            Err(FluidError::Residual {
                residual: res,
                tolerance: self.residual_tolerance,
            })
        }
    }
}

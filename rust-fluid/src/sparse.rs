//! A compressed sparse column matrix with a fixed pattern built from the cell connectivity,
//! filled by element assembly and handed to faer without copying.
//!
//! Dirichlet DOFs (Eqs. 12–14) are eliminated symmetrically: their rows and columns hold only
//! the diagonal, so the pattern of a constrained system never couples a constrained DOF.

use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};

/// A square CSC matrix.
#[derive(Clone, Debug)]
pub struct CscMatrix {
    pub n: usize,
    pub col_ptr: Vec<usize>,
    pub row_idx: Vec<usize>,
    pub values: Vec<f64>,
}

impl CscMatrix {
    /// The matrix with the given column lists (each sorted, without duplicates), all zero.
    pub fn from_columns(columns: Vec<Vec<usize>>) -> Self {
        let n = columns.len();
        let mut col_ptr = Vec::with_capacity(n + 1);
        col_ptr.push(0);
        let nnz: usize = columns.iter().map(Vec::len).sum();
        let mut row_idx = Vec::with_capacity(nnz);
        for c in columns {
            row_idx.extend_from_slice(&c);
            col_ptr.push(row_idx.len());
        }
        CscMatrix {
            n,
            col_ptr,
            row_idx,
            values: vec![0.0; nnz],
        }
    }

    /// Same pattern, values zeroed.
    pub fn zeroed_like(&self) -> Self {
        CscMatrix {
            n: self.n,
            col_ptr: self.col_ptr.clone(),
            row_idx: self.row_idx.clone(),
            values: vec![0.0; self.values.len()],
        }
    }

    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// Position of entry `(row, col)` in `values`; panics if it is not in the pattern (an
    /// assembly bug, not a user error).
    #[inline]
    pub fn position(&self, row: usize, col: usize) -> usize {
        let (s, e) = (self.col_ptr[col], self.col_ptr[col + 1]);
        match self.row_idx[s..e].binary_search(&row) {
            Ok(k) => s + k,
            Err(_) => panic!("entry ({row}, {col}) is not in the sparsity pattern"),
        }
    }

    #[inline]
    pub fn add(&mut self, row: usize, col: usize, v: f64) {
        let k = self.position(row, col);
        self.values[k] += v;
    }

    /// `y = A x`.
    pub fn matvec(&self, x: &[f64], y: &mut [f64]) {
        y.iter_mut().for_each(|v| *v = 0.0);
        for c in 0..self.n {
            let xc = x[c];
            if xc == 0.0 {
                continue;
            }
            for k in self.col_ptr[c]..self.col_ptr[c + 1] {
                y[self.row_idx[k]] += self.values[k] * xc;
            }
        }
    }

    /// A faer view (no copy).
    pub fn as_faer(&self) -> SparseColMatRef<'_, usize, f64> {
        let symbolic = SymbolicSparseColMatRef::new_checked(
            self.n,
            self.n,
            &self.col_ptr,
            None,
            &self.row_idx,
        );
        SparseColMatRef::new(symbolic, &self.values)
    }
}

/// Build a pattern from per-column row lists (unsorted, with duplicates).
pub fn pattern_from_lists(mut columns: Vec<Vec<usize>>) -> CscMatrix {
    for c in columns.iter_mut() {
        c.sort_unstable();
        c.dedup();
    }
    CscMatrix::from_columns(columns)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matvec_and_add_follow_the_pattern() {
        let mut a = pattern_from_lists(vec![vec![1, 0, 0], vec![1], vec![2, 0]]);
        a.add(0, 0, 2.0);
        a.add(1, 0, 3.0);
        a.add(1, 1, 4.0);
        a.add(0, 2, 5.0);
        a.add(2, 2, 6.0);
        a.add(2, 2, 1.0);
        let mut y = vec![0.0; 3];
        a.matvec(&[1.0, 10.0, 100.0], &mut y);
        assert_eq!(y, vec![502.0, 43.0, 700.0]);
        assert_eq!(a.nnz(), 5);
    }
}

//! A forward-mode jet of a function of (x, y) up to its third derivatives, and the polar
//! coordinates as jets: what `ψ_J`'s bulk load `μ curl Δψ_J` needs (the kink field,
//! `super`).

/// The index pairs of the distinct second derivatives, and the triples of the distinct third
/// ones: the products compute these and copy the rest.
const PAIRS: [(usize, usize); 3] = [(0, 0), (0, 1), (1, 1)];
const TRIPLES: [(usize, usize, usize); 4] = [(0, 0, 0), (0, 0, 1), (0, 1, 1), (1, 1, 1)];

/// A function of (x, y) with its derivatives up to the third (forward-mode jet).
#[derive(Clone, Copy, Debug)]
pub struct Jet {
    pub v: f64,
    pub d: [f64; 2],
    pub h: [[f64; 2]; 2],
    pub t: [[[f64; 2]; 2]; 2],
}

impl Jet {
    pub fn constant(v: f64) -> Self {
        Jet {
            v,
            d: [0.0; 2],
            h: [[0.0; 2]; 2],
            t: [[[0.0; 2]; 2]; 2],
        }
    }

    /// `f ∘ self` from `f, f', f'', f'''` at `self.v`.
    pub fn compose(&self, f: [f64; 4]) -> Self {
        let a = self;
        let mut out = Jet::constant(f[0]);
        for i in 0..2 {
            out.d[i] = f[1] * a.d[i];
        }
        for (i, j) in PAIRS {
            out.h[i][j] = f[1] * a.h[i][j] + f[2] * a.d[i] * a.d[j];
        }
        for (i, j, k) in TRIPLES {
            out.t[i][j][k] = f[1] * a.t[i][j][k]
                + f[2] * (a.h[i][j] * a.d[k] + a.h[i][k] * a.d[j] + a.h[j][k] * a.d[i])
                + f[3] * a.d[i] * a.d[j] * a.d[k];
        }
        out.symmetrised()
    }

    pub fn mul(&self, b: &Jet) -> Self {
        let a = self;
        let mut out = Jet::constant(a.v * b.v);
        for i in 0..2 {
            out.d[i] = a.d[i] * b.v + a.v * b.d[i];
        }
        for (i, j) in PAIRS {
            out.h[i][j] = a.h[i][j] * b.v + a.d[i] * b.d[j] + a.d[j] * b.d[i] + a.v * b.h[i][j];
        }
        for (i, j, k) in TRIPLES {
            out.t[i][j][k] = a.t[i][j][k] * b.v
                + a.h[i][j] * b.d[k]
                + a.h[i][k] * b.d[j]
                + a.h[j][k] * b.d[i]
                + a.d[i] * b.h[j][k]
                + a.d[j] * b.h[i][k]
                + a.d[k] * b.h[i][j]
                + a.v * b.t[i][j][k];
        }
        out.symmetrised()
    }

    /// The derivatives at the index pairs and triples outside [`PAIRS`] and [`TRIPLES`]
    /// copied from their permutations inside (the derivatives are symmetric).
    fn symmetrised(mut self) -> Self {
        self.h[1][0] = self.h[0][1];
        self.t[0][1][0] = self.t[0][0][1];
        self.t[1][0][0] = self.t[0][0][1];
        self.t[1][0][1] = self.t[0][1][1];
        self.t[1][1][0] = self.t[0][1][1];
        self
    }

    /// `self + s·b`.
    pub fn add_scaled(&self, s: f64, b: &Jet) -> Self {
        let mut out = *self;
        out.v += s * b.v;
        for i in 0..2 {
            out.d[i] += s * b.d[i];
            for j in 0..2 {
                out.h[i][j] += s * b.h[i][j];
                for k in 0..2 {
                    out.t[i][j][k] += s * b.t[i][j][k];
                }
            }
        }
        out
    }
}

impl Jet {
    /// The identity jet of the variable `axis` (0: x, 1: y) at the value `v`.
    pub fn variable(v: f64, axis: usize) -> Self {
        let mut out = Jet::constant(v);
        out.d[axis] = 1.0;
        out
    }

    /// `s·self`.
    pub fn scale(&self, s: f64) -> Self {
        Jet::constant(0.0).add_scaled(s, self)
    }

    /// `1/self`.
    pub fn recip(&self) -> Self {
        let v = self.v;
        self.compose([1.0 / v, -1.0 / (v * v), 2.0 / v.powi(3), -6.0 / v.powi(4)])
    }

    /// `√self`.
    pub fn sqrt(&self) -> Self {
        let r = self.v.sqrt();
        self.compose([
            r,
            0.5 / r,
            -0.25 / (r * self.v),
            0.375 / (r * self.v * self.v),
        ])
    }

    /// `G(a, b)` as a jet of (x, y), where `self` is the jet of `G` in its own two variables
    /// `(a, b)` at `(a.v, b.v)`: the chain rule to the third derivatives.
    pub fn chain(&self, a: &Jet, b: &Jet) -> Self {
        let g = self;
        let inner = [a, b];
        let mut out = Jet::constant(g.v);
        for i in 0..2 {
            for p in 0..2 {
                out.d[i] += g.d[p] * inner[p].d[i];
            }
        }
        for (i, j) in PAIRS {
            let mut s = 0.0;
            for p in 0..2 {
                s += g.d[p] * inner[p].h[i][j];
                for q in 0..2 {
                    s += g.h[p][q] * inner[p].d[i] * inner[q].d[j];
                }
            }
            out.h[i][j] = s;
        }
        for (i, j, k) in TRIPLES {
            let mut s = 0.0;
            for p in 0..2 {
                let ap = inner[p];
                s += g.d[p] * ap.t[i][j][k];
                for q in 0..2 {
                    let aq = inner[q];
                    s += g.h[p][q]
                        * (ap.h[i][j] * aq.d[k] + ap.h[i][k] * aq.d[j] + ap.d[i] * aq.h[j][k]);
                    for r in 0..2 {
                        s += g.t[p][q][r] * ap.d[i] * aq.d[j] * inner[r].d[k];
                    }
                }
            }
            out.t[i][j][k] = s;
        }
        out.symmetrised()
    }
}

/// `r` and `θ` about `(xc, 0)` as jets of `(x, y)`.
pub(super) fn polar(x: f64, y: f64, xc: f64) -> (Jet, Jet) {
    let (a, b) = (x - xc, y);
    let q = a * a + b * b;
    let r = q.sqrt();
    let mut rj = Jet::constant(r);
    rj.d = [a / r, b / r];
    let r3 = r * q;
    rj.h = [[b * b / r3, -a * b / r3], [-a * b / r3, a * a / r3]];
    // ∂³r: from ∂_k of h_ij = (δ_ij − r̂_i r̂_j)/r.
    let n = [a / r, b / r];
    for i in 0..2 {
        for j in 0..2 {
            for k in 0..2 {
                let dij = if i == j { 1.0 } else { 0.0 };
                let dik = if i == k { 1.0 } else { 0.0 };
                let djk = if j == k { 1.0 } else { 0.0 };
                rj.t[i][j][k] =
                    (3.0 * n[i] * n[j] * n[k] - dij * n[k] - dik * n[j] - djk * n[i]) / q;
            }
        }
    }
    let q2 = q * q;
    let q3 = q2 * q;
    let mut th = Jet::constant(b.atan2(a));
    th.d = [-b / q, a / q];
    th.h = [
        [2.0 * a * b / q2, (b * b - a * a) / q2],
        [(b * b - a * a) / q2, -2.0 * a * b / q2],
    ];
    let txxx = 2.0 * b * (b * b - 3.0 * a * a) / q3;
    let txxy = 2.0 * a * (a * a - 3.0 * b * b) / q3;
    let txyy = -txxx;
    let tyyy = -txxy;
    th.t = [[[txxx, txxy], [txxy, txyy]], [[txxy, txyy], [txyy, tyyy]]];
    (rj, th)
}

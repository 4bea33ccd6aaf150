//! Dense kernels for the small QPs of a control tick (n ≈ 35): an in-place Cholesky with its
//! triangular solves, and the one rank-revealing routine of the QP core, Householder QR with
//! column pivoting. All of them work in buffers sized once, so a solve allocates nothing.

use nalgebra::DMatrix;

/// `H = L Lᵀ` of a symmetric positive definite `H`, in place.
#[derive(Debug, Clone, Default)]
pub(super) struct Cholesky {
    /// `L` in the lower triangle (the upper triangle is left as it was).
    l: DMatrix<f64>,
    /// `H` was diagonal: `L` is its diagonal and the solves cost O(n).
    diagonal: bool,
}

impl Cholesky {
    /// Factors `h` (n × n, symmetric; only its lower triangle is read); `diagonal` promises that
    /// it is diagonal. Returns false when `h` is not positive definite to working precision: a
    /// pivot below `singular_ratio` times the largest diagonal entry.
    pub(super) fn factor(&mut self, h: &DMatrix<f64>, diagonal: bool, singular_ratio: f64) -> bool {
        let n = h.nrows();
        if self.l.shape() != (n, n) {
            self.l = DMatrix::zeros(n, n);
        }
        self.diagonal = diagonal;
        let scale = (0..n).map(|i| h[(i, i)]).fold(0.0, f64::max);
        let floor = singular_ratio * scale;
        if diagonal {
            for i in 0..n {
                let d = h[(i, i)];
                if !(d > floor) {
                    return false;
                }
                self.l[(i, i)] = d.sqrt();
            }
            return true;
        }
        self.l.copy_from(h);
        let l = self.l.as_mut_slice();
        // Column-major, left-looking: column j from the columns before it, two columns at a
        // time (each column k before them read once for both); every entry still takes its
        // updates in the order of k.
        let mut j = 0;
        while j < n {
            let (done, rest) = l.split_at_mut(j * n);
            let two = j + 1 < n;
            let (cj, next) = rest.split_at_mut(n);
            let cj1 = if two { &mut next[..n] } else { &mut [][..] };
            for column in done.chunks_exact(n) {
                let a = column[j];
                let b = if two { column[j + 1] } else { 0.0 };
                if a != 0.0 {
                    cj[j] -= column[j] * a;
                }
                let below = &column[j + 1..];
                match (a != 0.0, b != 0.0) {
                    (true, true) => {
                        for ((x, y), &lik) in
                            cj[j + 1..].iter_mut().zip(&mut cj1[j + 1..]).zip(below)
                        {
                            *x -= lik * a;
                            *y -= lik * b;
                        }
                    }
                    (true, false) => axpy_minus(&mut cj[j + 1..], below, a),
                    (false, true) => axpy_minus(&mut cj1[j + 1..], below, b),
                    (false, false) => {}
                }
            }
            if !finish_column(cj, j, floor) {
                return false;
            }
            if two {
                let ljk = cj[j + 1];
                if ljk != 0.0 {
                    axpy_minus(&mut cj1[j + 1..], &cj[j + 1..], ljk);
                }
                if !finish_column(cj1, j + 1, floor) {
                    return false;
                }
            }
            j += 2;
        }
        true
    }

    /// `b ← L⁻¹ b`.
    pub(super) fn solve_lower(&self, b: &mut [f64]) {
        let n = b.len();
        let l = self.l.as_slice();
        if self.diagonal {
            for i in 0..n {
                b[i] /= l[i + i * n];
            }
            return;
        }
        for j in 0..n {
            let bj = b[j] / l[j + j * n];
            b[j] = bj;
            if bj != 0.0 {
                for i in j + 1..n {
                    b[i] -= l[i + j * n] * bj;
                }
            }
        }
    }

    /// `b ← L⁻ᵀ b`.
    pub(super) fn solve_upper(&self, b: &mut [f64]) {
        let n = b.len();
        let l = self.l.as_slice();
        if self.diagonal {
            for i in 0..n {
                b[i] /= l[i + i * n];
            }
            return;
        }
        for j in (0..n).rev() {
            let mut s = b[j];
            for i in j + 1..n {
                s -= l[i + j * n] * b[i];
            }
            b[j] = s / l[j + j * n];
        }
    }
}

/// `y ← y − x·a`, entry by entry.
fn axpy_minus(y: &mut [f64], x: &[f64], a: f64) {
    for (y, &x) in y.iter_mut().zip(x) {
        *y -= x * a;
    }
}

/// Divides column `column`'s entries from row `j` by the square root of its pivot; false when
/// the pivot is not above `floor`.
fn finish_column(column: &mut [f64], j: usize, floor: f64) -> bool {
    let d = column[j];
    if !(d > floor) {
        return false;
    }
    let s = d.sqrt();
    for v in &mut column[j..] {
        *v /= s;
    }
    true
}

/// Householder QR with column pivoting of the rows `start..n` of an n × m matrix: `A P = Q R`,
/// stopping at the first column whose residual norm is at most `tolerance` (with unit columns,
/// the distance of that column from the span of the ones taken before it).
///
/// The one rank-revealing routine of the QP core: it finds the independent equality rows of a
/// level (and so drops the redundant ones, e.g. a task repeated at two levels), gives the
/// orthonormal basis of their span that Clarabel and the null-space method take, and
/// factors the bounds an active set holds.
#[derive(Debug, Clone, Default)]
pub(super) struct PivotedQr {
    /// The input columns, overwritten by R (on and above the diagonal, rows `start..`) and the
    /// Householder vectors (below it).
    pub(super) a: DMatrix<f64>,
    tau: Vec<f64>,
    /// `perm[k]`: the input column in position k.
    pub(super) perm: Vec<usize>,
    norms: Vec<f64>,
    /// Columns taken (the numerical rank).
    pub(super) rank: usize,
    /// First row the reflectors act on.
    start: usize,
    /// `a_row,j + vᵀ a_j` of the columns a reflector is applied to.
    dots: Vec<f64>,
}

/// `a_row,j + Σ_i v_i a_i,j` (i from `row + 1`) of each `n`-long column of `columns`, into
/// `dots`: four columns at a time, so that four sums are in flight instead of one, each still
/// added in row order.
fn reflector_dots(v: &[f64], row: usize, n: usize, columns: &[f64], dots: &mut Vec<f64>) {
    dots.clear();
    let mut fours = columns.chunks_exact(4 * n);
    for four in fours.by_ref() {
        let (c0, rest) = four.split_at(n);
        let (c1, rest) = rest.split_at(n);
        let (c2, c3) = rest.split_at(n);
        let (mut d0, mut d1, mut d2, mut d3) = (c0[row], c1[row], c2[row], c3[row]);
        let below = row + 1..n;
        for ((((&vi, &a0), &a1), &a2), &a3) in v
            .iter()
            .zip(&c0[below.clone()])
            .zip(&c1[below.clone()])
            .zip(&c2[below.clone()])
            .zip(&c3[below])
        {
            d0 += vi * a0;
            d1 += vi * a1;
            d2 += vi * a2;
            d3 += vi * a3;
        }
        dots.extend([d0, d1, d2, d3]);
    }
    for column in fours.remainder().chunks_exact(n) {
        let mut d = column[row];
        for (&vi, &a) in v.iter().zip(&column[row + 1..]) {
            d += vi * a;
        }
        dots.push(d);
    }
}

impl PivotedQr {
    /// Makes room for `m` columns of length `n`; the columns to factor are then written into
    /// `self.a` (columns 0..m).
    pub(super) fn reserve(&mut self, n: usize, m: usize) {
        if self.a.nrows() != n || self.a.ncols() < m {
            self.a = DMatrix::zeros(n, m.max(self.a.ncols()));
        }
        let m = self.a.ncols();
        self.tau.resize(m, 0.0);
        self.perm.resize(m, 0);
        self.norms.resize(m, 0.0);
        self.dots.reserve(m.saturating_sub(self.dots.len()));
    }

    /// Factors columns `0..m` of `self.a` on rows `start..n`.
    pub(super) fn factor(&mut self, start: usize, m: usize, tolerance: f64) {
        let n = self.a.nrows();
        self.start = start;
        self.rank = 0;
        for j in 0..m {
            self.perm[j] = j;
            self.norms[j] = self.a.view((start, j), (n - start, 1)).norm();
        }
        let steps = m.min(n - start);
        for k in 0..steps {
            let row = start + k;
            // Pivot: the remaining column with the largest residual. Norms are recomputed rather
            // than downdated, which would lose accuracy exactly where the rank is decided.
            let (best, norm) = (k..m)
                .map(|j| (j, self.norms[j]))
                .fold((k, f64::NEG_INFINITY), |b, c| if c.1 > b.1 { c } else { b });
            if norm <= tolerance {
                break;
            }
            if best != k {
                self.a.swap_columns(k, best);
                self.perm.swap(k, best);
                self.norms.swap(k, best);
            }
            // The reflector I − τ v vᵀ that maps a[row.., k] onto −sign(a_row) ‖·‖ e_row.
            let alpha = self.a[(row, k)];
            let beta = if alpha >= 0.0 { -norm } else { norm };
            let tau = (beta - alpha) / beta;
            let scale = 1.0 / (alpha - beta);
            for i in row + 1..n {
                self.a[(i, k)] *= scale;
            }
            self.a[(row, k)] = beta;
            self.tau[k] = tau;
            let (left, right) = self.a.as_mut_slice().split_at_mut((k + 1) * n);
            let v = &left[k * n + row + 1..(k + 1) * n];
            let after = &mut right[..(m - k - 1) * n];
            reflector_dots(v, row, n, after, &mut self.dots);
            for (column, &dot) in after.chunks_exact_mut(n).zip(&self.dots) {
                let f = tau * dot;
                column[row] -= f;
                for (a, &vi) in column[row + 1..].iter_mut().zip(v) {
                    *a -= f * vi;
                }
            }
            for j in k + 1..m {
                self.norms[j] = self.a.view((row + 1, j), (n - row - 1, 1)).norm();
            }
            self.rank = k + 1;
        }
    }

    /// `v ← Qᵀ v` (the reflectors in order).
    pub(super) fn apply_qt(&self, v: &mut [f64]) {
        let n = self.a.nrows();
        for k in 0..self.rank {
            self.reflect(k, v, n);
        }
    }

    /// `v ← Q v` (the reflectors in reverse order).
    pub(super) fn apply_q(&self, v: &mut [f64]) {
        let n = self.a.nrows();
        for k in (0..self.rank).rev() {
            self.reflect(k, v, n);
        }
    }

    fn reflect(&self, k: usize, v: &mut [f64], n: usize) {
        let row = self.start + k;
        let col = &self.a.as_slice()[k * n..(k + 1) * n];
        let mut dot = v[row];
        for i in row + 1..n {
            dot += col[i] * v[i];
        }
        let f = self.tau[k] * dot;
        v[row] -= f;
        for i in row + 1..n {
            v[i] -= f * col[i];
        }
    }

    /// `R[i][j]` for `i ≤ j < rank` (rows counted from `start`).
    pub(super) fn r(&self, i: usize, j: usize) -> f64 {
        self.a[(self.start + i, j)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn random(rng: &mut impl Rng, r: usize, c: usize) -> DMatrix<f64> {
        DMatrix::from_fn(r, c, |_, _| rng.gen_range(-1.0..1.0))
    }

    #[test]
    fn cholesky_solves_match_a_direct_solve() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let m = random(&mut rng, 9, 9);
        let h = m.tr_mul(&m) + DMatrix::identity(9, 9) * 0.1;
        let mut c = Cholesky::default();
        assert!(c.factor(&h, false, 1e-14));
        let b: Vec<f64> = (0..9).map(|i| i as f64 - 3.0).collect();
        let mut x = b.clone();
        c.solve_lower(&mut x);
        c.solve_upper(&mut x);
        let expected = h
            .clone()
            .lu()
            .solve(&nalgebra::DVector::from_vec(b))
            .unwrap();
        for i in 0..9 {
            assert!((x[i] - expected[i]).abs() < 1e-11, "{i}");
        }
        assert!(!c.factor(&(-h), false, 1e-14), "not positive definite");
    }

    #[test]
    fn cholesky_is_the_plain_left_looking_one_bit_for_bit() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        for n in [1, 2, 3, 8, 35] {
            let m = random(&mut rng, n, n);
            let mut h = m.tr_mul(&m) + DMatrix::identity(n, n) * n as f64;
            // Zeros below the diagonal, where the updates are skipped.
            if n > 2 {
                h[(n - 1, 0)] = 0.0;
                h[(0, n - 1)] = 0.0;
            }
            let mut plain = h.clone();
            let l = plain.as_mut_slice();
            for j in 0..n {
                for k in 0..j {
                    let ljk = l[j + k * n];
                    if ljk != 0.0 {
                        for i in j..n {
                            l[i + j * n] -= l[i + k * n] * ljk;
                        }
                    }
                }
                let s = l[j + j * n].sqrt();
                for i in j..n {
                    l[i + j * n] /= s;
                }
            }
            let mut c = Cholesky::default();
            assert!(c.factor(&h, false, 1e-14));
            for col in 0..n {
                for row in col..n {
                    assert_eq!(
                        c.l[(row, col)].to_bits(),
                        plain[(row, col)].to_bits(),
                        "n {n}: ({row}, {col})"
                    );
                }
            }
        }
    }

    #[test]
    fn reflector_dots_are_the_plain_sums_bit_for_bit() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for (n, row, count) in [(1, 0, 1), (5, 2, 3), (35, 0, 14), (35, 9, 9), (36, 35, 5)] {
            // Magnitudes far apart, where the order of adding shows.
            let mut draw = || rng.gen_range(-1.0..1.0) * 10f64.powi(rng.gen_range(-8..8));
            let columns: Vec<f64> = (0..n * count).map(|_| draw()).collect();
            let v: Vec<f64> = (row + 1..n).map(|_| draw()).collect();
            let mut dots = Vec::new();
            reflector_dots(&v, row, n, &columns, &mut dots);
            assert_eq!(dots.len(), count);
            for (j, column) in columns.chunks_exact(n).enumerate() {
                let mut plain = column[row];
                for i in row + 1..n {
                    plain += v[i - row - 1] * column[i];
                }
                assert_eq!(
                    dots[j].to_bits(),
                    plain.to_bits(),
                    "n {n}, row {row}, column {j}"
                );
            }
        }
    }

    #[test]
    fn pivoted_qr_finds_the_rank_and_reconstructs_the_columns() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        let n = 8;
        let base = random(&mut rng, n, 3);
        // Five columns: three independent ones, a combination of them, and a copy.
        let mut cols = DMatrix::zeros(n, 5);
        cols.columns_mut(0, 3).copy_from(&base);
        cols.set_column(3, &(base.column(0) * 2.0 - base.column(2)));
        cols.set_column(4, &base.column(1));
        let mut qr = PivotedQr::default();
        qr.reserve(n, 5);
        qr.a.columns_mut(0, 5).copy_from(&cols);
        qr.factor(0, 5, 1e-9);
        assert_eq!(qr.rank, 3);
        // Q R reproduces the pivoted independent columns.
        for k in 0..qr.rank {
            let mut v = vec![0.0; n];
            for i in 0..=k {
                v[i] = qr.r(i, k);
            }
            qr.apply_q(&mut v);
            for i in 0..n {
                assert!((v[i] - cols[(i, qr.perm[k])]).abs() < 1e-12);
            }
        }
        // Qᵀ then Q is the identity.
        let mut v: Vec<f64> = (0..n).map(|i| (i * i) as f64).collect();
        let original = v.clone();
        qr.apply_qt(&mut v);
        qr.apply_q(&mut v);
        for i in 0..n {
            assert!((v[i] - original[i]).abs() < 1e-12);
        }
    }
}

//! Dense Cholesky routines on row-major `n x n` slices (lower factor `L`, `L L^T = K`).
//!
//! Small and allocation-light on purpose: the GP's matrices are at most a few hundred rows, and
//! the row-major lower layout makes every inner loop a contiguous dot product.

/// In-place Cholesky of the lower triangle of `a` (row-major `n x n`); the strict upper triangle
/// is zeroed. Returns `false` (leaving `a` partly overwritten) if `a` is not positive definite.
pub fn cholesky_in_place(a: &mut [f64], n: usize) -> bool {
    assert_eq!(a.len(), n * n);
    #[cfg(target_arch = "x86_64")]
    {
        if simd::available() {
            // SAFETY: `simd::available()` checked that the CPU supports AVX2 and FMA.
            return unsafe { simd::cholesky_avx2(a, n) };
        }
    }
    // SAFETY: `a` holds `n * n` values (asserted above).
    unsafe { cholesky_body::<Portable>(a.as_mut_ptr(), n) }
}

/// The dot products the factorisations are built of: one, or a block of `R x C` sharing their
/// loads (each row of the one side is read once for all `C` rows of the other, so the block
/// needs `R + C` loads for `R C` multiply-adds, and its `R C` sums are independent chains).
///
/// # Safety
/// Implementations may use CPU features: call them only where those are available, with
/// pointers valid for `len` reads.
trait Dots {
    /// `sum_k a[k] b[k]` over `k < len`.
    unsafe fn dot(a: *const f64, b: *const f64, len: usize) -> f64;
    /// `out[r][c] = sum_k a[r][k] b[c][k]` over `k < len`.
    unsafe fn block<const R: usize, const C: usize>(
        a: [*const f64; R],
        b: [*const f64; C],
        len: usize,
    ) -> [[f64; C]; R];
}

/// [`Dots`] without CPU features.
struct Portable;

impl Dots for Portable {
    #[inline(always)]
    unsafe fn dot(a: *const f64, b: *const f64, len: usize) -> f64 {
        // SAFETY: the caller guarantees `len` valid reads from each pointer.
        unsafe {
            dot_portable(
                std::slice::from_raw_parts(a, len),
                std::slice::from_raw_parts(b, len),
            )
        }
    }
    #[inline(always)]
    unsafe fn block<const R: usize, const C: usize>(
        a: [*const f64; R],
        b: [*const f64; C],
        len: usize,
    ) -> [[f64; C]; R] {
        let mut out = [[0.0; C]; R];
        for r in 0..R {
            for c in 0..C {
                // SAFETY: as for `dot`.
                out[r][c] = unsafe { Self::dot(a[r], b[c], len) };
            }
        }
        out
    }
}

/// Row-oriented (Cholesky-Banachiewicz) factorisation, two rows at a time: the entries of rows
/// `i, i+1` in a block of four columns `j..j+4` left of them take their dot products over the
/// columns before `j` from one `2 x 4` block, then the few terms inside the block one by one.
///
/// # Safety
/// `a` points to `n * n` values; `D`'s CPU features are available.
#[inline(always)]
unsafe fn cholesky_body<D: Dots>(a: *mut f64, n: usize) -> bool {
    // SAFETY (every access below): indices are < n * n, as the loops bound them.
    unsafe {
        let at = |i: usize, j: usize| a.add(i * n + j);
        let rd = |i: usize, j: usize| at(i, j) as *const f64;
        let mut i0 = 0;
        while i0 < n {
            let rows = (n - i0).min(2);
            let mut j = 0;
            while j + 4 <= i0 {
                let b = [rd(j, 0), rd(j + 1, 0), rd(j + 2, 0), rd(j + 3, 0)];
                let s = if rows == 2 {
                    D::block::<2, 4>([rd(i0, 0), rd(i0 + 1, 0)], b, j)
                } else {
                    let s1 = D::block::<1, 4>([rd(i0, 0)], b, j);
                    [s1[0], [0.0; 4]]
                };
                for jj in j..j + 4 {
                    for (r, sr) in s.iter().enumerate().take(rows) {
                        let i = i0 + r;
                        let mut v = *at(i, jj) - sr[jj - j];
                        for k in j..jj {
                            v -= *at(i, k) * *at(jj, k);
                        }
                        *at(i, jj) = v / *at(jj, jj);
                    }
                }
                j += 4;
            }
            // the remaining columns of each row, the diagonal last, in order
            for i in i0..i0 + rows {
                for jj in j..=i {
                    let v = *at(i, jj) - D::dot(rd(i, 0), rd(jj, 0), jj);
                    if jj == i {
                        if !(v > 0.0) || !v.is_finite() {
                            return false;
                        }
                        *at(i, i) = v.sqrt();
                    } else {
                        *at(i, jj) = v / *at(jj, jj);
                    }
                }
                for jj in i + 1..n {
                    *at(i, jj) = 0.0;
                }
            }
            i0 += rows;
        }
        true
    }
}

/// Dot product. Uses AVX2+FMA when the CPU has them (detected at run time, so the same binary
/// runs everywhere; results are bit-identical run to run on one machine), else a portable loop
/// with four accumulators.
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    #[cfg(target_arch = "x86_64")]
    {
        if simd::available() {
            // SAFETY: `simd::available()` checked that the CPU supports AVX2 and FMA.
            return unsafe { simd::dot_avx2(&a[..n], &b[..n]) };
        }
    }
    dot_portable(&a[..n], &b[..n])
}

/// True if the CPU has AVX2 and FMA (checked once; the other SIMD kernels of `gp` dispatch on it).
#[cfg(target_arch = "x86_64")]
#[inline]
pub(crate) fn simd_available() -> bool {
    simd::available()
}

/// `y += alpha * x`.
#[inline]
pub fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

#[inline]
fn dot_portable(a: &[f64], b: &[f64]) -> f64 {
    let ca = a.chunks_exact(4);
    let cb = b.chunks_exact(4);
    let (ra, rb) = (ca.remainder(), cb.remainder());
    let mut acc = [0.0f64; 4];
    for (x, y) in ca.zip(cb) {
        acc[0] += x[0] * y[0];
        acc[1] += x[1] * y[1];
        acc[2] += x[2] * y[2];
        acc[3] += x[3] * y[3];
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

#[cfg(target_arch = "x86_64")]
mod simd {
    use std::arch::x86_64::*;
    use std::sync::atomic::{AtomicU8, Ordering};

    static STATE: AtomicU8 = AtomicU8::new(0); // 0 unknown, 1 no, 2 yes

    /// True if the CPU has AVX2 and FMA (checked once).
    #[inline]
    pub fn available() -> bool {
        match STATE.load(Ordering::Relaxed) {
            2 => true,
            1 => false,
            _ => {
                let yes = is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma");
                STATE.store(if yes { 2 } else { 1 }, Ordering::Relaxed);
                yes
            }
        }
    }

    /// [`super::Dots`] with AVX2 and FMA.
    pub struct Avx2;

    impl super::Dots for Avx2 {
        #[inline(always)]
        unsafe fn dot(a: *const f64, b: *const f64, len: usize) -> f64 {
            // SAFETY: the caller guarantees the features and `len` valid reads.
            unsafe {
                dot_avx2(
                    std::slice::from_raw_parts(a, len),
                    std::slice::from_raw_parts(b, len),
                )
            }
        }

        #[inline(always)]
        unsafe fn block<const R: usize, const C: usize>(
            a: [*const f64; R],
            b: [*const f64; C],
            len: usize,
        ) -> [[f64; C]; R] {
            // SAFETY: the caller guarantees the features; every load reads lanes k..k+4 with
            // k + 4 <= len, or single values k < len.
            unsafe {
                let mut acc = [[_mm256_setzero_pd(); C]; R];
                let mut av = [_mm256_setzero_pd(); R];
                let mut k = 0;
                while k + 4 <= len {
                    for r in 0..R {
                        av[r] = _mm256_loadu_pd(a[r].add(k));
                    }
                    for c in 0..C {
                        let bv = _mm256_loadu_pd(b[c].add(k));
                        for r in 0..R {
                            acc[r][c] = _mm256_fmadd_pd(av[r], bv, acc[r][c]);
                        }
                    }
                    k += 4;
                }
                let mut out = [[0.0; C]; R];
                for r in 0..R {
                    for c in 0..C {
                        let mut s = hsum(acc[r][c]);
                        for t in k..len {
                            s = (*a[r].add(t)).mul_add(*b[c].add(t), s);
                        }
                        out[r][c] = s;
                    }
                }
                out
            }
        }
    }

    /// The sum of the four lanes.
    #[inline(always)]
    unsafe fn hsum(v: __m256d) -> f64 {
        // SAFETY: the caller guarantees AVX2.
        unsafe {
            let s2 = _mm_add_pd(_mm256_castpd256_pd128(v), _mm256_extractf128_pd(v, 1));
            _mm_cvtsd_f64(_mm_add_sd(s2, _mm_unpackhi_pd(s2, s2)))
        }
    }

    /// [`super::cholesky_in_place`] compiled for AVX2+FMA.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA; `a` holds `n * n` values.
    #[target_feature(enable = "avx2,fma")]
    pub unsafe fn cholesky_avx2(a: &mut [f64], n: usize) -> bool {
        // SAFETY: this function's features are those `Avx2` needs; `a` holds `n * n` values.
        unsafe { super::cholesky_body::<Avx2>(a.as_mut_ptr(), n) }
    }

    /// [`super::inverse_from_cholesky`] compiled for AVX2+FMA.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA; every slice holds `n * n` values.
    #[target_feature(enable = "avx2,fma")]
    pub unsafe fn inverse_avx2(l: &[f64], n: usize, u: &mut [f64], out: &mut [f64]) {
        // SAFETY: this function's features are those `Avx2` needs; the slices hold `n * n`.
        unsafe { super::inverse_body::<Avx2>(l.as_ptr(), n, u.as_mut_ptr(), out.as_mut_ptr()) }
    }

    /// Dot product with two 4-wide FMA accumulators. `a.len() == b.len()`.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    pub unsafe fn dot_avx2(a: &[f64], b: &[f64]) -> f64 {
        let n = a.len();
        let (pa, pb) = (a.as_ptr(), b.as_ptr());
        let mut acc0 = _mm256_setzero_pd();
        let mut acc1 = _mm256_setzero_pd();
        let mut k = 0;
        // SAFETY (all loads): k + 8 <= n, resp. k + 4 <= n, so every lane is inside both slices.
        while k + 8 <= n {
            acc0 = _mm256_fmadd_pd(_mm256_loadu_pd(pa.add(k)), _mm256_loadu_pd(pb.add(k)), acc0);
            acc1 = _mm256_fmadd_pd(
                _mm256_loadu_pd(pa.add(k + 4)),
                _mm256_loadu_pd(pb.add(k + 4)),
                acc1,
            );
            k += 8;
        }
        if k + 4 <= n {
            acc0 = _mm256_fmadd_pd(_mm256_loadu_pd(pa.add(k)), _mm256_loadu_pd(pb.add(k)), acc0);
            k += 4;
        }
        let acc = _mm256_add_pd(acc0, acc1);
        let hi = _mm256_extractf128_pd(acc, 1);
        let lo = _mm256_castpd256_pd128(acc);
        let s2 = _mm_add_pd(lo, hi);
        let s1 = _mm_add_sd(s2, _mm_unpackhi_pd(s2, s2));
        let mut s = _mm_cvtsd_f64(s1);
        while k < n {
            s = a[k].mul_add(b[k], s);
            k += 1;
        }
        s
    }
}

/// Solves `L z = b` in place (forward substitution).
pub fn solve_lower_in_place(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let s = b[i] - dot(&l[i * n..i * n + i], &b[..i]);
        b[i] = s / l[i * n + i];
    }
}

/// Solves `L^T z = b` in place (back substitution).
pub fn solve_upper_t_in_place(l: &[f64], n: usize, b: &mut [f64]) {
    for i in (0..n).rev() {
        let zi = b[i] / l[i * n + i];
        b[i] = zi;
        // subtract column i of L^T (= row i of L) contributions from earlier entries
        let row = &l[i * n..i * n + i];
        for (bk, lk) in b[..i].iter_mut().zip(row) {
            *bk -= lk * zi;
        }
    }
}

/// `K^-1` from its Cholesky factor, written into `out` (row-major `n x n`, full symmetric).
/// `u` is scratch of `n * n`: it receives `U = L^-T` row by row (row `c` of `U` is column `c` of
/// `L^-1`). Cost `n^3 / 3`.
pub fn inverse_from_cholesky(l: &[f64], n: usize, u: &mut [f64], out: &mut [f64]) {
    assert!(l.len() == n * n && u.len() == n * n && out.len() == n * n);
    #[cfg(target_arch = "x86_64")]
    {
        if simd::available() {
            // SAFETY: `simd::available()` checked that the CPU supports AVX2 and FMA.
            return unsafe { simd::inverse_avx2(l, n, u, out) };
        }
    }
    // SAFETY: every slice holds `n * n` values (asserted above).
    unsafe { inverse_body::<Portable>(l.as_ptr(), n, u.as_mut_ptr(), out.as_mut_ptr()) }
}

/// `U = L^-T` four rows at a time (four right-hand sides of `L z = e_c`, two rows of `L` per
/// `2 x 4` block of dot products), then `K^-1 = U U^T` two rows by four columns at a time.
///
/// # Safety
/// Each pointer points to `n * n` values, `u` and `out` to their own; `D`'s CPU features are
/// available.
#[inline(always)]
unsafe fn inverse_body<D: Dots>(l: *const f64, n: usize, u: *mut f64, out: *mut f64) {
    // SAFETY (every access below): indices are < n * n, as the loops bound them.
    unsafe {
        let lat = |i: usize, j: usize| l.add(i * n + j);
        let uat = |i: usize, j: usize| u.add(i * n + j);
        let urd = |i: usize, j: usize| uat(i, j) as *const f64;
        // Column c of L^-1: z_k = (delta_kc - sum_{m=c}^{k-1} L_km z_m) / L_kk for k >= c, 0 above.
        let mut c0 = 0;
        while c0 < n {
            let m = (n - c0).min(4);
            for c in c0..c0 + m {
                for k in 0..c {
                    *uat(c, k) = 0.0;
                }
                for k in c..c0 + m {
                    let mut v = if k == c { 1.0 } else { 0.0 };
                    for t in c..k {
                        v -= *lat(k, t) * *uat(c, t);
                    }
                    *uat(c, k) = v / *lat(k, k);
                }
            }
            // below the leading triangle every z_c is zero before c >= c0: dots from c0 serve all
            let mut k = c0 + m;
            while k < n {
                if m == 4 && k + 1 < n {
                    let b = [
                        urd(c0, c0),
                        urd(c0 + 1, c0),
                        urd(c0 + 2, c0),
                        urd(c0 + 3, c0),
                    ];
                    let s = D::block::<2, 4>([lat(k, c0), lat(k + 1, c0)], b, k - c0);
                    let (lkk, lk1k, lk1k1) = (*lat(k, k), *lat(k + 1, k), *lat(k + 1, k + 1));
                    for (c, (s0, s1)) in s[0].iter().zip(&s[1]).enumerate() {
                        let zk = -s0 / lkk;
                        *uat(c0 + c, k) = zk;
                        *uat(c0 + c, k + 1) = (-s1 - lk1k * zk) / lk1k1;
                    }
                    k += 2;
                } else {
                    for c in c0..c0 + m {
                        *uat(c, k) = -D::dot(lat(k, c0), urd(c, c0), k - c0) / *lat(k, k);
                    }
                    k += 1;
                }
            }
            c0 += m;
        }
        // (K^-1)_ij = sum_{k >= max(i, j)} U_ik U_jk; U_ik = 0 for k < i, so for rows i, i+1 and
        // columns j <= i the sums may all start at i.
        let oat = |i: usize, j: usize| out.add(i * n + j);
        let mut i0 = 0;
        while i0 < n {
            let rows = (n - i0).min(2);
            let mut j = 0;
            while rows == 2 && j + 4 <= i0 + 1 {
                let b = [urd(j, i0), urd(j + 1, i0), urd(j + 2, i0), urd(j + 3, i0)];
                let s = D::block::<2, 4>([urd(i0, i0), urd(i0 + 1, i0)], b, n - i0);
                for (r, sr) in s.iter().enumerate() {
                    for (c, v) in sr.iter().enumerate() {
                        *oat(i0 + r, j + c) = *v;
                        *oat(j + c, i0 + r) = *v;
                    }
                }
                j += 4;
            }
            for i in i0..i0 + rows {
                for jj in j..=i {
                    let v = D::dot(urd(i, i), urd(jj, i), n - i);
                    *oat(i, jj) = v;
                    *oat(jj, i) = v;
                }
            }
            i0 += rows;
        }
    }
}

/// Rank-one update in place: `L' L'^T = L L^T + v v^T` (`v` is overwritten). Always succeeds for
/// a valid `L`. O(n^2).
pub fn rank_one_update(l: &mut [f64], n: usize, v: &mut [f64]) {
    for k in 0..n {
        let lkk = l[k * n + k];
        let r = (lkk * lkk + v[k] * v[k]).sqrt();
        let c = r / lkk;
        let s = v[k] / lkk;
        l[k * n + k] = r;
        for i in k + 1..n {
            let lik = (l[i * n + k] + s * v[i]) / c;
            v[i] = c * v[i] - s * lik;
            l[i * n + k] = lik;
        }
    }
}

/// Rank-one downdate in place: `L' L'^T = L L^T - v v^T` (`v` is overwritten). Returns `false`
/// if the result would not be positive definite (then `l` is partly overwritten). O(n^2).
pub fn rank_one_downdate(l: &mut [f64], n: usize, v: &mut [f64]) -> bool {
    for k in 0..n {
        let lkk = l[k * n + k];
        let r2 = lkk * lkk - v[k] * v[k];
        if !(r2 > 0.0) {
            return false;
        }
        let r = r2.sqrt();
        let c = r / lkk;
        let s = v[k] / lkk;
        l[k * n + k] = r;
        for i in k + 1..n {
            let lik = (l[i * n + k] - s * v[i]) / c;
            v[i] = c * v[i] - s * lik;
            l[i * n + k] = lik;
        }
    }
    true
}

/// [`cholesky_append`] in place: `l` (`n x n`) becomes the `(n+1) x (n+1)` factor, its rows
/// moved within the buffer (no new allocation when it has the capacity, and none of the page
/// faults a fresh `(n+1)^2` buffer costs at large `n`). Returns `false`, with `l` untouched, when
/// the new pivot is not positive (the caller refactorises).
pub fn cholesky_append_in_place(l: &mut Vec<f64>, n: usize, k_new: &[f64], k_nn: f64) -> bool {
    let mut c = k_new.to_vec();
    solve_lower_in_place(l, n, &mut c);
    let d2 = k_nn - dot(&c, &c);
    if !(d2 > 0.0) || !d2.is_finite() {
        return false;
    }
    let m = n + 1;
    l.resize(m * m, 0.0);
    // from the last row back: row i moves from i*n to i*m >= i*n, past rows not yet moved
    for i in (1..n).rev() {
        l.copy_within(i * n..i * n + i + 1, i * m);
        l[i * m + i + 1..(i + 1) * m].fill(0.0);
    }
    if n > 0 {
        l[1..m].fill(0.0);
    }
    l[n * m..n * m + n].copy_from_slice(&c);
    l[n * m + n] = d2.sqrt();
    true
}

/// The factor of `K` bordered by one new last row/column `[k_new; k_nn]`: solves `L c = k_new`,
/// `d = sqrt(k_nn - c.c)`. Returns the `(n+1) x (n+1)` factor, or `None` if `d^2 <= 0`. O(n^2).
pub fn cholesky_append(l: &[f64], n: usize, k_new: &[f64], k_nn: f64) -> Option<Vec<f64>> {
    let mut c = k_new.to_vec();
    solve_lower_in_place(l, n, &mut c);
    let d2 = k_nn - dot(&c, &c);
    if !(d2 > 0.0) || !d2.is_finite() {
        return None;
    }
    let m = n + 1;
    let mut out = vec![0.0; m * m];
    for i in 0..n {
        out[i * m..i * m + i + 1].copy_from_slice(&l[i * n..i * n + i + 1]);
    }
    out[n * m..n * m + n].copy_from_slice(&c);
    out[n * m + n] = d2.sqrt();
    Some(out)
}

/// The factor of `K` with row and column `r` deleted: the rows below `r` lose column `r`, and the
/// trailing block gets a rank-one update with the deleted column. Returns `(n-1) x (n-1)`. O(n^2).
pub fn cholesky_remove(l: &[f64], n: usize, r: usize) -> Vec<f64> {
    debug_assert!(r < n);
    let m = n - 1;
    let mut out = vec![0.0; m * m];
    for i in 0..n {
        if i == r {
            continue;
        }
        let oi = if i < r { i } else { i - 1 };
        for j in 0..=i {
            if j == r {
                continue;
            }
            let oj = if j < r { j } else { j - 1 };
            out[oi * m + oj] = l[i * n + j];
        }
    }
    // trailing block starts at row/col r of `out`; the update vector is column r of L below r
    let t = m - r;
    if t > 0 {
        let mut v: Vec<f64> = (r + 1..n).map(|i| l[i * n + r]).collect();
        // Work on the trailing block as its own t x t matrix.
        let mut block = vec![0.0; t * t];
        for i in 0..t {
            for j in 0..=i {
                block[i * t + j] = out[(r + i) * m + (r + j)];
            }
        }
        rank_one_update(&mut block, t, &mut v);
        for i in 0..t {
            for j in 0..=i {
                out[(r + i) * m + (r + j)] = block[i * t + j];
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_spd(n: usize, seed: u64) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let b: Vec<f64> = (0..n * n).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                a[i * n + j] = (0..n).map(|k| b[i * n + k] * b[j * n + k]).sum::<f64>();
            }
            a[i * n + i] += 0.5;
        }
        a
    }

    fn chol(a: &[f64], n: usize) -> Vec<f64> {
        let mut l = a.to_vec();
        assert!(cholesky_in_place(&mut l, n));
        l
    }

    fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    }

    /// Sizes that exercise every path of the blocked loops: below one block, odd and even row
    /// counts, partial and whole column blocks.
    const SIZES: [usize; 10] = [1, 2, 3, 4, 5, 7, 8, 9, 13, 38];

    #[test]
    fn cholesky_reproduces_matrix() {
        for n in SIZES {
            let a = random_spd(n, 1 + n as u64);
            let l = chol(&a, n);
            for i in 0..n {
                for j in 0..n {
                    let s: f64 = (0..n).map(|k| l[i * n + k] * l[j * n + k]).sum();
                    let tol = 1e-12 * a[i * n + i].max(a[j * n + j]);
                    assert!((s - a[i * n + j]).abs() < tol, "n {n} ({i}, {j})");
                    if j > i {
                        assert_eq!(l[i * n + j], 0.0, "upper triangle zeroed");
                    }
                }
            }
        }
        let mut bad = vec![1.0, 2.0, 2.0, 1.0];
        assert!(!cholesky_in_place(&mut bad, 2));
        // not positive definite in a later row of a larger matrix
        let n = 11;
        let mut a = random_spd(n, 5);
        a[9 * n + 9] = -1.0;
        assert!(!cholesky_in_place(&mut a, n));
    }

    #[test]
    fn portable_and_dispatched_paths_agree() {
        for n in SIZES {
            let a = random_spd(n, 40 + n as u64);
            let mut lp = a.clone();
            // SAFETY: `lp` holds n * n values.
            assert!(unsafe { cholesky_body::<Portable>(lp.as_mut_ptr(), n) });
            let ld = chol(&a, n);
            assert!(max_abs_diff(&lp, &ld) < 1e-12 * n as f64, "n {n}");
            let (mut u, mut ip, mut id) = (vec![0.0; n * n], vec![0.0; n * n], vec![0.0; n * n]);
            // SAFETY: every buffer holds n * n values.
            unsafe { inverse_body::<Portable>(ld.as_ptr(), n, u.as_mut_ptr(), ip.as_mut_ptr()) };
            inverse_from_cholesky(&ld, n, &mut u, &mut id);
            let scale = id.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(max_abs_diff(&ip, &id) < 1e-12 * scale * n as f64, "n {n}");
        }
    }

    #[test]
    fn solves_and_inverse() {
        for n in SIZES {
            let a = random_spd(n, 2 + n as u64);
            let l = chol(&a, n);
            let b: Vec<f64> = (0..n).map(|i| i as f64 - 3.0).collect();
            let mut z = b.clone();
            solve_lower_in_place(&l, n, &mut z);
            solve_upper_t_in_place(&l, n, &mut z);
            for i in 0..n {
                let s: f64 = (0..n).map(|k| a[i * n + k] * z[k]).sum();
                assert!((s - b[i]).abs() < 1e-9, "n {n}");
            }
            // garbage in the buffers must not leak into the result
            let (mut u, mut inv) = (vec![7.0; n * n], vec![-3.0; n * n]);
            inverse_from_cholesky(&l, n, &mut u, &mut inv);
            for i in 0..n {
                for j in 0..n {
                    let s: f64 = (0..n).map(|k| a[i * n + k] * inv[k * n + j]).sum();
                    assert!((s - if i == j { 1.0 } else { 0.0 }).abs() < 1e-9, "n {n}");
                    assert_eq!(inv[i * n + j], inv[j * n + i]);
                }
            }
        }
    }

    #[test]
    fn rank_one_update_and_downdate_equal_fresh_factorisation() {
        let n = 8;
        let a = random_spd(n, 3);
        let v: Vec<f64> = (0..n).map(|i| 0.3 * (i as f64).sin()).collect();
        let mut up = a.clone();
        for i in 0..n {
            for j in 0..n {
                up[i * n + j] += v[i] * v[j];
            }
        }
        let mut l = chol(&a, n);
        rank_one_update(&mut l, n, &mut v.clone());
        assert!(max_abs_diff(&l, &chol(&up, n)) < 1e-10);
        let mut l2 = chol(&up, n);
        assert!(rank_one_downdate(&mut l2, n, &mut v.clone()));
        assert!(max_abs_diff(&l2, &chol(&a, n)) < 1e-10);
        // downdating by too much fails cleanly
        let big: Vec<f64> = v.iter().map(|x| x * 100.0 + 10.0).collect();
        assert!(!rank_one_downdate(&mut chol(&a, n), n, &mut big.clone()));
    }

    #[test]
    fn append_and_remove_equal_fresh_factorisation() {
        let n = 10;
        let a = random_spd(n, 4);
        // append: factor of the leading 9x9 bordered by the last row equals the full factor
        let m = n - 1;
        let lead: Vec<f64> = (0..m).flat_map(|i| a[i * n..i * n + m].to_vec()).collect();
        let lm = chol(&lead, m);
        let k_new: Vec<f64> = (0..m).map(|j| a[m * n + j]).collect();
        let app = cholesky_append(&lm, m, &k_new, a[m * n + m]).unwrap();
        assert!(max_abs_diff(&app, &chol(&a, n)) < 1e-10);
        // remove every possible row
        let l = chol(&a, n);
        for r in 0..n {
            let rem = cholesky_remove(&l, n, r);
            let keep: Vec<usize> = (0..n).filter(|&i| i != r).collect();
            let sub: Vec<f64> = keep
                .iter()
                .flat_map(|&i| keep.iter().map(move |&j| (i, j)))
                .map(|(i, j)| a[i * n + j])
                .collect();
            assert!(max_abs_diff(&rem, &chol(&sub, m)) < 1e-10, "row {r}");
        }
    }
    #[test]
    fn append_in_place_equals_the_copying_append() {
        for n in [1usize, 2, 3, 6, 17] {
            let a = random_spd(n, 7 + n as u64);
            let m = n - 1;
            let lead: Vec<f64> = (0..m).flat_map(|i| a[i * n..i * n + m].to_vec()).collect();
            let lm = if m > 0 { chol(&lead, m) } else { Vec::new() };
            let k_new: Vec<f64> = (0..m).map(|j| a[m * n + j]).collect();
            let copied = cholesky_append(&lm, m, &k_new, a[m * n + m]).unwrap();
            let mut inplace = lm.clone();
            assert!(cholesky_append_in_place(
                &mut inplace,
                m,
                &k_new,
                a[m * n + m]
            ));
            assert_eq!(inplace, copied, "n = {n}");
            // a pivot that is not positive leaves the factor as it was
            let mut same = lm.clone();
            assert!(!cholesky_append_in_place(&mut same, m, &k_new, -1.0));
            assert_eq!(same, lm);
        }
    }
}

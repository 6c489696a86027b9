//! Dense Cholesky routines on row-major `n x n` slices (lower factor `L`, `L L^T = K`).
//!
//! Small and allocation-light on purpose: the GP's matrices are at most a few hundred rows, and
//! the row-major lower layout makes every inner loop a contiguous dot product.

/// In-place Cholesky of the lower triangle of `a` (row-major `n x n`); the strict upper triangle
/// is zeroed. Returns `false` (leaving `a` partly overwritten) if `a` is not positive definite.
pub fn cholesky_in_place(a: &mut [f64], n: usize) -> bool {
    debug_assert_eq!(a.len(), n * n);
    #[cfg(target_arch = "x86_64")]
    {
        if simd::available() {
            // SAFETY: `simd::available()` checked that the CPU supports AVX2 and FMA.
            return unsafe { simd::cholesky_avx2(a, n) };
        }
    }
    cholesky_body(a, n, dot_portable)
}

#[inline(always)]
fn cholesky_body(a: &mut [f64], n: usize, dot: impl Fn(&[f64], &[f64]) -> f64) -> bool {
    for i in 0..n {
        for j in 0..=i {
            let (ri, rj) = (i * n, j * n);
            // dot of the first j entries of rows i and j
            let s = a[ri + j] - dot(&a[ri..ri + j], &a[rj..rj + j]);
            if i == j {
                if !(s > 0.0) || !s.is_finite() {
                    return false;
                }
                a[ri + i] = s.sqrt();
            } else {
                a[ri + j] = s / a[rj + j];
            }
        }
        for j in i + 1..n {
            a[i * n + j] = 0.0;
        }
    }
    true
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

    /// [`super::cholesky_in_place`] compiled for AVX2+FMA.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA.
    #[target_feature(enable = "avx2,fma")]
    pub unsafe fn cholesky_avx2(a: &mut [f64], n: usize) -> bool {
        // SAFETY: this function's features are those `dot_avx2` needs.
        super::cholesky_body(a, n, |x, y| unsafe { dot_avx2(x, y) })
    }

    /// [`super::inverse_from_cholesky`] compiled for AVX2+FMA.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA.
    #[target_feature(enable = "avx2,fma")]
    pub unsafe fn inverse_avx2(l: &[f64], n: usize, u: &mut [f64], out: &mut [f64]) {
        // SAFETY: this function's features are those `dot_avx2` needs.
        super::inverse_body(l, n, u, out, |x, y| unsafe { dot_avx2(x, y) })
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
    #[cfg(target_arch = "x86_64")]
    {
        if simd::available() {
            // SAFETY: `simd::available()` checked that the CPU supports AVX2 and FMA.
            return unsafe { simd::inverse_avx2(l, n, u, out) };
        }
    }
    inverse_body(l, n, u, out, dot_portable)
}

#[inline(always)]
fn inverse_body(
    l: &[f64],
    n: usize,
    u: &mut [f64],
    out: &mut [f64],
    dot: impl Fn(&[f64], &[f64]) -> f64,
) {
    // Column c of L^-1: z_k = (delta_kc - sum_{m=c}^{k-1} L_km z_m) / L_kk, k >= c.
    for c in 0..n {
        let z = &mut u[c * n..(c + 1) * n];
        for v in z[..c].iter_mut() {
            *v = 0.0;
        }
        for k in c..n {
            let mut s = if k == c { 1.0 } else { 0.0 };
            s -= dot(&l[k * n + c..k * n + k], &z[c..k]);
            z[k] = s / l[k * n + k];
        }
    }
    // (K^-1)_ij = sum_{k >= max(i, j)} U_ik U_jk
    for i in 0..n {
        for j in 0..=i {
            let s = dot(&u[i * n + i..(i + 1) * n], &u[j * n + i..(j + 1) * n]);
            out[i * n + j] = s;
            out[j * n + i] = s;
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

    #[test]
    fn cholesky_reproduces_matrix() {
        let n = 9;
        let a = random_spd(n, 1);
        let l = chol(&a, n);
        for i in 0..n {
            for j in 0..n {
                let s: f64 = (0..n).map(|k| l[i * n + k] * l[j * n + k]).sum();
                assert!((s - a[i * n + j]).abs() < 1e-10);
            }
        }
        let mut bad = vec![1.0, 2.0, 2.0, 1.0];
        assert!(!cholesky_in_place(&mut bad, 2));
    }

    #[test]
    fn solves_and_inverse() {
        let n = 7;
        let a = random_spd(n, 2);
        let l = chol(&a, n);
        let b: Vec<f64> = (0..n).map(|i| i as f64 - 3.0).collect();
        let mut z = b.clone();
        solve_lower_in_place(&l, n, &mut z);
        solve_upper_t_in_place(&l, n, &mut z);
        for i in 0..n {
            let s: f64 = (0..n).map(|k| a[i * n + k] * z[k]).sum();
            assert!((s - b[i]).abs() < 1e-10);
        }
        let (mut u, mut inv) = (vec![0.0; n * n], vec![0.0; n * n]);
        inverse_from_cholesky(&l, n, &mut u, &mut inv);
        for i in 0..n {
            for j in 0..n {
                let s: f64 = (0..n).map(|k| a[i * n + k] * inv[k * n + j]).sum();
                assert!((s - if i == j { 1.0 } else { 0.0 }).abs() < 1e-9);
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
}

//! Statistics, in one place: means, standard deviations, percentiles and intervals, over the
//! seeds of a sweep or a comparison and over the values a study summarises within a run; the
//! paired tests `compare` reports. Distributions come from `statrs` (Student's t, binomial,
//! normal); the rest is arithmetic.
//!
//! **The NaN rule, for every function here:** a statistic is computed over the *finite* values
//! of its input. NaN, `inf` and `-inf` are left out, and `n` (where a function returns one)
//! counts the values kept. With no finite value a mean is NaN; with fewer than two, a standard
//! deviation and an interval are NaN. A caller for whom a non-finite value is itself the result
//! (a claim measured as NaN fails) looks at it before calling.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use statrs::distribution::{Binomial, ContinuousCDF, DiscreteCDF, Normal, StudentsT};

/// The finite values of `xs`, in order.
pub fn finite(xs: &[f64]) -> Vec<f64> {
    xs.iter().copied().filter(|x| x.is_finite()).collect()
}

/// Mean of the finite values (NaN if there is none).
pub fn mean(xs: &[f64]) -> f64 {
    let v = finite(xs);
    if v.is_empty() {
        return f64::NAN;
    }
    v.iter().sum::<f64>() / v.len() as f64
}

/// Sample standard deviation (divisor `n - 1`) of the finite values (NaN for fewer than two).
pub fn std_dev(xs: &[f64]) -> f64 {
    let v = finite(xs);
    if v.len() < 2 {
        return f64::NAN;
    }
    let m = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

/// Percentile `p` (in [0, 100]) of the finite values by the nearest rank: the smallest value
/// with at least `p`% of the values at or below it (NaN if there is none).
pub fn percentile(xs: &[f64], p: f64) -> f64 {
    let mut s = finite(xs);
    if s.is_empty() {
        return f64::NAN;
    }
    s.sort_by(f64::total_cmp);
    let rank = ((p / 100.0) * s.len() as f64).ceil().max(1.0) as usize;
    s[rank.min(s.len()) - 1]
}

/// Median of the finite values (the mean of the two middle ones for an even count; NaN if
/// there is none). Unlike the mean it stays a measurement when some values are censored at a
/// "never" value beyond every measured one, as long as fewer than half are.
pub fn median(xs: &[f64]) -> f64 {
    let mut s = finite(xs);
    s.sort_by(f64::total_cmp);
    quantile_sorted(&s, 0.5)
}

/// Quantile `q` (in [0, 1]) of sorted values by linear interpolation between the order
/// statistics at positions `q (n - 1)` (Hyndman and Fan's type 7, R's and numpy's default).
pub fn quantile_sorted(sorted: &[f64], q: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        1 => sorted[0],
        n => {
            let h = q.clamp(0.0, 1.0) * (n - 1) as f64;
            let (i, f) = (h.floor() as usize, h - h.floor());
            if i + 1 < n {
                sorted[i] + f * (sorted[i + 1] - sorted[i])
            } else {
                sorted[n - 1]
            }
        }
    }
}

/// The `p` quantile of Student's t with `df` degrees of freedom (NaN for `df = 0`).
pub fn t_quantile(p: f64, df: usize) -> f64 {
    if df == 0 {
        return f64::NAN;
    }
    StudentsT::new(0.0, 1.0, df as f64)
        .map(|t| t.inverse_cdf(p))
        .unwrap_or(f64::NAN)
}

/// Count, mean, standard deviation and the 95% Student-t interval of the mean of the finite
/// values: `mean ± t(0.975, n - 1) · std / sqrt(n)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// Finite values used.
    pub n: usize,
    /// Their mean (NaN for none).
    pub mean: f64,
    /// Their sample standard deviation (NaN for fewer than two).
    pub std: f64,
    /// Lower end of the 95% t-interval of the mean (NaN for fewer than two).
    pub ci95_lo: f64,
    /// Upper end.
    pub ci95_hi: f64,
}

impl Summary {
    /// The summary of the finite values of `xs`.
    pub fn of(xs: &[f64]) -> Summary {
        let v = finite(xs);
        let n = v.len();
        let (mean, std) = (mean(&v), std_dev(&v));
        let half = t_quantile(0.975, n.saturating_sub(1)) * std / (n as f64).sqrt();
        Summary {
            n,
            mean,
            std,
            ci95_lo: mean - half,
            ci95_hi: mean + half,
        }
    }
}

/// A seeded **expanded percentile bootstrap** of a mean (Hesterberg, "What teachers should know
/// about the bootstrap", The American Statistician 69, 2015): `resamples` means of `n` values
/// drawn with replacement (ChaCha8 seeded with `seed`, a fresh stream per interval, so an
/// interval depends only on its data), and their quantiles at [`expanded_level`]`(n)` and its
/// complement ([`quantile_sorted`]).
///
/// Why expanded: the plain percentile interval (the 2.5% and 97.5% quantiles) is too narrow
/// for the few seeds a benchmark runs. It estimates the spread with divisor `n` instead of
/// `n - 1` and uses normal instead of Student-t tails: for normal data its coverage of a
/// nominal 95% is 0.85 at 5 seeds, 0.90 at 10 and 0.92 at 20, and with fewer seeds it hardly
/// widens. Moving its levels to where a t-interval would put them (`Φ(-sqrt(n/(n-1)) t(0.975,
/// n-1))`) gives 0.92, 0.95 and 0.95 (simulated, `docs/results/2026-12-17-compare.md`) and converges to the
/// plain interval as `n` grows. No bootstrap reaches beyond the data: with 2 or 3 seeds the
/// interval is the range of the resampled means and covers about 0.5 and 0.75 of the time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Bootstrap {
    /// Resamples per interval.
    pub resamples: usize,
    /// Seed of the resampling.
    pub seed: u64,
}

impl Default for Bootstrap {
    /// 10 000 resamples, seed 0. Percentile intervals need the tails of the resampled
    /// distribution: Efron and Tibshirani ask for at least 1 000 resamples; ten times that makes
    /// the end points' Monte Carlo error (the 2.5% quantile of B draws has a standard error of
    /// about sqrt(0.025 * 0.975 / B) in probability, 0.0016 at B = 10 000) negligible beside
    /// the seeds' own spread, for about 10^5 draws per interval of 10 seeds.
    fn default() -> Self {
        Bootstrap {
            resamples: 10_000,
            seed: 0,
        }
    }
}

/// The lower quantile level of the expanded percentile interval of a mean of `n` values (the
/// upper is its complement): `Φ(-sqrt(n / (n - 1)) t(0.975, n - 1))`; 0.025 in the limit, 0.0095
/// at 10 values, 0.0011 at 5, effectively 0 (the range) at 2 and 3. NaN for `n < 2`.
pub fn expanded_level(n: usize) -> f64 {
    if n < 2 {
        return f64::NAN;
    }
    let nf = n as f64;
    let z = -(nf / (nf - 1.0)).sqrt() * t_quantile(0.975, n - 1);
    Normal::new(0.0, 1.0).map(|d| d.cdf(z)).unwrap_or(f64::NAN)
}

/// Fewest resamples a percentile interval is computed from: its end points are the 2.5% and
/// 97.5% quantiles of the resampled means, which fewer than 1 000 resamples place too coarsely
/// (Efron and Tibshirani's advice).
pub const MIN_RESAMPLES: usize = 1_000;

impl Bootstrap {
    fn interval(&self, n: usize, mut stat: impl FnMut(&mut ChaCha8Rng) -> f64) -> (f64, f64) {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let mut means: Vec<f64> = (0..self.resamples).map(|_| stat(&mut rng)).collect();
        means.sort_by(f64::total_cmp);
        let q = expanded_level(n);
        (quantile_sorted(&means, q), quantile_sorted(&means, 1.0 - q))
    }

    /// 95% interval of the mean of the finite values of `xs` (NaN for fewer than two).
    pub fn mean_ci(&self, xs: &[f64]) -> (f64, f64) {
        let v = finite(xs);
        if v.len() < 2 || self.resamples == 0 {
            return (f64::NAN, f64::NAN);
        }
        self.interval(v.len(), |rng| resampled_mean(&v, rng))
    }

    /// 95% interval of `mean(b) - mean(a)` for two independent samples (each resampled on its
    /// own, expanded for the smaller; NaN when either has fewer than two finite values).
    pub fn diff_ci(&self, a: &[f64], b: &[f64]) -> (f64, f64) {
        let (a, b) = (finite(a), finite(b));
        if a.len() < 2 || b.len() < 2 || self.resamples == 0 {
            return (f64::NAN, f64::NAN);
        }
        self.interval(a.len().min(b.len()), |rng| {
            let ma = resampled_mean(&a, rng);
            resampled_mean(&b, rng) - ma
        })
    }
}

/// The mean of `v.len()` values drawn from `v` with replacement (indices drawn as `u64`, so the
/// stream is the same on every platform).
fn resampled_mean(v: &[f64], rng: &mut ChaCha8Rng) -> f64 {
    let n = v.len() as u64;
    let s: f64 = (0..n).map(|_| v[rng.gen_range(0..n) as usize]).sum();
    s / n as f64
}

/// Wilson's 95% score interval of a proportion, `k` successes in `n` trials (Wilson 1927): unlike
/// the normal approximation it stays inside [0, 1] and is not empty at `k = 0` or `k = n`, which
/// is where a pass rate over a handful of seeds mostly lies. NaN for `n = 0`.
pub fn wilson_interval(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    const Z: f64 = 1.959_963_984_540_054;
    let (nf, p) = (n as f64, k.min(n) as f64 / n as f64);
    let z2 = Z * Z;
    let centre = (p + z2 / (2.0 * nf)) / (1.0 + z2 / nf);
    let half = Z / (1.0 + z2 / nf) * (p * (1.0 - p) / nf + z2 / (4.0 * nf * nf)).sqrt();
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// An exact two-sided sign test of the paired differences.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SignTest {
    /// Non-zero finite differences (zeros carry no sign and are left out).
    pub n: usize,
    /// How many of them are positive.
    pub positive: usize,
    /// `min(1, 2 P(X <= min(k, n - k)))` with `X ~ Binomial(n, 1/2)`; 1 when `n = 0`.
    pub p: f64,
}

/// Up to this many non-zero differences the sign test sums the binomial coefficients itself
/// (they stay exact in f64 far below it, and 2^n is exact); beyond, statrs's binomial cdf.
const EXACT_SIGN_MAX: usize = 1000;

/// The exact sign test of `diffs` (finite values; zeros dropped).
pub fn sign_test(diffs: &[f64]) -> SignTest {
    let d: Vec<f64> = finite(diffs).into_iter().filter(|x| *x != 0.0).collect();
    let n = d.len();
    let positive = d.iter().filter(|x| **x > 0.0).count();
    let k = positive.min(n - positive);
    let p = if n == 0 {
        1.0
    } else if n <= EXACT_SIGN_MAX {
        // Exactly (up to one rounding per term): sum of C(n, i) for i <= k, over 2^n. statrs's
        // cdf goes through the incomplete beta function and can land a few ulps below the
        // attainable values (0.99999999999999911 for a p of 1).
        let mut c = 1.0f64;
        let mut sum = 0.0f64;
        for i in 0..=k {
            sum += c;
            c = c * (n - i) as f64 / (i + 1) as f64;
        }
        (2.0 * sum / 2f64.powi(n as i32)).min(1.0)
    } else {
        Binomial::new(0.5, n as u64)
            .map(|b| (2.0 * b.cdf(k as u64)).min(1.0))
            .unwrap_or(f64::NAN)
    };
    SignTest { n, positive, p }
}

/// The smallest two-sided p-value the exact sign test or the exact signed-rank test can give
/// on `n` non-zero differences: `min(1, 2 / 2^n)`, reached when every difference has one sign
/// (the most extreme of the 2^n equally likely sign patterns, and its mirror). 0.0625 at 5
/// pairs, 0.002 at 10: with few seeds "not significant" may be the test's floor, not evidence of
/// no effect. 1 for `n = 0`.
pub fn min_two_sided_p(n: usize) -> f64 {
    (2.0 * 0.5f64.powi(n.min(2000) as i32)).min(1.0)
}

/// Holm's step-down adjustment of a family of p-values (Holm 1979: controls the probability of
/// any false rejection in the family, for any dependence between the tests): the i-th smallest
/// of `m` p-values becomes `max over j <= i of min(1, (m - j + 1) p_(j))`, in the input order.
/// NaN entries are not part of the family (they stay NaN and do not count in `m`).
pub fn holm(ps: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..ps.len()).filter(|&i| !ps[i].is_nan()).collect();
    idx.sort_by(|&a, &b| ps[a].total_cmp(&ps[b]));
    let m = idx.len();
    let mut out = vec![f64::NAN; ps.len()];
    let mut running = 0.0f64;
    for (rank, &i) in idx.iter().enumerate() {
        running = running.max(((m - rank) as f64 * ps[i]).min(1.0));
        out[i] = running;
    }
    out
}

/// Up to this many non-zero differences the signed-rank test is exact; beyond, the normal
/// approximation (whose error at that size is far below any p-value's use). The exact
/// distribution costs `n^3` additions: 6.4e7 at 400, a fraction of a second.
pub const WILCOXON_EXACT_MAX: usize = 400;

/// Wilcoxon's signed-rank test of the paired differences, two-sided.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wilcoxon {
    /// Non-zero finite differences (zeros dropped, Wilcoxon's convention).
    pub n: usize,
    /// Sum of the ranks of `|d|` over the positive differences (tied `|d|` share their mean
    /// rank).
    pub w_plus: f64,
    /// `P(|W+ - E| >= |w+ - E|)` under random signs; 1 when `n = 0`.
    pub p: f64,
    /// Whether `p` is exact (the sign-flip distribution of the observed ranks, ties included)
    /// or the normal approximation with the tie correction (`n > WILCOXON_EXACT_MAX`).
    pub exact: bool,
}

/// Wilcoxon's signed-rank test of `diffs` (finite values; zeros dropped; tied absolute values
/// get their mean rank, and the exact distribution is that of those ranks).
pub fn wilcoxon_signed_rank(diffs: &[f64]) -> Wilcoxon {
    let mut d: Vec<f64> = finite(diffs).into_iter().filter(|x| *x != 0.0).collect();
    let n = d.len();
    if n == 0 {
        return Wilcoxon {
            n,
            w_plus: 0.0,
            p: 1.0,
            exact: true,
        };
    }
    d.sort_by(|a, b| a.abs().total_cmp(&b.abs()));
    // Doubled ranks: a tie group over positions i..j (0-based) has mean rank (i + j + 2) / 2,
    // an integer when doubled.
    let mut r2 = vec![0usize; n];
    let mut tie_term = 0.0;
    let mut i = 0;
    while i < n {
        let mut j = i;
        while j + 1 < n && d[j + 1].abs() == d[i].abs() {
            j += 1;
        }
        for r in &mut r2[i..=j] {
            *r = i + j + 2;
        }
        let t = (j - i + 1) as f64;
        tie_term += t * t * t - t;
        i = j + 1;
    }
    let w2: usize = (0..n).filter(|&k| d[k] > 0.0).map(|k| r2[k]).sum();
    let total2: usize = r2.iter().sum();
    let w_plus = w2 as f64 / 2.0;
    if n <= WILCOXON_EXACT_MAX {
        // prob[s]: probability that the doubled positive rank sum is s under random signs.
        let mut prob = vec![0.0f64; total2 + 1];
        prob[0] = 1.0;
        let mut reach = 0;
        for &r in &r2 {
            reach += r;
            for s in (0..=reach).rev() {
                let with = if s >= r { prob[s - r] } else { 0.0 };
                prob[s] = 0.5 * (prob[s] + with);
            }
        }
        let dev = (2 * w2).abs_diff(total2);
        let p: f64 = (0..=total2)
            .filter(|&s| (2 * s).abs_diff(total2) >= dev)
            .map(|s| prob[s])
            .sum();
        return Wilcoxon {
            n,
            w_plus,
            p: p.min(1.0),
            exact: true,
        };
    }
    let nf = n as f64;
    let mu = nf * (nf + 1.0) / 4.0;
    let var = nf * (nf + 1.0) * (2.0 * nf + 1.0) / 24.0 - tie_term / 48.0;
    let z = ((w_plus - mu).abs() - 0.5).max(0.0) / var.sqrt();
    let p = Normal::new(0.0, 1.0)
        .map(|nd| (2.0 * nd.sf(z)).min(1.0))
        .unwrap_or(f64::NAN);
    Wilcoxon {
        n,
        w_plus,
        p,
        exact: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_values_are_left_out_everywhere() {
        let xs = [1.0, 2.0, 3.0, f64::NAN, f64::INFINITY];
        assert_eq!(mean(&xs), 2.0);
        assert_eq!(std_dev(&xs), 1.0);
        assert_eq!(percentile(&xs, 100.0), 3.0);
        assert!(mean(&[f64::NAN]).is_nan() && std_dev(&[1.0]).is_nan());
        let s = Summary::of(&xs);
        assert_eq!((s.n, s.mean, s.std), (3, 2.0, 1.0));
        // t(0.975, 2) in closed form, (2p - 1) / sqrt(2p(1 - p)) = 4.30265... (tables: 4.303).
        let half = 0.95 / (2.0 * 0.975 * 0.025f64).sqrt() / 3f64.sqrt();
        assert!((s.ci95_hi - 2.0 - half).abs() < 1e-9 && (2.0 - s.ci95_lo - half).abs() < 1e-9);
        assert!(Summary::of(&[1.0]).ci95_lo.is_nan());
    }

    #[test]
    fn t_quantiles_match_the_tables() {
        for (df, t) in [(1, 12.706), (10, 2.228), (30, 2.042), (120, 1.980)] {
            assert!((t_quantile(0.975, df) - t).abs() < 5e-4, "df {df}");
        }
        assert!(t_quantile(0.975, 0).is_nan());
        // df = 2 in closed form: (2p - 1) / sqrt(2p(1 - p)).
        let closed = 0.95 / (2.0 * 0.975 * 0.025f64).sqrt();
        assert!((t_quantile(0.975, 2) - closed).abs() < 1e-12);
    }

    #[test]
    fn percentiles_and_quantiles() {
        let v = [5.0, 1.0, 4.0, 2.0, 3.0];
        assert_eq!(percentile(&v, 50.0), 3.0);
        assert_eq!(percentile(&v, 99.0), 5.0);
        assert_eq!(quantile_sorted(&[1.0, 2.0, 3.0, 4.0], 0.5), 2.5);
        assert_eq!(quantile_sorted(&[1.0, 2.0], 1.0), 2.0);
    }

    #[test]
    fn bootstrap_is_seeded_and_covers_the_mean() {
        let b = Bootstrap::default();
        let xs: Vec<f64> = (0..20).map(|i| (i as f64 * 0.37).sin()).collect();
        let (lo, hi) = b.mean_ci(&xs);
        assert_eq!((lo, hi), b.mean_ci(&xs));
        assert!(lo < mean(&xs) && mean(&xs) < hi);
        let other = Bootstrap { seed: 1, ..b }.mean_ci(&xs);
        assert_ne!((lo, hi), other);
        assert!(b.mean_ci(&[1.0]).0.is_nan());
        let (dl, dh) = b.diff_ci(&xs, &xs.iter().map(|x| x + 10.0).collect::<Vec<_>>());
        assert!(dl < 10.0 && 10.0 < dh);
    }

    #[test]
    fn expanded_levels() {
        assert!((expanded_level(1_000_000) - 0.025).abs() < 1e-4);
        assert!(expanded_level(3) < 1e-6 && expanded_level(1).is_nan());
        assert!(expanded_level(5) < expanded_level(10) && expanded_level(10) < 0.025);
    }

    /// Normal values from ChaCha8 (Box-Muller), for the simulations below.
    fn normals(rng: &mut ChaCha8Rng, n: usize) -> Vec<f64> {
        (0..n)
            .map(|_| {
                let (u, v): (f64, f64) = (rng.gen_range(1e-12..1.0), rng.gen());
                (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
            })
            .collect()
    }

    #[test]
    fn the_interval_covers_and_widens_as_seeds_are_dropped() {
        // 400 data sets of 10 standard normal values: the interval of the mean covers 0 about
        // 95% of the time (a binomial standard error of 1.1%: 0.91 to 0.99 is within 3.6 of
        // them), and the interval of the first 5 values is wider on average.
        let b = Bootstrap {
            resamples: 2_000,
            seed: 3,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(42);
        let (mut covered, mut w10, mut w5) = (0, 0.0, 0.0);
        let sets = 400;
        for _ in 0..sets {
            let x = normals(&mut rng, 10);
            let (lo, hi) = b.mean_ci(&x);
            covered += usize::from(lo <= 0.0 && 0.0 <= hi);
            w10 += hi - lo;
            let (lo5, hi5) = b.mean_ci(&x[..5]);
            w5 += hi5 - lo5;
        }
        let coverage = covered as f64 / sets as f64;
        assert!((0.91..=0.99).contains(&coverage), "coverage {coverage}");
        assert!(
            w5 > 1.2 * w10,
            "mean widths: 5 values {w5}, 10 values {w10}"
        );
    }

    #[test]
    fn sign_test_is_exact() {
        // 6 of 7 non-zero differences positive: 2 (1 + 7) / 2^7 = 0.125.
        let t = sign_test(&[1.5, -0.5, 2.0, 3.0, 0.0, 4.0, 5.0, 6.0]);
        assert_eq!((t.n, t.positive), (7, 6));
        assert!((t.p - 0.125).abs() < 1e-12, "{}", t.p);
        assert!((sign_test(&[1.0; 10]).p - 2.0 / 1024.0).abs() < 1e-12);
        assert_eq!(sign_test(&[0.0, 0.0]).p, 1.0);
        // Never below the attainable floor, and exactly 1 where it is 1.
        assert_eq!(sign_test(&[-0.5]).p, 1.0);
        assert_eq!(sign_test(&[1.0, -1.0]).p, 1.0);
        let many: Vec<f64> = (0..200)
            .map(|i| if i % 3 == 0 { -1.0 } else { 1.0 })
            .collect();
        let p = sign_test(&many).p;
        let b = Binomial::new(0.5, 200).unwrap();
        assert!((p - 2.0 * b.cdf(67)).abs() < 1e-12, "{p}");
    }

    #[test]
    fn wilson_intervals_match_the_tables() {
        // Reference values (Newcombe 1998, Table I): 0/10 -> [0, 0.2775], 10/10 -> [0.7225, 1],
        // 81/263 -> [0.2553, 0.3662].
        for (k, n, lo, hi) in [
            (0, 10, 0.0, 0.2775),
            (10, 10, 0.7225, 1.0),
            (81, 263, 0.2553, 0.3662),
        ] {
            let (a, b) = wilson_interval(k, n);
            assert!(
                (a - lo).abs() < 1e-4 && (b - hi).abs() < 1e-4,
                "{k}/{n}: {a} {b}"
            );
        }
        assert!(wilson_interval(0, 0).0.is_nan());
    }

    #[test]
    fn medians() {
        assert_eq!(median(&[3.0, 1.0, 16.0, f64::NAN, 2.0]), 2.5);
        assert_eq!(median(&[16.0, 5.0, 16.0]), 16.0);
        assert!(median(&[f64::NAN]).is_nan());
    }

    #[test]
    fn smallest_attainable_p_is_the_tests_floor() {
        assert_eq!(min_two_sided_p(5), 0.0625);
        assert_eq!(min_two_sided_p(10), 2.0 / 1024.0);
        assert_eq!((min_two_sided_p(0), min_two_sided_p(1)), (1.0, 1.0));
        // Both exact tests reach it when every difference has one sign, and not below.
        let d = [0.5, 1.0, 2.0, 3.0, 4.0];
        assert_eq!(wilcoxon_signed_rank(&d).p, min_two_sided_p(5));
        assert_eq!(sign_test(&d).p, min_two_sided_p(5));
        // Ties do not lower it.
        assert_eq!(wilcoxon_signed_rank(&[1.0; 5]).p, min_two_sided_p(5));
    }

    #[test]
    fn holm_adjusts_step_down() {
        // m = 4: sorted 0.01, 0.02, 0.03, 0.5 -> 0.04, max(0.04, 0.06), max(0.06, 0.06), 0.5.
        let a = holm(&[0.03, 0.01, f64::NAN, 0.5, 0.02]);
        let want = [0.06, 0.04, f64::NAN, 0.5, 0.06];
        for (x, w) in a.iter().zip(want) {
            assert!((x - w).abs() < 1e-12 || (x.is_nan() && w.is_nan()), "{a:?}");
        }
        assert_eq!(holm(&[0.6, 0.7]), vec![1.0, 1.0]);
        assert_eq!(holm(&[0.2]), vec![0.2]);
    }

    #[test]
    fn signed_rank_test_is_exact() {
        // Ranks 1..7, the negative one has rank 1: P(W- <= 1) = 2 / 128, two-sided 4 / 128.
        let w = wilcoxon_signed_rank(&[1.5, -0.5, 2.0, 3.0, 0.0, 4.0, 5.0, 6.0]);
        assert_eq!((w.n, w.w_plus, w.exact), (7, 27.0, true));
        assert!((w.p - 4.0 / 128.0).abs() < 1e-12, "{}", w.p);
        // Ties: |d| = 1, 1, 2 -> ranks 1.5, 1.5, 3; w+ = 4.5 (d = -1, 1, 2). The doubled sums
        // over the 8 sign patterns are 0, 3, 3, 6, 6, 9, 9, 12, centred on 6: |2s - 12| >= 6
        // for s in {0, 3, 9, 12} (doubled), i.e. 6 of 8 patterns -> p = 0.75.
        let w = wilcoxon_signed_rank(&[-1.0, 1.0, 2.0]);
        assert_eq!(w.w_plus, 4.5);
        assert!((w.p - 0.75).abs() < 1e-12, "{}", w.p);
        let big: Vec<f64> = (1..=500).map(|i| i as f64).collect();
        let w = wilcoxon_signed_rank(&big);
        assert!(!w.exact && w.p < 1e-50);
    }
}

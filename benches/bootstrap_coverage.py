"""Coverage and width of 95% intervals of a mean over few seeds (docs/results/2026-12-17-compare.md).

For n standard normal values, 2000 data sets each: the plain percentile bootstrap, the expanded
percentile bootstrap that `compare` uses (Hesterberg 2015: the percentile interval at the levels
Phi(-sqrt(n/(n-1)) t(0.975, n-1)) and its complement), and the Student-t interval. 2000
resamples per interval. Run: python3 benches/bootstrap_coverage.py (numpy, scipy).
"""
import numpy as np
from scipy.stats import norm, t

rng = np.random.default_rng(1)
B, SETS = 2000, 2000
print("n  percentile: coverage width | expanded: coverage width | t: coverage width")
for n in [2, 3, 5, 10, 20]:
    q = norm.cdf(-np.sqrt(n / (n - 1)) * t.ppf(0.975, n - 1))
    cov = np.zeros(3)
    width = np.zeros(3)
    for _ in range(SETS):
        x = rng.standard_normal(n)
        means = x[rng.integers(0, n, (B, n))].mean(axis=1)
        for k, (lo, hi) in enumerate(
            [
                np.quantile(means, [0.025, 0.975]),
                np.quantile(means, [q, 1 - q]),
                x.mean() + np.array([-1, 1]) * t.ppf(0.975, n - 1) * x.std(ddof=1) / np.sqrt(n),
            ]
        ):
            cov[k] += lo <= 0 <= hi
            width[k] += hi - lo
    cov, width = cov / SETS, width / SETS
    print(f"{n:2d} {cov[0]:.3f} {width[0]:.2f} | {cov[1]:.3f} {width[1]:.2f} | {cov[2]:.3f} {width[2]:.2f}")

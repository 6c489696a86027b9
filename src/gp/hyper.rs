//! Hyperparameters, their log-space vector, the data-scaled start and the bounds.

use serde::{Deserialize, Serialize};

/// The GP's hyperparameters `Theta = (sf, sn, lambda_1..lambda_D)` ([Paper] Eq. 4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hyperparams {
    /// `sf`: prior variance of the latent function, not squared (output units squared).
    pub signal_var: f64,
    /// `sn`: noise standard deviation (output units); `sn^2` is added to the diagonal.
    pub noise_std: f64,
    /// `lambda_j = 1 / l_j^2` per input (1 / input unit squared).
    pub inv_sq_lengthscales: Vec<f64>,
}

impl Hyperparams {
    /// `[ln sf, ln sn, ln lambda_1, ..]`, the space the optimiser works in.
    pub fn to_log(&self) -> Vec<f64> {
        let mut v = Vec::with_capacity(2 + self.inv_sq_lengthscales.len());
        v.push(self.signal_var.ln());
        v.push(self.noise_std.ln());
        v.extend(self.inv_sq_lengthscales.iter().map(|l| l.ln()));
        v
    }

    /// Inverse of [`Hyperparams::to_log`].
    pub fn from_log(v: &[f64]) -> Self {
        Hyperparams {
            signal_var: v[0].exp(),
            noise_std: v[1].exp(),
            inv_sq_lengthscales: v[2..].iter().map(|l| l.exp()).collect(),
        }
    }

    /// The start of a fit from the data's own scales (see [`DataScales`]): `sf = m2(y)`,
    /// `sn^2 = noise_frac * m2(y)`, `lambda_j = 1 / spread_j^2`.
    pub fn data_scaled(scales: &DataScales, noise_frac: f64) -> Self {
        Hyperparams {
            signal_var: scales.y_m2,
            noise_std: (noise_frac * scales.y_m2).sqrt(),
            inv_sq_lengthscales: scales.x_spread.iter().map(|s| 1.0 / (s * s)).collect(),
        }
    }

    /// True if every value is finite and positive.
    pub fn is_valid(&self) -> bool {
        self.first_invalid().is_none()
    }

    /// The first value that is not finite and positive, by name and value
    /// (`inv_sq_lengthscales[0] = -1`), or `None` when every value is.
    pub fn first_invalid(&self) -> Option<String> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if !ok(self.signal_var) {
            return Some(format!("signal_var = {}", self.signal_var));
        }
        if !ok(self.noise_std) {
            return Some(format!("noise_std = {}", self.noise_std));
        }
        self.inv_sq_lengthscales
            .iter()
            .position(|&l| !ok(l))
            .map(|j| format!("inv_sq_lengthscales[{j}] = {}", self.inv_sq_lengthscales[j]))
    }
}

/// The scales of a training set that starts and bounds a fit.
#[derive(Debug, Clone, PartialEq)]
pub struct DataScales {
    /// Second moment of the targets `mean(y^2)` (the zero-mean prior's variance); 1 if it is 0.
    pub y_m2: f64,
    /// Standard deviation of each input over the training set; 1 for a constant input.
    pub x_spread: Vec<f64>,
}

impl DataScales {
    /// Scales of the rows of `x` (row-major `n x d`) and targets `y`.
    pub fn of(x: &[f64], d: usize, y: &[f64]) -> Self {
        let n = y.len();
        let y_m2 = if n == 0 {
            0.0
        } else {
            y.iter().map(|v| v * v).sum::<f64>() / n as f64
        };
        let y_m2 = if y_m2 > 0.0 && y_m2.is_finite() {
            y_m2
        } else {
            1.0
        };
        let x_spread = (0..d)
            .map(|j| {
                if n < 2 {
                    return 1.0;
                }
                let mean = (0..n).map(|i| x[i * d + j]).sum::<f64>() / n as f64;
                let var = (0..n).map(|i| (x[i * d + j] - mean).powi(2)).sum::<f64>() / n as f64;
                let s = var.sqrt();
                if s > 0.0 && s.is_finite() {
                    s
                } else {
                    1.0
                }
            })
            .collect();
        DataScales { y_m2, x_spread }
    }
}

/// Bounds on the hyperparameters during training, **relative to the data's scales** (so they
/// hold for an output in radians per period and one in radians per second alike).
///
/// With `m2 = mean(y^2)` and `spread_j` the standard deviation of input `j`:
/// - `sf / m2` in `[signal_var_rel_min, signal_var_rel_max]` (default `[1e-4, 1e4]`);
/// - `sn^2 / m2` in `[noise_var_rel_min, noise_var_rel_max]` (default `[1e-10, 10]`): the lower
///   end is the noise floor that keeps `K` well conditioned;
/// - `l_j / spread_j` in `[lengthscale_rel_min, lengthscale_rel_max]` (default `[1e-2, 1e6]`),
///   i.e. `lambda_j spread_j^2` in `[1e-12, 1e4]`. A long upper end lets an irrelevant input's
///   length scale run away (that is how relevance determination sees it); an upper end of 1e4
///   caps real optima at N = 400 by up to 1.1 nats (scikit-learn's put irrelevant inputs near
///   1e-11).
///
/// The optimiser works on the log-parameters clamped into these bounds; a component at a bound
/// whose gradient points outwards gets gradient 0, so Rprop leaves it there.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HyperBounds {
    /// Lower bound of `sf / mean(y^2)` (default: 1e-4).
    pub signal_var_rel_min: f64,
    /// Upper bound of `sf / mean(y^2)` (default: 1e4).
    pub signal_var_rel_max: f64,
    /// Lower bound of `sn^2 / mean(y^2)` (default: 1e-10).
    pub noise_var_rel_min: f64,
    /// Upper bound of `sn^2 / mean(y^2)` (default: 10).
    pub noise_var_rel_max: f64,
    /// Lower bound of `l_j / spread_j` (default: 1e-2).
    pub lengthscale_rel_min: f64,
    /// Upper bound of `l_j / spread_j` (default: 1e6).
    pub lengthscale_rel_max: f64,
    /// An absolute upper bound on the noise standard deviation `sn`, in the targets' units
    /// (default: none). The forward model sets it per output from the loop's resolution
    /// (`agent.learn_threshold = "task"`): a sample learned because its error exceeded the
    /// threshold must be fitted to within it. Below the relative floor it yields to the floor.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_std_max_abs: Option<f64>,
}

impl Default for HyperBounds {
    fn default() -> Self {
        HyperBounds {
            signal_var_rel_min: 1e-4,
            signal_var_rel_max: 1e4,
            noise_var_rel_min: 1e-10,
            noise_var_rel_max: 10.0,
            lengthscale_rel_min: 1e-2,
            lengthscale_rel_max: 1e6,
            noise_std_max_abs: None,
        }
    }
}

impl HyperBounds {
    /// Log-space `(lower, upper)` vectors for `[ln sf, ln sn, ln lambda_j..]`.
    pub fn log_bounds(&self, s: &DataScales) -> (Vec<f64>, Vec<f64>) {
        let m2 = s.y_m2.ln();
        let mut lo = vec![
            m2 + self.signal_var_rel_min.ln(),
            0.5 * (m2 + self.noise_var_rel_min.ln()),
        ];
        let mut sn_hi = 0.5 * (m2 + self.noise_var_rel_max.ln());
        if let Some(cap) = self.noise_std_max_abs {
            sn_hi = sn_hi.min(cap.ln()).max(lo[1]);
        }
        let mut hi = vec![m2 + self.signal_var_rel_max.ln(), sn_hi];
        for sp in &s.x_spread {
            // lambda = 1 / l^2, l = r * spread  =>  ln lambda = -2 ln r - 2 ln spread
            lo.push(-2.0 * (self.lengthscale_rel_max.ln() + sp.ln()));
            hi.push(-2.0 * (self.lengthscale_rel_min.ln() + sp.ln()));
        }
        (lo, hi)
    }

    /// Checks that every bound is positive, finite and ordered; the error names the field.
    pub fn validate(&self) -> Result<(), super::GpError> {
        // Keys relative to the settings that hold these bounds (`bounds.<field>`).
        let pairs = [
            (
                ["bounds.signal_var_rel_min", "bounds.signal_var_rel_max"],
                self.signal_var_rel_min,
                self.signal_var_rel_max,
            ),
            (
                ["bounds.noise_var_rel_min", "bounds.noise_var_rel_max"],
                self.noise_var_rel_min,
                self.noise_var_rel_max,
            ),
            (
                ["bounds.lengthscale_rel_min", "bounds.lengthscale_rel_max"],
                self.lengthscale_rel_min,
                self.lengthscale_rel_max,
            ),
        ];
        if let Some(c) = self.noise_std_max_abs {
            if !(c.is_finite() && c > 0.0) {
                return Err(super::GpError::InvalidConfig {
                    key: "noise_std_max_abs",
                    reason: format!("{c} must be finite and > 0 (the targets' units)"),
                });
            }
        }
        for ([min_key, max_key], lo, hi) in pairs {
            if !(lo > 0.0 && hi >= lo && hi.is_finite()) {
                return Err(super::GpError::InvalidConfig {
                    key: if lo > 0.0 && lo.is_finite() {
                        max_key
                    } else {
                        min_key
                    },
                    reason: format!(
                        "bounds [{lo}, {hi}] must be positive, finite and ordered (min <= max)"
                    ),
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_round_trip() {
        let h = Hyperparams {
            signal_var: 2.0,
            noise_std: 0.1,
            inv_sq_lengthscales: vec![0.5, 3.0],
        };
        let back = Hyperparams::from_log(&h.to_log());
        assert!((back.signal_var - 2.0).abs() < 1e-14 && (back.noise_std - 0.1).abs() < 1e-15);
        assert!((back.inv_sq_lengthscales[1] - 3.0).abs() < 1e-14);
    }

    #[test]
    fn data_scaled_start_and_bounds_contain_it() {
        let x = [0.0, 10.0, 1.0, 20.0, 2.0, 30.0];
        let y = [0.1, -0.2, 0.3];
        let s = DataScales::of(&x, 2, &y);
        assert!((s.x_spread[1] / s.x_spread[0] - 10.0).abs() < 1e-12);
        let h = Hyperparams::data_scaled(&s, 0.01);
        assert!((h.signal_var - (0.01 + 0.04 + 0.09) / 3.0).abs() < 1e-15);
        let (lo, hi) = HyperBounds::default().log_bounds(&s);
        for (v, (l, u)) in h.to_log().iter().zip(lo.iter().zip(&hi)) {
            assert!(l < v && v < u);
        }
        assert!(HyperBounds {
            noise_var_rel_min: 0.0,
            ..Default::default()
        }
        .validate()
        .is_err());
    }
}

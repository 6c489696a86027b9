//! The relevance measure of relevance determination ([Paper] Sec. III-A.2): a scale-free
//! sensitivity of a GP's posterior mean to each input. It lives in `gp` because it is a function
//! of an [`ExactGp`] alone: the fit's polish start uses it, and so does the forward model's
//! pruning (`model::relevance` re-exports it).
//!
//! **Deviation from [Paper]:** the paper drops input `j` when its `lambda_j` is small. A raw
//! `lambda_j` depends on the input's units, and, worse, a small `lambda_j` (a long length scale)
//! is also what an input with a *linear* effect gets: the change of a position over one control
//! period is nearly linear in the velocity, so a `lambda` rule drops exactly the input that
//! matters most (test `lambda_rule_would_drop_a_linear_input_but_sensitivity_keeps_it`).
//!
//! We judge relevance by the **sensitivity of the posterior mean along each input over the
//! training inputs, times the input's spread**:
//!
//! `r_j = spread_j * sqrt(mean_i (dmu/dx_j (X_i))^2)`, `weight_j = r_j / max_k r_k`,
//!
//! with `dmu/dx_j` from [Paper] Eq. 5. `r_j` is the RMS change of the prediction when input `j`
//! moves by one standard deviation, in the output's units; normalising by the largest makes it
//! unitless and scale-free (rescaling an input rescales its gradient inversely). A linear effect
//! `y = c x_j` has `dmu/dx_j ~ c` everywhere, so `r_j = |c| spread_j` is large however long its
//! length scale; an input the output does not depend on gets a vanishing gradient (its `lambda_j`
//! goes to its lower bound, and Eq. 5 is proportional to `lambda_j`). Inputs with
//! `weight_j < relevance_threshold` are dropped.

use super::{DataScales, ExactGp};

/// Relevance weights of the `d` inputs of a GP: `weight_j = r_j / max r` (see the module doc).
/// `x` is the row-major `n x d` matrix of the points to average over (the training inputs).
/// All zeros if the mean is flat.
pub fn sensitivity_weights(gp: &ExactGp, x: &[f64], n: usize) -> Vec<f64> {
    let d = gp.dim();
    let mut sum_sq = vec![0.0; d];
    let mut g = vec![0.0; d];
    for i in 0..n {
        gp.mean_grad(&x[i * d..(i + 1) * d], &mut g);
        for j in 0..d {
            sum_sq[j] += g[j] * g[j];
        }
    }
    let scales = DataScales::of(x, d, &vec![0.0; n]);
    let r: Vec<f64> = (0..d)
        .map(|j| scales.x_spread[j] * (sum_sq[j] / n.max(1) as f64).sqrt())
        .collect();
    let max = r.iter().cloned().fold(0.0, f64::max);
    if max > 0.0 && max.is_finite() {
        r.iter().map(|v| v / max).collect()
    } else {
        vec![0.0; d]
    }
}

/// The paper's measure, for comparison: `lambda_j spread_j^2` normalised to a maximum of 1
/// (scale-free, but blind to linear effects).
pub fn lambda_weights(gp: &ExactGp, x: &[f64], n: usize) -> Vec<f64> {
    let d = gp.dim();
    let scales = DataScales::of(x, d, &vec![0.0; n]);
    let r: Vec<f64> = (0..d)
        .map(|j| gp.inv_sq_lengthscales()[j] * scales.x_spread[j].powi(2))
        .collect();
    let max = r.iter().cloned().fold(0.0, f64::max);
    r.iter().map(|v| v / max).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gp::GpFitConfig;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn lambda_rule_would_drop_a_linear_input_but_sensitivity_keeps_it() {
        // y = 0.05 x0 (linear, like dq = qdot dt) + sin(3 x1) (curved); x2 irrelevant
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let x: Vec<Vec<f64>> = (0..60)
            .map(|_| (0..3).map(|_| rng.gen_range(-2.0..2.0)).collect())
            .collect();
        let y: Vec<f64> = x.iter().map(|r| 0.3 * r[0] + (3.0 * r[1]).sin()).collect();
        let (gp, _) = ExactGp::fit(&x, &y, &GpFitConfig::default()).unwrap();
        let flat: Vec<f64> = x.concat();
        let s = sensitivity_weights(&gp, &flat, 60);
        let l = lambda_weights(&gp, &flat, 60);
        assert!(s[0] > 0.05, "linear input kept by sensitivity: {s:?}");
        assert!(s[2] < 0.01, "irrelevant input dropped: {s:?}");
        assert!(
            l[0] < 0.01,
            "a lambda rule would have dropped the linear input: {l:?}"
        );
    }

    #[test]
    fn weights_are_scale_free() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let x: Vec<Vec<f64>> = (0..40)
            .map(|_| (0..2).map(|_| rng.gen_range(-1.0..1.0)).collect())
            .collect();
        let y: Vec<f64> = x.iter().map(|r| r[0] + 0.5 * r[1] * r[1]).collect();
        let (gp, _) = ExactGp::fit(&x, &y, &GpFitConfig::default()).unwrap();
        let w = sensitivity_weights(&gp, &x.concat(), 40);
        // the same data with input 1 in other units (x 100)
        let x2: Vec<Vec<f64>> = x.iter().map(|r| vec![r[0], 100.0 * r[1]]).collect();
        let (gp2, _) = ExactGp::fit(&x2, &y, &GpFitConfig::default()).unwrap();
        let w2 = sensitivity_weights(&gp2, &x2.concat(), 40);
        for j in 0..2 {
            assert!((w[j] - w2[j]).abs() < 0.05, "{w:?} vs {w2:?}");
        }
    }
}

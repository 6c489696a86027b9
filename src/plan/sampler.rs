//! The informed sampler of [Paper] Sec. III-C / IV-F: states inside an ellipsoid spanned by the
//! start and the goal, denser near the goal.
//!
//! All geometry happens in the planner's metric space `z = sqrt(w) ⊙ S` (`w` the diagonal of the
//! action cost's `W`, so the metric is the one steering minimises; see [`super::Metric`]). There
//! the ellipsoid has its major axis from `z_start` to `z_goal` (the two states are its vertices),
//! semi-axis `a = max(L / 2, min_semi_axis)` along it and `b = max(minor_ratio * L / 2,
//! min_semi_axis)` across it (`L = |z_goal - z_start|`). A sample is drawn as:
//!
//! 1. with probability `goal_bias`, the goal itself;
//! 2. otherwise an axial coordinate `t = 1 - (1 - U)^goal_density` (`U` uniform on [0, 1]; `t = 0`
//!    is the start, `t = 1` the goal; `goal_density = 1` is uniform along the axis, larger values
//!    pile samples up near the goal, density ∝ `(1 - t)^(1/goal_density - 1)`), and a lateral
//!    offset uniform in the (d-1)-ball of the ellipsoid's cross-section at `t`.

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// Parameters of the sampler (a view of [`super::RrtStarConfig`]).
#[derive(Debug, Clone, Copy)]
pub struct SamplerParams {
    /// Probability of sampling the goal itself.
    pub goal_bias: f64,
    /// Exponent that concentrates samples near the goal (1 = uniform along the axis).
    pub goal_density: f64,
    /// Cross semi-axes as a multiple of the axial semi-axis.
    pub minor_ratio: f64,
    /// Smallest semi-axis, metric units.
    pub min_semi_axis: f64,
}

/// An ellipsoid sampler between two states.
#[derive(Debug, Clone)]
pub struct EllipsoidSampler {
    p: SamplerParams,
    sqrt_w: Vec<f64>,
    z_centre: Vec<f64>,
    /// Householder vector `v = e1 - axis` (zero when the axis is `e1`).
    house: Vec<f64>,
    house_norm2: f64,
    a: f64,
    b: f64,
    goal: Vec<f64>,
    scratch: Vec<f64>,
}

impl EllipsoidSampler {
    /// The sampler for `start -> goal` under metric weights `w` (all > 0).
    pub fn new(start: &[f64], goal: &[f64], w: &[f64], p: SamplerParams) -> Self {
        let d = start.len();
        let sqrt_w: Vec<f64> = w.iter().map(|x| x.sqrt()).collect();
        let z_start: Vec<f64> = start.iter().zip(&sqrt_w).map(|(x, s)| x * s).collect();
        let diff: Vec<f64> = (0..d).map(|i| (goal[i] - start[i]) * sqrt_w[i]).collect();
        let len = diff.iter().map(|x| x * x).sum::<f64>().sqrt();
        let mut axis = vec![0.0; d];
        if len > 1e-12 {
            axis.iter_mut().zip(&diff).for_each(|(a, x)| *a = x / len);
        } else if d > 0 {
            axis[0] = 1.0;
        }
        let mut house = axis.iter().map(|x| -x).collect::<Vec<f64>>();
        if d > 0 {
            house[0] += 1.0;
        }
        let house_norm2 = house.iter().map(|x| x * x).sum();
        let a = (0.5 * len).max(p.min_semi_axis);
        let b = (p.minor_ratio * 0.5 * len).max(p.min_semi_axis);
        let z_centre = (0..d).map(|i| z_start[i] + 0.5 * diff[i]).collect();
        Self {
            p,
            sqrt_w,
            z_centre,
            house,
            house_norm2,
            a,
            b,
            goal: goal.to_vec(),
            scratch: vec![0.0; d],
        }
    }

    /// Axial and cross semi-axes `(a, b)` in metric units.
    pub fn semi_axes(&self) -> (f64, f64) {
        (self.a, self.b)
    }

    /// Draws one state into `out`.
    pub fn sample(&mut self, rng: &mut impl Rng, out: &mut [f64]) {
        let d = out.len();
        if rng.gen::<f64>() < self.p.goal_bias {
            out.copy_from_slice(&self.goal);
            return;
        }
        let u: f64 = rng.gen();
        let t = 1.0 - (1.0 - u).powf(self.p.goal_density);
        let x1 = 2.0 * t - 1.0; // in [-1, 1], -1 at the start end
        let rho = (1.0 - x1 * x1).max(0.0).sqrt();
        // Canonical-frame point p = [a x1, b * lateral] with lateral uniform in the (d-1)-ball of radius rho.
        let p = &mut self.scratch;
        p[0] = self.a * x1;
        if d > 1 {
            let mut n2 = 0.0;
            for v in p[1..].iter_mut() {
                let g: f64 = StandardNormal.sample(rng);
                *v = g;
                n2 += g * g;
            }
            let r = rho * rng.gen::<f64>().powf(1.0 / (d - 1) as f64);
            let scale = if n2 > 0.0 {
                self.b * r / n2.sqrt()
            } else {
                0.0
            };
            p[1..].iter_mut().for_each(|v| *v *= scale);
        }
        // Rotate e1 onto the axis with the Householder reflection H = I - 2 v v^T / |v|^2.
        if self.house_norm2 > 1e-24 {
            let dot: f64 = p.iter().zip(&self.house).map(|(a, b)| a * b).sum();
            let f = 2.0 * dot / self.house_norm2;
            p.iter_mut().zip(&self.house).for_each(|(a, h)| *a -= f * h);
        }
        // Centre: the midpoint of start and goal.
        for i in 0..d {
            let z = self.z_centre[i] + p[i];
            out[i] = z / self.sqrt_w[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn params() -> SamplerParams {
        SamplerParams {
            goal_bias: 0.0,
            goal_density: 3.0,
            minor_ratio: 0.5,
            min_semi_axis: 0.01,
        }
    }

    #[test]
    fn samples_lie_in_the_ellipsoid_and_crowd_the_goal() {
        let w = [1.0, 1.0, 0.1, 0.1];
        let (start, goal) = ([0.0, 0.0, 0.0, 0.0], [0.6, -0.8, 0.0, 0.0]);
        let mut s = EllipsoidSampler::new(&start, &goal, &w, params());
        let (a, b) = s.semi_axes();
        assert!((a - 0.5).abs() < 1e-12 && (b - 0.25).abs() < 1e-12);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let mut x = [0.0; 4];
        let (mut near_goal, mut near_start) = (0, 0);
        for _ in 0..5000 {
            s.sample(&mut rng, &mut x);
            // Canonical coordinates.
            let z: Vec<f64> = x.iter().zip(&w).map(|(v, w)| v * w.sqrt()).collect();
            let c = [0.3, -0.4, 0.0, 0.0];
            let u = [0.6, -0.8, 0.0, 0.0];
            let along: f64 = (0..4).map(|i| (z[i] - c[i]) * u[i]).sum();
            let perp2: f64 = (0..4).map(|i| (z[i] - c[i] - along * u[i]).powi(2)).sum();
            assert!((along / a).powi(2) + perp2 / (b * b) <= 1.0 + 1e-9);
            if along > 0.25 {
                near_goal += 1;
            }
            if along < -0.25 {
                near_start += 1;
            }
        }
        assert!(
            near_goal > 3 * near_start,
            "goal {near_goal} vs start {near_start}"
        );
    }

    #[test]
    fn goal_bias_returns_the_goal_and_degenerate_axis_is_fine() {
        let w = [1.0, 0.1];
        let mut p = params();
        p.goal_bias = 1.0;
        let mut s = EllipsoidSampler::new(&[0.2, 0.0], &[0.2, 0.0], &w, p);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        let mut x = [0.0; 2];
        s.sample(&mut rng, &mut x);
        assert_eq!(x, [0.2, 0.0]);
        p.goal_bias = 0.0;
        let mut s = EllipsoidSampler::new(&[0.2, 0.0], &[0.2, 0.0], &w, p);
        for _ in 0..100 {
            s.sample(&mut rng, &mut x);
            assert!(x.iter().all(|v| v.is_finite()));
            assert!((x[0] - 0.2).abs() <= 0.01 + 1e-12);
        }
    }
}

//! The bounded-action reparametrisation of [Paper] Eq. (7).
//!
//! Each action dimension `a_j` lives in a box `[lo_j, hi_j]`; the optimiser works on an unbounded
//! parameter `s_j` with
//!
//! ```text
//! a_j = c_j + h_j (1 - e^-s_j) / (1 + e^-s_j) = c_j + h_j tanh(s_j / 2),
//! c_j = (lo_j + hi_j) / 2,  h_j = (hi_j - lo_j) / 2,
//! da_j/ds_j = 2 h_j e^-s_j / (1 + e^-s_j)^2 = (h_j / 2) (1 - tanh^2(s_j / 2)).
//! ```
//!
//! For symmetric bounds `[-gamma_j, gamma_j]` this is exactly Eq. (7) (`c_j = 0`, `h_j = gamma_j`).
//! **Deviation from [Paper]:** asymmetric boxes are allowed (an MJCF control range need not be
//! symmetric); the paper assumes symmetric ones. Checked by `squash_stays_in_bounds` and
//! `squash_derivative_matches_central_diff`.

/// The squash of one action dimension onto `[lo, hi]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Squash {
    /// Centre of the box, `(lo + hi) / 2`.
    pub centre: f64,
    /// Half-width of the box, `(hi - lo) / 2` (`gamma_j` of Eq. 7 for symmetric bounds).
    pub half_width: f64,
    /// Lower bound (the result is clamped to `[lo, hi]` against rounding).
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

/// Largest `|s|` produced by [`Squash::inverse`]: `tanh(s/2)` is `1 - 4.5e-5` there, so the
/// inverse of a bound is a finite parameter with a usable gradient.
pub const S_MAX: f64 = 20.0;

impl Squash {
    /// The squash onto `[lo, hi]` (`lo <= hi`; `lo == hi` pins the action).
    pub fn new(lo: f64, hi: f64) -> Self {
        Self {
            centre: 0.5 * (lo + hi),
            half_width: 0.5 * (hi - lo),
            lo,
            hi,
        }
    }

    /// [Paper] Eq. (7): the action for the unbounded parameter `s`.
    #[inline]
    pub fn apply(&self, s: f64) -> f64 {
        // (1 - e^-s) / (1 + e^-s) == tanh(s / 2), numerically stable for any s.
        // The clamp only removes rounding (c + h * 1.0 can exceed hi by an ulp).
        (self.centre + self.half_width * (0.5 * s).tanh()).clamp(self.lo, self.hi)
    }

    /// `da/ds` at `s` (the last factor of [Paper] Eq. 8).
    #[inline]
    pub fn derivative(&self, s: f64) -> f64 {
        let t = (0.5 * s).tanh();
        0.5 * self.half_width * (1.0 - t * t)
    }

    /// The parameter whose action is `a`, clamped to `[-S_MAX, S_MAX]` (so the bounds themselves,
    /// and actions outside the box, map to finite parameters).
    pub fn inverse(&self, a: f64) -> f64 {
        if self.half_width <= 0.0 {
            return 0.0;
        }
        let u = ((a - self.centre) / self.half_width).clamp(-1.0, 1.0);
        // s = 2 atanh(u); clamp before atanh to stay finite at u = +-1.
        let lim = (0.5 * S_MAX).tanh();
        (2.0 * u.clamp(-lim, lim).atanh()).clamp(-S_MAX, S_MAX)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn squash_stays_in_bounds(lo in -10.0f64..10.0, w in 0.0f64..20.0, s in -60.0f64..60.0) {
            let sq = Squash::new(lo, lo + w);
            let a = sq.apply(s);
            prop_assert!(a >= lo && a <= lo + w, "a = {a} outside [{lo}, {}]", lo + w);
            prop_assert!(sq.derivative(s) >= 0.0);
        }

        #[test]
        fn squash_derivative_matches_central_diff(lo in -10.0f64..0.0, w in 0.1f64..20.0, s in -8.0f64..8.0) {
            let sq = Squash::new(lo, lo + w);
            let h = 1e-5;
            let fd = (sq.apply(s + h) - sq.apply(s - h)) / (2.0 * h);
            let an = sq.derivative(s);
            prop_assert!((fd - an).abs() <= 1e-6 * (1.0 + an.abs()), "fd {fd} vs analytic {an}");
        }

        #[test]
        fn squash_inverse_roundtrips(lo in -10.0f64..0.0, w in 0.1f64..20.0, u in 0.001f64..0.999) {
            let sq = Squash::new(lo, lo + w);
            let a = lo + u * w;
            let back = sq.apply(sq.inverse(a));
            prop_assert!((back - a).abs() <= 1e-9 * (1.0 + a.abs()));
        }

        #[test]
        fn squash_is_strictly_monotone(s in -15.0f64..15.0, ds in 0.01f64..2.0) {
            let sq = Squash::new(-3.0, 7.0);
            prop_assert!(sq.apply(s + ds) > sq.apply(s));
        }
    }

    #[test]
    fn symmetric_bounds_are_eq7() {
        let gamma: f64 = 7.0;
        let sq = Squash::new(-gamma, gamma);
        for &s in &[-3.0f64, -0.5, 0.0, 0.2, 4.0] {
            let eq7 = gamma * (1.0 - (-s).exp()) / (1.0 + (-s).exp());
            assert!((sq.apply(s) - eq7).abs() < 1e-12);
            let d8 = 2.0 * gamma * (-s).exp() / (1.0 + (-s).exp()).powi(2);
            assert!((sq.derivative(s) - d8).abs() < 1e-12);
        }
    }

    #[test]
    fn inverse_of_bounds_is_finite() {
        let sq = Squash::new(-3.0, 3.0);
        assert!(sq.inverse(3.0).is_finite() && sq.inverse(3.0) > 10.0);
        assert!(sq.inverse(-30.0).is_finite() && sq.inverse(-30.0) < -10.0);
        assert_eq!(Squash::new(1.0, 1.0).inverse(1.0), 0.0);
    }
}

//! `exp` over a slice, written so the compiler vectorises it (4 lanes with AVX2).
//!
//! The GP's prediction loops spend most of their time in one `exp` per training sample; the
//! libm call is scalar and opaque to the vectoriser. This is the textbook method: range
//! reduction `x = n ln2 + r` with `|r| <= ln2 / 2` (Cody-Waite two-constant `ln2` so `r` is exact),
//! the degree-12 Taylor polynomial of `e^r` (truncation below 2e-16 relative), and the scale `2^n`
//! built in the exponent bits. Relative error against `f64::exp` is at most a few ulp (tested).
//!
//! Only plain IEEE multiplies and adds are used (no FMA), so the vectorised and the portable
//! paths give bit-identical results: a run does not depend on the CPU it ran on.

/// `1.5 * 2^52`: adding it rounds a double of magnitude < 2^51 to the nearest integer, which then
/// sits in the low mantissa bits.
const ROUND: f64 = 6_755_399_441_055_744.0;
const LOG2E: f64 = std::f64::consts::LOG2_E;
/// `ln 2` split so that `n * LN2_HI` is exact for `|n| < 2^20` (the fdlibm constants).
const LN2_HI: f64 = 6.931_471_803_691_238e-1;
const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
/// Below this `e^x` is subnormal; the result is flushed to 0 (absolute error < 3e-308).
const MIN_ARG: f64 = -708.0;
/// Above this `e^x` overflows.
const MAX_ARG: f64 = 709.0;

/// `1 / k!` for `k = 12, 11, ..., 0` (Horner order).
const INV_FACT: [f64; 13] = {
    let mut c = [0.0; 13];
    let mut f = 1.0;
    let mut k = 0;
    while k <= 12 {
        if k > 0 {
            f *= k as f64;
        }
        c[12 - k] = 1.0 / f;
        k += 1;
    }
    c
};

#[inline(always)]
fn exp1(x: f64) -> f64 {
    let xc = x.clamp(MIN_ARG, MAX_ARG);
    let t = xc * LOG2E + ROUND;
    let nf = t - ROUND;
    let r = (xc - nf * LN2_HI) - nf * LN2_LO;
    let mut p = INV_FACT[0];
    for &c in &INV_FACT[1..] {
        p = p * r + c;
    }
    // n = round(xc / ln2) in [-1022, 1023]: its two's complement sits in t's low bits.
    let n = (t.to_bits() as i64).wrapping_sub(ROUND.to_bits() as i64);
    let scale = f64::from_bits(((n + 1023) as u64) << 52);
    let y = p * scale;
    if x < MIN_ARG {
        0.0
    } else if x > MAX_ARG {
        f64::INFINITY
    } else if x.is_nan() {
        x
    } else {
        y
    }
}

#[inline(always)]
fn exp_body(x: &mut [f64]) {
    for v in x.iter_mut() {
        *v = exp1(*v);
    }
}

/// `x[i] = e^x[i]` for every element. Vectorised with AVX2 when the CPU has it (detected at run
/// time); bit-identical to the portable path either way.
pub fn exp_in_place(x: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    {
        if super::linalg::simd_available() {
            // SAFETY: the CPU supports AVX2 and FMA (checked above).
            unsafe { exp_avx2(x) };
            return;
        }
    }
    exp_body(x);
}

/// [`exp_in_place`] compiled for AVX2.
///
/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn exp_avx2(x: &mut [f64]) {
    exp_body(x);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f64, b: f64) -> f64 {
        ((a - b) / b.abs().max(f64::MIN_POSITIVE)).abs() / f64::EPSILON
    }

    #[test]
    fn matches_std_exp_within_a_few_ulp() {
        let mut xs: Vec<f64> = (0..200_001).map(|i| -700.0 + i as f64 * 0.0035).collect();
        xs.extend((0..10_001).map(|i| -1.0 + i as f64 * 2e-4));
        xs.extend([0.0, -0.0, 1e-300, -1e-300, 0.5 * std::f64::consts::LN_2]);
        let mut got = xs.clone();
        exp_in_place(&mut got);
        let worst = xs
            .iter()
            .zip(&got)
            .map(|(&x, &g)| ulps(g, x.exp()))
            .fold(0.0, f64::max);
        assert!(worst <= 4.0, "worst error {worst} ulp");
    }

    #[test]
    fn edges_underflow_overflow_and_nan() {
        let mut v = [-1e6, -709.5, 710.0, f64::NEG_INFINITY, f64::INFINITY, f64::NAN, 0.0];
        exp_in_place(&mut v);
        assert_eq!(&v[..5], &[0.0, 0.0, f64::INFINITY, 0.0, f64::INFINITY]);
        assert!(v[5].is_nan());
        assert_eq!(v[6], 1.0);
    }

    #[test]
    fn vectorised_and_portable_paths_agree_bit_for_bit() {
        let xs: Vec<f64> = (0..1003).map(|i| -30.0 + i as f64 * 0.031).collect();
        let mut a = xs.clone();
        exp_in_place(&mut a);
        let mut b = xs;
        exp_body(&mut b);
        assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
    }
}

//! `exp` over a slice, written so the compiler vectorises it (4 lanes with AVX2).
//!
//! The GP's prediction loops spend most of their time in one `exp` per training sample; the
//! libm call is scalar and opaque to the vectoriser. This is the textbook method: range
//! reduction `x = n ln2 + r` with `|r| <= ln2 / 2` (Cody-Waite two-constant `ln2` so `r` is exact),
//! the degree-12 Taylor polynomial of `e^r` (truncation below 2e-16 relative; evaluated by
//! Estrin's scheme), and the scale `2^n` built in the exponent bits, as `2^n1 2^n2` with
//! `n1 + n2 = n` so that both factors are normal numbers over the whole range: results go
//! gradually to subnormals and 0 below `x = -708.4`, and to infinity above `ln(f64::MAX)`, as
//! `f64::exp` does. Relative error against `f64::exp` is at most 4 ulp for normal results
//! (tested; subnormal results add at most one step of the subnormal grid).
//!
//! The AVX2 path fuses multiply-adds (FMA), the portable one does not, so the two differ in the
//! last bit or two (as `linalg::dot` does); each is deterministic run to run.

/// `1.5 * 2^52`: adding it rounds a double of magnitude < 2^51 to the nearest integer, which then
/// sits in the low mantissa bits.
const ROUND: f64 = 6_755_399_441_055_744.0;
const LOG2E: f64 = std::f64::consts::LOG2_E;
/// `ln 2` split so that `n * LN2_HI` is exact for `|n| < 2^20` (the fdlibm constants).
const LN2_HI: f64 = 6.931_471_803_691_238e-1;
const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
/// Arguments are clamped to `[MIN_ARG, MAX_ARG]`: `e^-746` is already 0 in `f64` (the smallest
/// subnormal is `e^-744.4`) and `e^710` infinite (`ln f64::MAX = 709.78`), so clamping changes
/// no result and keeps `n` where the two-factor scale is valid.
const MIN_ARG: f64 = -746.0;
const MAX_ARG: f64 = 710.0;

/// `1 / k!` for `k = 0, 1, ..., 12`.
const INV_FACT: [f64; 13] = {
    let mut c = [0.0; 13];
    let mut f = 1.0;
    let mut k = 0;
    while k <= 12 {
        if k > 0 {
            f *= k as f64;
        }
        c[k] = 1.0 / f;
        k += 1;
    }
    c
};

/// `sum_k INV_FACT[k] r^k` by Estrin's scheme: the same polynomial as Horner's rule, but its
/// terms are independent, so the dependency chain is 5 multiply-adds long instead of 12 (the
/// loop is latency-bound; this halves its time).
#[inline(always)]
fn poly<const FMA: bool>(r: f64) -> f64 {
    let c = &INV_FACT;
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let p01 = madd::<FMA>(c[1], r, c[0]);
    let p23 = madd::<FMA>(c[3], r, c[2]);
    let p45 = madd::<FMA>(c[5], r, c[4]);
    let p67 = madd::<FMA>(c[7], r, c[6]);
    let p89 = madd::<FMA>(c[9], r, c[8]);
    let p1011 = madd::<FMA>(c[11], r, c[10]);
    let q0 = madd::<FMA>(p23, r2, p01);
    let q1 = madd::<FMA>(p67, r2, p45);
    let q2 = madd::<FMA>(p1011, r2, p89);
    let s0 = madd::<FMA>(q1, r4, q0);
    let s1 = madd::<FMA>(c[12], r4, q2);
    madd::<FMA>(s1, r8, s0)
}

/// `a * b + c`, fused (one rounding) if `FMA`: only where the caller is compiled for FMA, else
/// `mul_add` is a slow library call.
#[inline(always)]
pub(super) fn madd<const FMA: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FMA {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

#[inline(always)]
fn exp1<const FMA: bool>(x: f64) -> f64 {
    let xc = x.clamp(MIN_ARG, MAX_ARG);
    let t = madd::<FMA>(xc, LOG2E, ROUND);
    let nf = t - ROUND;
    // exact: nf * LN2_HI has trailing zeros, and with FMA the products are not rounded at all
    let r = madd::<FMA>(-nf, LN2_LO, madd::<FMA>(-nf, LN2_HI, xc));
    let p = poly::<FMA>(r);
    // n = round(xc / ln2) in [-1077, 1025], split in two halves n1 + n2 = n, each in
    // [-539, 513], so each 2^half is a normal number; the product rounds once at the end.
    let n1 = (nf * 0.5 + ROUND) - ROUND;
    let n2 = nf - n1;
    let y = (p * pow2(n1)) * pow2(n2);
    if x.is_nan() {
        x
    } else {
        y
    }
}

/// `2^k` for an integer-valued `k` in `[-1022, 1023]`, built in the exponent bits: adding
/// `ROUND` puts `k`'s two's complement in the low mantissa bits.
#[inline(always)]
fn pow2(k: f64) -> f64 {
    let ki = (k + ROUND).to_bits().wrapping_sub(ROUND.to_bits());
    f64::from_bits(ki.wrapping_add(1023) << 52)
}

/// The loop of [`exp_in_place`], for callers that are already compiled for AVX2 (it then
/// inlines into them).
#[inline(always)]
pub(super) fn exp_body<const FMA: bool>(x: &mut [f64]) {
    for v in x.iter_mut() {
        *v = exp1::<FMA>(*v);
    }
}

/// `x[i] = e^x[i]` for every element. Vectorised with AVX2 and FMA when the CPU has them
/// (detected at run time), else the portable loop.
pub fn exp_in_place(x: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    {
        if super::linalg::simd_available() {
            // SAFETY: the CPU supports AVX2 and FMA (checked above).
            unsafe { exp_avx2(x) };
            return;
        }
    }
    exp_body::<false>(x);
}

/// [`exp_in_place`] compiled for AVX2.
///
/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn exp_avx2(x: &mut [f64]) {
    exp_body::<true>(x);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f64, b: f64) -> f64 {
        ((a - b) / b.abs().max(f64::MIN_POSITIVE)).abs() / f64::EPSILON
    }

    #[test]
    fn matches_std_exp_within_a_few_ulp() {
        // the whole finite range, fine steps near 0, and the range-reduction boundaries
        // (k + 1/2) ln 2 where the reduced argument is largest
        let mut xs: Vec<f64> = (0..400_001).map(|i| -746.0 + i as f64 * 0.003_64).collect();
        xs.extend((0..10_001).map(|i| -1.0 + i as f64 * 2e-4));
        for k in -1075..1024 {
            let b = (k as f64 + 0.5) * std::f64::consts::LN_2;
            xs.extend([b - 1e-9, b, b + 1e-9]);
        }
        xs.extend([
            0.0,
            -0.0,
            1e-300,
            -1e-300,
            709.78,
            709.782_712_893_384,
            -708.3,
            -744.4,
        ]);
        let mut fast = xs.clone();
        exp_in_place(&mut fast);
        let mut portable = xs.clone();
        exp_body::<false>(&mut portable);
        let tiny = f64::from_bits(1); // one step of the subnormal grid
        for (what, got) in [("dispatched", &fast), ("portable", &portable)] {
            let mut worst = 0.0f64;
            for (&x, &g) in xs.iter().zip(got) {
                let e = x.exp();
                if e.is_infinite() || g.is_infinite() {
                    assert_eq!(g, e, "{what}: exp({x})");
                } else if e >= f64::MIN_POSITIVE {
                    worst = worst.max(ulps(g, e));
                } else {
                    // subnormal: the same relative error, plus one rounding to the grid
                    let tol = 4.0 * f64::EPSILON * e + tiny;
                    assert!((g - e).abs() <= tol, "{what}: exp({x}) = {g:e}, std {e:e}");
                }
            }
            assert!(worst <= 4.0, "{what}: worst error {worst} ulp");
        }
    }

    #[test]
    fn edges_underflow_overflow_and_nan() {
        let mut v = [
            -1e6,
            -745.2,
            710.0,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NAN,
            0.0,
            709.5,
        ];
        exp_in_place(&mut v);
        assert_eq!(&v[..5], &[0.0, 0.0, f64::INFINITY, 0.0, f64::INFINITY]);
        assert!(v[5].is_nan());
        assert_eq!(v[6], 1.0);
        assert!(v[7].is_finite() && ulps(v[7], 709.5f64.exp()) <= 4.0);
    }
}

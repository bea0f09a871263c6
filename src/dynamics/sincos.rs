//! `(sin x, cos x)` of a model's joint angles by one short path for every angle below `1e5`
//! rad (no table, no multi-precision reduction, no branch), two angles at a time in the two
//! lanes of a vector register: glibc's `sincos` takes about 80 instructions per angle, one at
//! a time, a sixth to a third of forward kinematics and `g(q)`.
//!
//! Cody-Waite reduction `r = x - k π/2` with `k = round(x · 2/π)` and `π/2` in three parts (the
//! first two with 33 significant bits, so `k · part` is exact for `|k| < 2²⁰`), then Taylor
//! polynomials on `|r| ≤ π/4` (degree 17 for `sin`, 16 for `cos`: the first term left out is
//! below `1e-19`), then the quadrant `k mod 4`. Within 2 ulp of the correctly rounded values
//! (tested against the standard library's); angles of `1e5` rad and more, and non-finite
//! ones, go to the standard library.

/// `π/2`'s first 33 significant bits.
const PIO2_1: f64 = 1.570_796_326_734_125_6;
/// The next 33 bits of `π/2 - PIO2_1`.
const PIO2_2: f64 = 6.077_100_506_303_966e-11;
/// `π/2 - PIO2_1 - PIO2_2`, rounded.
const PIO2_3: f64 = 2.022_266_248_795_950_6e-21;
/// `1.5 · 2⁵²`: adding and subtracting it rounds a double of magnitude below `2⁵¹` to an
/// integer (ties to even), without the `round` call that baseline x86-64 would make.
const ROUNDING: f64 = 6_755_399_441_055_744.0;
/// Arguments from this magnitude on are reduced by the standard library.
const LARGE: f64 = 1e5;

/// Taylor coefficients of `sin r = r + r³ Σ S[i] r²ⁱ`: `(-1)^(i+1) / (2i+3)!`.
const SIN: [f64; 8] = [
    -1.0 / 6.0,
    1.0 / 120.0,
    -1.0 / 5040.0,
    1.0 / 362_880.0,
    -1.0 / 39_916_800.0,
    1.0 / 6_227_020_800.0,
    -1.0 / 1_307_674_368_000.0,
    1.0 / 355_687_428_096_000.0,
];
/// Taylor coefficients of `cos r = 1 - r²/2 + r⁴ Σ C[i] r²ⁱ`: `(-1)^i / (2i+4)!`.
const COS: [f64; 7] = [
    1.0 / 24.0,
    -1.0 / 720.0,
    1.0 / 40_320.0,
    -1.0 / 3_628_800.0,
    1.0 / 479_001_600.0,
    -1.0 / 87_178_291_200.0,
    1.0 / 20_922_789_888_000.0,
];

/// `Σ coefficients[i] zⁱ` by Horner's rule.
#[inline(always)]
fn horner<const K: usize>(coefficients: &[f64; K], z: f64) -> f64 {
    coefficients.iter().rev().fold(0.0, |acc, &c| acc * z + c)
}

/// `(sin x_i, cos x_i)` for each of `x` (radians): two at a time through the same
/// branch-free steps ([`reduced_pair`]: both in one vector register on x86-64; the last of an
/// odd count alone), then the standard library for any large or non-finite one.
#[inline]
pub fn sin_cos_each<const N: usize>(x: &[f64; N]) -> [(f64, f64); N] {
    let mut out = [(0.0, 1.0); N];
    for k in (0..N - N % 2).step_by(2) {
        [out[k], out[k + 1]] = reduced_pair(x[k], x[k + 1]);
    }
    if N % 2 == 1 {
        out[N - 1] = reduced_sin_cos(x[N - 1]);
    }
    if x.iter().any(|&xi| needs_the_standard_library(xi)) {
        for (o, &xi) in out.iter_mut().zip(x) {
            if needs_the_standard_library(xi) {
                *o = xi.sin_cos();
            }
        }
    }
    out
}

/// Angles this module leaves to the standard library: `|x| ≥ 1e5` and NaN (which fails the
/// magnitude comparison, hence its own test).
#[inline(always)]
fn needs_the_standard_library(x: f64) -> bool {
    x.abs() >= LARGE || x.is_nan()
}

/// The reduction and polynomials for `|x| < 1e5`, without a branch: the quadrant
/// `k mod 4` is the two low bits of `x · 2/π + 1.5 · 2⁵²` (whose last place is 1), odd
/// quadrants swap `sin` and `cos` by a bit mask, and the signs are flipped by XOR.
#[inline(always)]
fn reduced_sin_cos(x: f64) -> (f64, f64) {
    let shifted = x * std::f64::consts::FRAC_2_PI + ROUNDING;
    let k = shifted - ROUNDING;
    let r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3;
    let z = r * r;
    let sin_r = (r + r * z * horner(&SIN, z)).to_bits();
    let cos_r = (1.0 - 0.5 * z + z * z * horner(&COS, z)).to_bits();
    let quadrant = shifted.to_bits();
    let swap = 0u64.wrapping_sub(quadrant & 1);
    let s = (sin_r & !swap) | (cos_r & swap);
    let c = (cos_r & !swap) | (sin_r & swap);
    let s_sign = (quadrant & 2) << 62;
    let c_sign = (quadrant.wrapping_add(1) & 2) << 62;
    (f64::from_bits(s ^ s_sign), f64::from_bits(c ^ c_sign))
}

/// [`reduced_sin_cos`] of `a` and of `b` in the two lanes of SSE2 registers (x86-64's
/// baseline): the same operations in the same order, so the same bits.
#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
#[inline(always)]
fn reduced_pair(a: f64, b: f64) -> [(f64, f64); 2] {
    use std::arch::x86_64::*;
    // SAFETY: these intrinsics need SSE2 only, which every x86-64 target has (checked by
    // the cfg above); none of them touches memory.
    unsafe {
        let splat = _mm_set1_pd;
        let x = _mm_set_pd(b, a);
        let shifted = _mm_add_pd(
            _mm_mul_pd(x, splat(std::f64::consts::FRAC_2_PI)),
            splat(ROUNDING),
        );
        let k = _mm_sub_pd(shifted, splat(ROUNDING));
        let r = _mm_sub_pd(x, _mm_mul_pd(k, splat(PIO2_1)));
        let r = _mm_sub_pd(r, _mm_mul_pd(k, splat(PIO2_2)));
        let r = _mm_sub_pd(r, _mm_mul_pd(k, splat(PIO2_3)));
        let z = _mm_mul_pd(r, r);
        let horner = |coefficients: &[f64]| {
            coefficients.iter().rev().fold(splat(0.0), |acc, &c| {
                _mm_add_pd(_mm_mul_pd(acc, z), splat(c))
            })
        };
        let sin_r = _mm_add_pd(r, _mm_mul_pd(_mm_mul_pd(r, z), horner(&SIN)));
        let cos_r = _mm_add_pd(
            _mm_sub_pd(splat(1.0), _mm_mul_pd(splat(0.5), z)),
            _mm_mul_pd(_mm_mul_pd(z, z), horner(&COS)),
        );
        let (sin_r, cos_r) = (_mm_castpd_si128(sin_r), _mm_castpd_si128(cos_r));
        let quadrant = _mm_castpd_si128(shifted);
        let (one, two) = (_mm_set1_epi64x(1), _mm_set1_epi64x(2));
        let swap = _mm_sub_epi64(_mm_setzero_si128(), _mm_and_si128(quadrant, one));
        let s = _mm_or_si128(_mm_andnot_si128(swap, sin_r), _mm_and_si128(swap, cos_r));
        let c = _mm_or_si128(_mm_andnot_si128(swap, cos_r), _mm_and_si128(swap, sin_r));
        let s_sign = _mm_slli_epi64::<62>(_mm_and_si128(quadrant, two));
        let c_sign = _mm_slli_epi64::<62>(_mm_and_si128(_mm_add_epi64(quadrant, one), two));
        let s = _mm_castsi128_pd(_mm_xor_si128(s, s_sign));
        let c = _mm_castsi128_pd(_mm_xor_si128(c, c_sign));
        let high = |v| _mm_cvtsd_f64(_mm_unpackhi_pd(v, v));
        [(_mm_cvtsd_f64(s), _mm_cvtsd_f64(c)), (high(s), high(c))]
    }
}

/// [`reduced_sin_cos`] of `a` and of `b`.
#[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
#[inline(always)]
fn reduced_pair(a: f64, b: f64) -> [(f64, f64); 2] {
    [reduced_sin_cos(a), reduced_sin_cos(b)]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One angle alone.
    fn sin_cos(x: f64) -> (f64, f64) {
        sin_cos_each(&[x])[0]
    }

    /// The scalar steps, one angle at a time.
    fn scalar(x: f64) -> (f64, f64) {
        if needs_the_standard_library(x) {
            x.sin_cos()
        } else {
            reduced_sin_cos(x)
        }
    }
    use crate::rng::Rng;

    /// `|a - b|` in units of the last place of `b` (with a floor at the spacing near 1e-300).
    fn ulps(a: f64, b: f64) -> f64 {
        let spacing = (b.abs().max(1e-300) * f64::EPSILON).max(f64::MIN_POSITIVE);
        (a - b).abs() / spacing
    }

    fn assert_close(x: f64) {
        let (s, c) = sin_cos(x);
        let (s_ref, c_ref) = x.sin_cos();
        // Absolute error against a value of magnitude up to 1, in units of 2⁻⁵².
        let abs = (s - s_ref).abs().max((c - c_ref).abs()) / f64::EPSILON;
        assert!(
            abs <= 1.0 || (ulps(s, s_ref) <= 2.0 && ulps(c, c_ref) <= 2.0),
            "x = {x:e}: ({s:e}, {c:e}) against ({s_ref:e}, {c_ref:e})"
        );
    }

    #[test]
    fn agrees_with_the_standard_library_over_the_joint_range_and_beyond() {
        let mut rng = Rng::new(7);
        for _ in 0..200_000 {
            assert_close(rng.uniform(-7.0, 7.0));
            assert_close(rng.uniform(-2000.0, 2000.0));
            assert_close(rng.uniform(-1e5, 1e5));
        }
        // Near the multiples of π/2, where the reduction cancels most.
        for k in -2000..=2000 {
            let centre = k as f64 * std::f64::consts::FRAC_PI_2;
            for offset in [0.0, 1e-12, -1e-12, 1e-6, -1e-6, 0.785, -0.785] {
                assert_close(centre + offset);
            }
        }
        for x in [
            0.0,
            -0.0,
            1e-300,
            -1e-300,
            5e-324,
            1e-8,
            std::f64::consts::FRAC_PI_4,
        ] {
            assert_close(x);
        }
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
    }

    #[test]
    fn the_paired_steps_give_the_scalar_steps_bits() {
        let mut rng = Rng::new(11);
        for round in 0..20_000 {
            let mut x: [f64; 7] = std::array::from_fn(|_| rng.uniform(-50.0, 50.0));
            if round % 100 == 0 {
                x[round / 100 % 7] = [1e6, f64::NAN, f64::INFINITY, -3.0e5][round / 700 % 4];
            }
            for (&xi, (s, c)) in x.iter().zip(sin_cos_each(&x)) {
                let (s_ref, c_ref) = scalar(xi);
                assert_eq!(s.to_bits(), s_ref.to_bits(), "sin {xi}");
                assert_eq!(c.to_bits(), c_ref.to_bits(), "cos {xi}");
            }
        }
    }

    #[test]
    fn large_and_non_finite_angles_are_the_standard_library_s() {
        for x in [1e5, -1e5, 3.7e7, 1e300, f64::INFINITY, f64::NEG_INFINITY] {
            let (s, c) = sin_cos(x);
            let (s_ref, c_ref) = x.sin_cos();
            assert_eq!(s.to_bits(), s_ref.to_bits(), "{x}");
            assert_eq!(c.to_bits(), c_ref.to_bits(), "{x}");
        }
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
    }
}

//! Float-to-integer helpers that vectorise. Rust's `as` conversions saturate and map NaN to 0,
//! which SSE2 cannot do lane-wise, so a loop using them stays scalar; these work on the float's
//! bits instead, for arguments in a documented range (outside it the result is still a valid
//! number, only not the exact one).

/// 2²³: adding it to a float in [0, 2²³) leaves its integer part in the low mantissa bits.
const TWO_23: f32 = 8_388_608.0;
/// 1.5 · 2²³: adding it to a float in [−2²², 2²²) rounds it to the nearest integer (ties to
/// even), held in the low mantissa bits offset by 2²².
pub const ROUND_MAGIC: f32 = 12_582_912.0;

/// The value of `v`, an integer in [0, 2²³), as an `i32`.
#[inline(always)]
pub fn small_int(v: f32) -> i32 {
    ((v + TWO_23).to_bits() - TWO_23.to_bits()) as i32
}

/// ⌊v⌋ for v in [−2²², 2²²).
#[inline(always)]
pub fn floor_small(v: f32) -> f32 {
    let r = (v + ROUND_MAGIC) - ROUND_MAGIC;
    // Rounded up: step back (a select, which vectorises, rather than a branch).
    r - if r > v { 1.0 } else { 0.0 }
}

/// `v as u8` (⌊v⌋ clamped to 0..=255, NaN to 0), lane-wise.
#[inline(always)]
// Not `clamp`: it keeps NaN, and NaN must map to 0 here (`f32::max` does that).
#[allow(clippy::manual_clamp)]
pub fn to_u8(v: f32) -> u8 {
    small_int(floor_small(v.max(0.0).min(255.0))) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn helpers_match_the_std_conversions_in_range() {
        for k in -2000..2000 {
            let v = k as f32 * 0.37 + 0.125;
            assert_eq!(floor_small(v), v.floor(), "{v}");
            assert_eq!(floor_small(k as f32), k as f32);
            assert_eq!(floor_small(k as f32 + 0.5), (k as f32 + 0.5).floor());
            if k >= 0 {
                assert_eq!(small_int(k as f32), k);
                assert_eq!(small_int(floor_small(v)), v as i32);
            }
        }
        assert_eq!(small_int(8_388_607.0), 8_388_607);
        for v in [
            -1e30,
            -3.5,
            -0.0,
            0.4,
            1.0,
            254.99,
            255.0,
            255.5,
            1e9,
            f32::NAN,
            f32::INFINITY,
        ] {
            assert_eq!(to_u8(v), v as u8, "{v}");
        }
    }
}

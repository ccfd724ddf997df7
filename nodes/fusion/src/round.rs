//! Rounding to the nearest pixel, as the projective lookups of ICP, integration and the ray
//! starts do once per pixel: [`f32::round`] is a call into libm on x86-64's baseline (its
//! rounding instruction needs SSE4.1), a few percent of a frame; [`round`] is the same function
//! in inline arithmetic.

/// [`f32::round`] (halves away from zero) bit for bit, signed zeros, NaN and ±∞ included.
#[inline]
pub(crate) fn round(x: f32) -> f32 {
    // From 2²³ on every f32 is an integer; NaN and ±∞ round to themselves.
    if x.is_nan() || x.abs() >= 8_388_608.0 {
        return x;
    }
    // The truncation and the fraction x − t are exact below 2²³; the step away from zero is
    // arithmetic, not a branch (it goes either way half the time).
    let t = ((x as i32) as f32).copysign(x);
    let away = f32::from(u8::from((x - t).abs() >= 0.5));
    t + away.copysign(x)
}

#[cfg(test)]
mod tests {
    use super::round;

    #[test]
    fn round_is_f32_round_bit_for_bit() {
        let specials = [
            0.0,
            -0.0,
            0.5,
            -0.5,
            0.499_999_97,
            -0.499_999_97,
            1.5,
            -2.5,
            8_388_607.5,
            -8_388_607.5,
            8_388_608.0,
            3.0e9,
            f32::MAX,
            f32::MIN_POSITIVE,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ];
        // Every f32 of a few binades around pixel coordinates, and a sweep of steps across them.
        let sweep = (0..2_000_000u32).map(|i| f32::from_bits(0x3e00_0000 + i * 331));
        for x in specials.into_iter().chain(sweep).flat_map(|x| [x, -x]) {
            assert_eq!(round(x).to_bits(), x.round().to_bits(), "{x}");
        }
    }
}

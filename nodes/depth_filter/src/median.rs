//! The median every pass ends in (eqs 3–5), in place on a scratch slice so no pass allocates.

/// The median of `values`: the middle value for an odd count, the mean of the two middle values
/// for an even count (a window clipped by the image border, or a support region ΩI of even size,
/// has no single middle). `None` for an empty slice. Reorders `values`; callers pass finite depths
/// only, so the order is total.
pub fn median(values: &mut [f32]) -> Option<f32> {
    let n = values.len();
    if n == 0 {
        return None;
    }
    let half = n / 2;
    let (lower, &mut upper_middle, _) = values.select_nth_unstable_by(half, f32::total_cmp);
    if n % 2 == 1 {
        return Some(upper_middle);
    }
    // After the selection every value left of `half` is ≤ the upper middle: the lower middle is
    // the largest of them.
    let lower_middle = lower.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    Some(0.5 * (lower_middle + upper_middle))
}

#[cfg(test)]
mod tests {
    use super::median;

    #[test]
    fn odd_count_takes_the_middle_value() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&mut [5.0]), Some(5.0));
        assert_eq!(median(&mut [9.0, 1.0, 1.0, 1.0, 9.0]), Some(1.0));
    }

    #[test]
    fn even_count_takes_the_mean_of_the_two_middle_values() {
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), Some(2.5));
        assert_eq!(median(&mut [1.0, 2.0]), Some(1.5));
        assert_eq!(median(&mut [2.0, 2.0, 7.0, 2.0, 2.0, 7.0]), Some(2.0));
    }

    #[test]
    fn empty_has_no_median() {
        assert_eq!(median(&mut []), None);
    }
}

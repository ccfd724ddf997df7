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
    let (lower_middle, upper_middle) = if n <= SMALL {
        insertion_sort(values);
        (values[(n - 1) / 2], values[half])
    } else {
        let (lower, &mut upper, _) = values.select_nth_unstable_by(half, f32::total_cmp);
        // After the selection every value left of `half` is ≤ the upper middle: the lower
        // middle is the largest of them (or the upper middle itself for an odd count).
        let lower = if n % 2 == 1 {
            upper
        } else {
            lower.iter().copied().fold(f32::NEG_INFINITY, f32::max)
        };
        (lower, upper)
    };
    Some(0.5 * (lower_middle + upper_middle))
}

/// Up to this many values (D‴'s 3×3 window, D″'s 5×5 samples) a plain insertion sort beats
/// quickselect: no partitioning overhead, and the windows come nearly sorted along rows.
const SMALL: usize = 32;

fn insertion_sort(values: &mut [f32]) {
    for i in 1..values.len() {
        let x = values[i];
        let mut j = i;
        while j > 0 && values[j - 1] > x {
            values[j] = values[j - 1];
            j -= 1;
        }
        values[j] = x;
    }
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
    fn large_counts_agree_with_sorting() {
        for n in [33usize, 34, 441] {
            let mut values: Vec<f32> = (0..n).map(|i| ((i * 7919) % n) as f32).collect();
            let want = if n % 2 == 1 {
                ((n - 1) / 2) as f32
            } else {
                (n - 1) as f32 / 2.0
            };
            assert_eq!(median(&mut values), Some(want), "n = {n}");
            let mut small = values[..20].to_vec();
            let mut sorted = small.clone();
            sorted.sort_by(f32::total_cmp);
            assert_eq!(median(&mut small), Some(0.5 * (sorted[9] + sorted[10])));
        }
    }

    #[test]
    fn empty_has_no_median() {
        assert_eq!(median(&mut []), None);
    }
}

//! The median every pass ends in (eqs 3–5), in place on a scratch slice so no pass allocates.

/// The median of `values`: the middle value for an odd count, the mean of the two middle values
/// for an even count (a window clipped by the image border, or a support region ΩI of even size,
/// has no single middle). `None` for an empty slice. May reorder `values`; callers pass finite
/// depths only, so the order is total.
pub fn median(values: &mut [f32]) -> Option<f32> {
    let n = values.len();
    if n == 0 {
        return None;
    }
    let half = n / 2;
    let (lower_middle, upper_middle) = if n <= SMALL {
        middles_by_rank(values)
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

/// Up to this many values (D‴'s 3×3 window, D″'s 5×5 samples) the middles are found by
/// [`middles_by_rank`], beyond it by quickselect.
const SMALL: usize = 32;

/// The lower and upper middle values of a non-empty slice (sorted positions ⌊(n − 1)/2⌋ and
/// ⌊n/2⌋), each value placed by its rank: how many values sort before it, ties broken by
/// position. The ranks are n² comparisons without a data-dependent branch, which the compiler
/// turns into vector compares and adds; a sort of a few dozen values costs fewer comparisons but
/// mispredicts a branch on most of them, and for D″ that was half the pass.
fn middles_by_rank(values: &[f32]) -> (f32, f32) {
    let n = values.len();
    let (lower_rank, upper_rank) = ((n - 1) / 2, n / 2);
    let (mut lower, mut upper) = (values[0], values[0]);
    for (i, &x) in values.iter().enumerate() {
        let smaller: u32 = values.iter().map(|&y| u32::from(y < x)).sum();
        let equal_before: u32 = values[..i].iter().map(|&y| u32::from(y == x)).sum();
        let rank = (smaller + equal_before) as usize;
        if rank == lower_rank {
            lower = x;
        }
        if rank == upper_rank {
            upper = x;
        }
    }
    (lower, upper)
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
    fn small_counts_with_ties_agree_with_sorting() {
        // Every count the rank path serves, from values with many ties (a few distinct depths).
        for n in 1..=super::SMALL {
            let mut values: Vec<f32> = (0..n).map(|i| ((i * 37 + n) % 5) as f32 * 0.5).collect();
            let mut sorted = values.clone();
            sorted.sort_by(f32::total_cmp);
            let want = 0.5 * (sorted[(n - 1) / 2] + sorted[n / 2]);
            assert_eq!(median(&mut values), Some(want), "n = {n}");
        }
    }

    #[test]
    fn empty_has_no_median() {
        assert_eq!(median(&mut []), None);
    }
}

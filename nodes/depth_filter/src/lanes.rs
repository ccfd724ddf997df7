//! D″'s and D‴'s medians computed for [`LANES`] neighbouring pixels at once: a window's samples
//! are gathered as one [`Lanes`] per window offset (the same offset of consecutive pixels is
//! consecutive in memory, so a gather is one load), missing samples are +∞, and a sorting network
//! of min/max steps orders each lane. No step depends on the data, so the compiler turns every
//! one into vector instructions, and neither the gather nor the selection has a branch to
//! mispredict. The result is exactly [`crate::median::median`]'s: the network sorts, and the
//! middles are read at the ranks the count of finite samples gives.
//!
//! Images are read through [`Framed`] copies whose border of `radius` missing pixels stands for
//! the clipped window of [`crate::window`], so a border pixel runs the same code as any other.
use crate::median::median;
use crate::window::fit;
use arlight_core::Image;
use rayon::prelude::*;
use wide::f32x4;

/// Pixels computed at once: one 128-bit vector of f32, the width every x86-64 and AArch64 CPU has.
pub const LANES: usize = 4;

/// One value per lane.
pub type Lanes = [f32; LANES];

/// The most samples a window may have for the network; larger windows are selected per lane by
/// [`median`].
const MAX_WIRES: usize = 64;

/// A sorting network for `n` values: Batcher's odd–even merge sort for the next power of two,
/// without the comparators that touch a wire ≥ n. Those wires would hold +∞ and never move (a
/// comparator of a finite value with +∞ leaves both in place), so the pruned network sorts n
/// values.
#[derive(Debug, Clone, PartialEq)]
pub struct Network {
    wires: usize,
    pairs: Vec<(u16, u16)>,
}

impl Network {
    /// The network for `n` values; `None` above [`MAX_WIRES`].
    pub fn new(n: usize) -> Option<Self> {
        if n > MAX_WIRES {
            return None;
        }
        let size = n.next_power_of_two();
        let mut pairs = Vec::new();
        let mut p = 1;
        while p < size {
            let mut k = p;
            while k > 0 {
                let mut j = k % p;
                while j + k < size {
                    for i in j..j + k {
                        if i + k < n && i / (2 * p) == (i + k) / (2 * p) {
                            pairs.push((i as u16, (i + k) as u16));
                        }
                    }
                    j += 2 * k;
                }
                k /= 2;
            }
            p *= 2;
        }
        Some(Self { wires: n, pairs })
    }

    /// Sorts every lane of `values` (exactly [`Self::new`]'s n of them) ascending. The default
    /// windows' networks (D‴'s 9 samples, D″'s 25) run unrolled, their values in registers;
    /// others step through [`Self::new`]'s list.
    #[inline]
    fn sort(&self, values: &mut [Lanes]) {
        debug_assert_eq!(values.len(), self.wires);
        if let Ok(values) = values.try_into() {
            return sort_9(values);
        }
        if let Ok(values) = values.try_into() {
            return sort_25(values);
        }
        for &(a, b) in &self.pairs {
            exchange(values, a as usize, b as usize);
        }
    }
}

/// Puts the lanes' minima of wires a and b on a, their maxima on b.
#[inline(always)]
fn exchange(values: &mut [Lanes], a: usize, b: usize) {
    let (x, y) = (f32x4::from(values[a]), f32x4::from(values[b]));
    // The CPU's vector min/max, without f32::min's NaN handling (the values here are finite or
    // +∞), written out rather than left to the auto-vectoriser, whose code for the 25-wire
    // network depends on the target CPU and was up to 3× slower.
    values[a] = x.fast_min(y).to_array();
    values[b] = x.fast_max(y).to_array();
}

/// `fn $sort(&mut [Lanes; $n])`: the network of `$pairs` as straight-line code, and `$pairs` as
/// a table for the test that it is [`Network::new`]'s.
macro_rules! unrolled {
    ($sort:ident, $table:ident, $n:literal, $len:literal; $(($a:literal, $b:literal))*) => {
        #[inline(always)]
        fn $sort(values: &mut [Lanes; $n]) {
            $(exchange(values, $a, $b);)*
        }

        #[cfg(test)]
        const $table: [(u16, u16); $len] = [$(($a, $b)),*];
    };
}

unrolled!(sort_9, PAIRS_9, 9, 28;
    (0, 1) (2, 3) (4, 5) (6, 7) (0, 2) (1, 3) (4, 6) (5, 7) (1, 2) (5, 6)
    (0, 4) (1, 5) (2, 6) (3, 7) (2, 4) (3, 5) (1, 2) (3, 4) (5, 6) (0, 8)
    (4, 8) (2, 4) (3, 5) (6, 8) (1, 2) (3, 4) (5, 6) (7, 8)
);
unrolled!(sort_25, PAIRS_25, 25, 140;
    (0, 1) (2, 3) (4, 5) (6, 7) (8, 9) (10, 11) (12, 13) (14, 15) (16, 17) (18, 19)
    (20, 21) (22, 23) (0, 2) (1, 3) (4, 6) (5, 7) (8, 10) (9, 11) (12, 14) (13, 15)
    (16, 18) (17, 19) (20, 22) (21, 23) (1, 2) (5, 6) (9, 10) (13, 14) (17, 18) (21, 22)
    (0, 4) (1, 5) (2, 6) (3, 7) (8, 12) (9, 13) (10, 14) (11, 15) (16, 20) (17, 21)
    (18, 22) (19, 23) (2, 4) (3, 5) (10, 12) (11, 13) (18, 20) (19, 21) (1, 2) (3, 4)
    (5, 6) (9, 10) (11, 12) (13, 14) (17, 18) (19, 20) (21, 22) (0, 8) (1, 9) (2, 10)
    (3, 11) (4, 12) (5, 13) (6, 14) (7, 15) (16, 24) (4, 8) (5, 9) (6, 10) (7, 11)
    (20, 24) (2, 4) (3, 5) (6, 8) (7, 9) (10, 12) (11, 13) (18, 20) (19, 21) (22, 24)
    (1, 2) (3, 4) (5, 6) (7, 8) (9, 10) (11, 12) (13, 14) (17, 18) (19, 20) (21, 22)
    (23, 24) (0, 16) (1, 17) (2, 18) (3, 19) (4, 20) (5, 21) (6, 22) (7, 23) (8, 24)
    (8, 16) (9, 17) (10, 18) (11, 19) (12, 20) (13, 21) (14, 22) (15, 23) (4, 8) (5, 9)
    (6, 10) (7, 11) (12, 16) (13, 17) (14, 18) (15, 19) (20, 24) (2, 4) (3, 5) (6, 8)
    (7, 9) (10, 12) (11, 13) (14, 16) (15, 17) (18, 20) (19, 21) (22, 24) (1, 2) (3, 4)
    (5, 6) (7, 8) (9, 10) (11, 12) (13, 14) (15, 16) (17, 18) (19, 20) (21, 22) (23, 24)
);

/// Per lane, [`median`] of the finite values among `values` (one [`Lanes`] per sample, +∞ where
/// a lane has no sample); NaN for a lane without one. Sorts `values` by `network` when given
/// (it must be the network for `values.len()`); otherwise per lane, using `spill` as scratch.
#[inline]
pub fn lane_medians(
    values: &mut [Lanes],
    network: Option<&Network>,
    spill: &mut Vec<f32>,
) -> Lanes {
    let Some(network) = network else {
        return std::array::from_fn(|l| {
            spill.clear();
            spill.extend(values.iter().map(|v| v[l]).filter(|z| z.is_finite()));
            median(spill).unwrap_or(f32::NAN)
        });
    };
    let count: [u32; LANES] = values.iter().fold([0; LANES], |count, v| {
        std::array::from_fn(|l| count[l] + u32::from(v[l] < f32::INFINITY))
    });
    network.sort(values);
    std::array::from_fn(|l| match count[l] as usize {
        0 => f32::NAN,
        n => 0.5 * (values[(n - 1) / 2][l] + values[n / 2][l]),
    })
}

/// An image inside a frame of `radius` pixels of a fill value, with rows padded to whole groups
/// of [`LANES`]: every window sample of every lane group of the image is in the buffer.
#[derive(Debug, Default)]
pub struct Framed {
    data: Vec<f32>,
    stride: usize,
    radius: usize,
}

impl Framed {
    /// Copies `image` into the frame (reusing the buffer), `fill` outside it.
    pub fn copy(&mut self, image: &Image<f32>, radius: usize, fill: f32) {
        let (w, h) = (image.width() as usize, image.height() as usize);
        self.radius = radius;
        self.stride = w.div_ceil(LANES) * LANES + 2 * radius;
        self.data.clear();
        self.data.resize(self.stride * (h + 2 * radius), fill);
        for (dst, src) in self
            .data
            .chunks_exact_mut(self.stride)
            .skip(radius)
            .zip(image.as_slice().chunks_exact(w.max(1)))
        {
            dst[radius..radius + w].copy_from_slice(src);
        }
    }

    /// The buffer index of image pixel (u, v).
    #[inline]
    pub fn index(&self, u: usize, v: usize) -> usize {
        (v + self.radius) * self.stride + u + self.radius
    }

    /// The flat offsets of a window with these per-axis `offsets` (row-major, as
    /// [`crate::window::Window::for_each`] visits them).
    pub fn offsets(&self, offsets: &[i32]) -> Vec<isize> {
        let stride = self.stride as isize;
        offsets
            .iter()
            .flat_map(|&dv| {
                offsets
                    .iter()
                    .map(move |&du| dv as isize * stride + du as isize)
            })
            .collect()
    }

    /// The [`LANES`] values from buffer index `i` on.
    #[inline]
    pub fn lanes(&self, i: usize) -> Lanes {
        self.data[i..i + LANES]
            .try_into()
            .expect("a lane group is LANES values")
    }
}

/// Per-row lane scratch, reused across frames: the samples of one lane group, and a spill buffer
/// for windows too large for a network.
#[derive(Debug, Default)]
pub struct LaneRows {
    rows: Vec<(Vec<Lanes>, Vec<f32>)>,
}

/// Runs `group(u, v, samples, spill)` for every group of [`LANES`] pixels (u, v)…(u + LANES − 1, v)
/// of `out` (resized to `width × height`, NaN-filled when it is), in parallel over rows, and
/// stores the lanes inside the image. `samples` holds `len` lane values.
pub fn par_lanes(
    out: &mut Image<f32>,
    (width, height): (u32, u32),
    scratch: &mut LaneRows,
    len: usize,
    group: impl Fn(usize, usize, &mut [Lanes], &mut Vec<f32>) -> Lanes + Sync,
) {
    fit(out, width, height, f32::NAN);
    let (w, h) = (width as usize, height as usize);
    if w == 0 {
        return;
    }
    if scratch.rows.len() < h {
        scratch.rows.resize_with(h, Default::default);
    }
    out.as_mut_slice()
        .par_chunks_mut(w)
        .zip(scratch.rows[..h].par_iter_mut())
        .enumerate()
        .for_each(|(v, (row, (samples, spill)))| {
            samples.resize(len, [f32::INFINITY; LANES]);
            for (g, chunk) in row.chunks_mut(LANES).enumerate() {
                let lanes = group(g * LANES, v, &mut samples[..], spill);
                chunk.copy_from_slice(&lanes[..chunk.len()]);
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic values in [0, 1) with many ties (a few hundred distinct ones).
    fn noise(i: usize) -> f32 {
        ((i * 2_654_435_761) % 257) as f32 / 257.0
    }

    #[test]
    fn pruned_networks_sort_every_zero_one_input() {
        // The 0–1 principle: a comparator network sorting every 0/1 input sorts every input.
        for n in 1..=16 {
            let network = Network::new(n).unwrap();
            for bits in 0u32..1 << n {
                let mut values: Vec<Lanes> =
                    (0..n).map(|i| [((bits >> i) & 1) as f32; LANES]).collect();
                network.sort(&mut values);
                assert!(values.windows(2).all(|w| w[0][0] <= w[1][0]), "n = {n}");
            }
        }
    }

    #[test]
    fn unrolled_networks_are_the_generated_ones() {
        assert_eq!(Network::new(9).unwrap().pairs, PAIRS_9);
        assert_eq!(Network::new(25).unwrap().pairs, PAIRS_25);
    }

    #[test]
    fn lane_medians_are_the_median_of_each_lanes_finite_values() {
        let mut spill = Vec::new();
        for n in [1, 2, 5, 9, 24, 25, 32, 49, 81] {
            let network = Network::new(n);
            for trial in 0..50 {
                // Lane l keeps a different share of the samples (the rest are +∞).
                let values: Vec<Lanes> = (0..n)
                    .map(|k| {
                        std::array::from_fn(|l| {
                            let i = (trial * 131 + k) * LANES + l;
                            if l > 0 && (i * 7 + l).is_multiple_of(l + 2) {
                                f32::INFINITY
                            } else {
                                1.0 + noise(i)
                            }
                        })
                    })
                    .collect();
                let got = lane_medians(&mut values.clone(), network.as_ref(), &mut spill);
                for (l, &m) in got.iter().enumerate() {
                    let mut lane: Vec<f32> = values
                        .iter()
                        .map(|v| v[l])
                        .filter(|z| z.is_finite())
                        .collect();
                    let want = median(&mut lane).unwrap_or(f32::NAN);
                    assert_eq!(m.to_bits(), want.to_bits(), "n = {n}, lane {l}");
                }
            }
        }
        let mut empty = vec![[f32::INFINITY; LANES]; 9];
        let network = Network::new(9);
        assert!(lane_medians(&mut empty, network.as_ref(), &mut spill)
            .iter()
            .all(|z| z.is_nan()));
        assert!(Network::new(MAX_WIRES + 1).is_none());
    }

    #[test]
    fn framed_copy_surrounds_the_image_with_the_fill() {
        let image = Image::from_fn(5, 2, |u, v| (10 * v + u) as f32);
        let mut framed = Framed::default();
        framed.copy(&image, 2, -1.0);
        assert_eq!(framed.lanes(framed.index(0, 0)), [0.0, 1.0, 2.0, 3.0]);
        assert_eq!(framed.lanes(framed.index(3, 1)), [13.0, 14.0, -1.0, -1.0]);
        let up_left = framed.index(0, 0) - 2 * framed.stride - 2;
        assert_eq!(framed.lanes(up_left), [-1.0; LANES]);
        let offsets = framed.offsets(&[-1, 0, 1]);
        assert_eq!(offsets.len(), 9);
        let centre = framed.index(1, 1);
        let at = |k: usize| framed.lanes((centre as isize + offsets[k]) as usize)[0];
        assert_eq!((at(0), at(4), at(8)), (0.0, 11.0, -1.0));
    }
}

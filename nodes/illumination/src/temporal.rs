//! Temporal filtering of the light: exponential forgetting on the normal equations of
//! [`crate::solve`], S ← e^(−Δt/τ)·S + S_frame. The transfer rows are in the world frame (the
//! tracked pose rotates every normal), so the filtered equations accumulate the radiance samples
//! of every recent view in world space: the fit sees the normals of many frames at once — wider
//! coverage than one view, whose few normals are a single-view fit's main weakness — and a frame
//! with few samples barely moves the estimate.
//!
//! A long memory would make a switched lamp slow to follow, so the filter also restarts when a
//! frame contradicts its history (ours): with l_h the history's regularised light and l_f the
//! frame's own, the excess residual (SSE_frame(l_h) − SSE_frame(l_f)) / IcᵀIc is the share of the
//! frame's intensity energy that the history mispredicts. Sensor noise adds to both residuals
//! alike and cancels (a plain ratio of the two is pulled to 1 by noisy depth). While the light
//! stays put the share stays small (l_h was fitted to other views; it rises where the view reaches
//! new surfaces, and a restart there only costs the history); after a switch l_h predicts the
//! wrong shading everywhere. `restart_share` lies between the two (the shares are measured by
//! `tests/accuracy.rs`, `contradictions`). Above it the history is dropped, so the new lamp is
//! followed from its first frame on and τ can be long. Everything is keyed by the frame stamps
//! and the frames' own content, so the graph and the one-process pipeline agree frame for frame.
use crate::solve::NormalEquations;
use arlight_core::Stamp;

/// The filter's state: the decayed sum of past frames' normal equations.
#[derive(Debug, Clone, Default)]
pub struct TemporalFilter {
    time_constant: f64,
    restart_share: f64,
    regularization: f64,
    state: Option<(Stamp, NormalEquations)>,
    /// The forgetting factor the last update applied to the history (0: it restarted).
    last_factor: f64,
}

impl TemporalFilter {
    /// `time_constant` τ in seconds (0 keeps no memory); `restart_share` the contradiction above
    /// which a frame restarts the history (0 = never), both light fits solved with
    /// `regularization` (module [`crate::solve`]).
    pub fn new(time_constant: f64, restart_share: f64, regularization: f64) -> Self {
        Self {
            time_constant,
            restart_share,
            regularization,
            state: None,
            last_factor: 0.0,
        }
    }

    /// Forgetting factor for a step of `dt` seconds: e^(−dt/τ); 0 (restart) when time went
    /// backwards or is not finite (a replayed bag, a clock jump).
    pub fn factor(&self, dt: f64) -> f64 {
        if !(dt.is_finite() && dt >= 0.0) || self.time_constant <= 0.0 {
            return 0.0;
        }
        (-dt / self.time_constant).exp()
    }

    /// (SSE_frame(l_history) − SSE_frame(l_frame)) / IcᵀIc on the luminance channel (module
    /// docs): the share of the frame's intensity energy that the history mispredicts beyond the
    /// frame's own fit; 0 when either fit has no solution (nothing to compare: keep the history).
    pub fn contradiction(&self, history: &NormalEquations, frame: &NormalEquations) -> f64 {
        let (Some(h), Some(f)) = (
            history.solve(self.regularization),
            frame.solve(self.regularization),
        ) else {
            return 0.0;
        };
        let own = frame.sse(0, &f.l[0].map(f64::from));
        let predicted = frame.sse(0, &h.l[0].map(f64::from));
        let excess = (predicted - own) / frame.sq[0];
        if excess.is_finite() {
            excess
        } else {
            0.0
        }
    }

    /// Folds in the frame at `stamp` and returns the filtered equations.
    pub fn update(&mut self, stamp: Stamp, frame: &NormalEquations) -> &NormalEquations {
        let factor = match &self.state {
            Some((last, history)) => {
                let factor = self.factor(stamp.seconds_since(*last));
                let changed = factor > 0.0
                    && self.restart_share > 0.0
                    && self.contradiction(history, frame) > self.restart_share;
                if changed {
                    0.0
                } else {
                    factor
                }
            }
            None => 0.0,
        };
        let (last, state) = self
            .state
            .get_or_insert_with(|| (stamp, NormalEquations::default()));
        state.decay_and_add(factor, frame);
        *last = stamp;
        self.last_factor = factor;
        state
    }

    /// The factor the last [`Self::update`] multiplied the history by (0 when it restarted):
    /// other sums over the same frames (the refit of [`crate::direct`]) forget with it.
    pub fn last_factor(&self) -> f64 {
        self.last_factor
    }

    /// Forgets everything (a new sequence, a relocalisation).
    pub fn reset(&mut self) {
        self.state = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use arlight_core::sh::{basis, fibonacci_sphere, irradiance_from_radiance};
    use glam::Vec3;

    fn frame(value: f32) -> NormalEquations {
        let mut eq = NormalEquations::default();
        eq.add_row(&[1.0; 16], [value; 4]);
        eq
    }

    #[test]
    fn old_evidence_fades_with_the_time_constant() {
        let mut f = TemporalFilter::new(0.1, 0.0, 1e-3);
        f.update(Stamp::from_secs_f64(0.0), &frame(1.0));
        let mut rows = 0.0;
        for i in 1..=10 {
            rows = f
                .update(Stamp::from_secs_f64(i as f64 / 30.0), &frame(0.0))
                .rows;
        }
        // Steady state 1/(1 − e^(−1/3)) ≈ 3.53 rows; the first frame's weight is e^(−10/3).
        assert!((rows - 3.53).abs() < 0.15, "{rows}");
        let weight_of_first = f.state.as_ref().unwrap().1.sq[0];
        assert!((weight_of_first - (-10.0f64 / 3.0).exp()).abs() < 1e-9);
    }

    #[test]
    fn backwards_time_and_zero_tau_restart() {
        let mut f = TemporalFilter::new(0.1, 0.0, 1e-3);
        f.update(Stamp::from_secs_f64(5.0), &frame(1.0));
        assert_eq!(f.update(Stamp::from_secs_f64(4.0), &frame(1.0)).rows, 1.0);
        let mut none = TemporalFilter::new(0.0, 0.0, 1e-3);
        none.update(Stamp::from_secs_f64(0.0), &frame(1.0));
        assert_eq!(
            none.update(Stamp::from_secs_f64(1.0), &frame(1.0)).rows,
            1.0
        );
        f.reset();
        assert_eq!(f.update(Stamp::from_secs_f64(9.0), &frame(1.0)).rows, 1.0);
    }

    /// Unoccluded rows of the normals around `view` (a hemisphere) lit by a lamp toward `lamp`
    /// plus ambient, with a deterministic ±2% pattern of shading noise.
    fn view(view: Vec3, lamp: Vec3) -> NormalEquations {
        let mut l = basis(lamp);
        l[0] += 0.3;
        let mut eq = NormalEquations::default();
        for (i, n) in fibonacci_sphere(400).into_iter().enumerate() {
            if n.dot(view) > 0.0 {
                let t = irradiance_from_radiance(&basis(n));
                let ic: f32 = t.iter().zip(&l).map(|(a, b)| a * b).sum::<f32>().max(0.0);
                let noise = 1.0 + 0.02 * ((i * 7919 % 13) as f32 / 6.0 - 1.0);
                eq.add_row(&t, [ic * noise; 4]);
            }
        }
        eq
    }

    #[test]
    fn a_contradicting_frame_restarts_the_history_a_new_view_does_not() {
        let lamp_a = Vec3::new(-0.5, -0.4, 0.77).normalize();
        let lamp_b = Vec3::new(0.6, 0.2, 0.77).normalize();
        let views = [Vec3::new(0.0, -1.0, 0.5), Vec3::new(0.5, -1.0, 0.5)];
        let mut f = TemporalFilter::new(10.0, 0.2, 1e-3);
        let history = f
            .update(Stamp::from_secs_f64(0.0), &view(views[0], lamp_a))
            .clone();
        let same = f.contradiction(&history, &view(views[1], lamp_a));
        let switched = f.contradiction(&history, &view(views[1], lamp_b));
        assert!(same < 0.02 && switched > 0.2, "{same} {switched}");
        let rows = history.rows;
        assert!(
            f.update(Stamp::from_secs_f64(1.0 / 30.0), &view(views[1], lamp_a))
                .rows
                > 1.9 * rows * 0.99
        );
        let dt = Stamp::from_secs_f64(1.0 / 30.0).secs_f64();
        assert!((f.last_factor() - (-dt / 10.0).exp()).abs() < 1e-12);
        let after = f
            .update(Stamp::from_secs_f64(2.0 / 30.0), &view(views[1], lamp_b))
            .rows;
        assert_eq!(after, view(views[1], lamp_b).rows, "history dropped");
        assert_eq!(f.last_factor(), 0.0);
    }
}

//! Temporal filtering of the light: exponential forgetting on the normal equations of
//! [`crate::solve`], S ← e^(−Δt/τ)·S + S_frame. Filtering the evidence rather than l itself means
//! the fit sees the normals of the last few frames at once (wider coverage than one view: the
//! issue's main weakness of a single-view fit), and a frame with few samples barely moves the
//! estimate. After a lamp switch the old lamp's weight falls as e^(−Δt/τ): with the default
//! τ = 0.1 s it is 4% of its value after 10 frames at 30 Hz, so the new lamp dominates well within
//! 10 frames.
use crate::solve::NormalEquations;

/// The filter's state: the decayed sum of past frames' normal equations.
#[derive(Debug, Clone, Default)]
pub struct TemporalFilter {
    time_constant: f64,
    state: Option<(f64, NormalEquations)>,
}

impl TemporalFilter {
    /// `time_constant` τ in seconds; 0 keeps no memory.
    pub fn new(time_constant: f64) -> Self {
        Self {
            time_constant,
            state: None,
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

    /// Folds in the frame at `stamp` and returns the filtered equations.
    pub fn update(&mut self, stamp: f64, frame: &NormalEquations) -> &NormalEquations {
        let factor = match &self.state {
            Some((last, _)) => self.factor(stamp - last),
            None => 0.0,
        };
        let (last, state) = self
            .state
            .get_or_insert_with(|| (stamp, NormalEquations::default()));
        state.decay_and_add(factor, frame);
        *last = stamp;
        state
    }

    /// Forgets everything (a new sequence, a relocalisation).
    pub fn reset(&mut self) {
        self.state = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(value: f32) -> NormalEquations {
        let mut eq = NormalEquations::default();
        eq.add_row(&[1.0; 16], [value; 4]);
        eq
    }

    #[test]
    fn old_evidence_fades_with_the_time_constant() {
        let mut f = TemporalFilter::new(0.1);
        f.update(0.0, &frame(1.0));
        let mut rows = 0.0;
        for i in 1..=10 {
            rows = f.update(i as f64 / 30.0, &frame(0.0)).rows;
        }
        // Steady state 1/(1 − e^(−1/3)) ≈ 3.53 rows; the first frame's weight is e^(−10/3).
        assert!((rows - 3.53).abs() < 0.15, "{rows}");
        let weight_of_first = f.state.as_ref().unwrap().1.sq[0];
        assert!((weight_of_first - (-10.0f64 / 3.0).exp()).abs() < 1e-9);
    }

    #[test]
    fn backwards_time_and_zero_tau_restart() {
        let mut f = TemporalFilter::new(0.1);
        f.update(5.0, &frame(1.0));
        assert_eq!(f.update(4.0, &frame(1.0)).rows, 1.0);
        let mut none = TemporalFilter::new(0.0);
        none.update(0.0, &frame(1.0));
        assert_eq!(none.update(1.0, &frame(1.0)).rows, 1.0);
        f.reset();
        assert_eq!(f.update(9.0, &frame(1.0)).rows, 1.0);
    }
}

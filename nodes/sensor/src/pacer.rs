//! When each frame is due. The pacer only computes deadlines from the frame's stamp and the
//! caller's `now`; it never reads a clock or sleeps, so the node decides how to wait (a tokio
//! timer, a blocking sleep, a service call for single step) and tests run on made-up instants.
use arlight_core::Stamp;
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};

/// The `sensor.rate` modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RateMode {
    /// At the pace of the source's timestamps, times `speed`.
    #[default]
    RealTime,
    /// At `fixed_rate_hz`, whatever the timestamps say.
    Fixed,
    /// Each frame as soon as the previous one is out (the node adds back pressure).
    AsFastAsPossible,
    /// One frame per request.
    SingleStep,
}

/// A rate mode with its parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pacing {
    /// `speed` > 0: 2 plays twice as fast as recorded.
    RealTime {
        speed: f64,
    },
    Fixed {
        period: Duration,
    },
    AsFastAsPossible,
    SingleStep,
}

/// When to publish a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pace {
    /// Publish at this instant (at once if it has passed).
    At(Instant),
    /// Publish when the user asks for the next frame.
    OnRequest,
}

/// A stall longer than this (a paused process, a slow disk) re-anchors the schedule at `now`
/// instead of publishing the missed frames in a burst.
pub const MAX_LAG: Duration = Duration::from_millis(500);

/// Where the schedule started: the wall-clock instant of the anchor frame and its stamp.
#[derive(Debug, Clone, Copy)]
struct Anchor {
    wall: Instant,
    stamp: Stamp,
    /// Frames scheduled since the anchor (fixed rate counts periods).
    frames: u32,
}

/// Computes each frame's deadline for a [`Pacing`].
#[derive(Debug, Clone)]
pub struct Pacer {
    pacing: Pacing,
    anchor: Option<Anchor>,
    /// The previous frame's stamp, deadline and its gap to the one before (real time only).
    last: Option<(Stamp, Instant, Duration)>,
}

impl Pacer {
    pub fn new(pacing: Pacing) -> Self {
        Self {
            pacing,
            anchor: None,
            last: None,
        }
    }

    pub fn pacing(&self) -> Pacing {
        self.pacing
    }

    /// Forgets the schedule: the next frame is due at once (after a rewind or a pause).
    pub fn restart(&mut self) {
        self.anchor = None;
        self.last = None;
    }

    /// The deadline of the frame with `stamp` (the source's clock), given the time
    /// `now`. Call once per frame, in playback order.
    pub fn deadline(&mut self, stamp: Stamp, now: Instant) -> Pace {
        let due = match self.pacing {
            Pacing::AsFastAsPossible => now,
            Pacing::SingleStep => return Pace::OnRequest,
            Pacing::Fixed { period } => self.fixed(stamp, period, now),
            Pacing::RealTime { speed } => self.real_time(stamp, speed, now),
        };
        Pace::At(due)
    }

    fn anchor_at(&mut self, wall: Instant, stamp: Stamp) -> Instant {
        self.anchor = Some(Anchor {
            wall,
            stamp,
            frames: 0,
        });
        wall
    }

    fn fixed(&mut self, stamp: Stamp, period: Duration, now: Instant) -> Instant {
        let Some(a) = self.anchor.as_mut() else {
            return self.anchor_at(now, stamp);
        };
        a.frames += 1;
        let due = a.wall + period * a.frames;
        if now > due + MAX_LAG {
            return self.anchor_at(now, stamp);
        }
        due
    }

    fn real_time(&mut self, stamp: Stamp, speed: f64, now: Instant) -> Instant {
        let scaled = |dt: f64| Duration::from_secs_f64((dt / speed).max(0.0));
        let due = match (self.anchor, self.last) {
            (Some(a), Some((last_stamp, _, _))) if stamp > last_stamp => {
                let due = a.wall + scaled(stamp.seconds_since(a.stamp));
                if now > due + MAX_LAG {
                    self.anchor_at(now, stamp)
                } else {
                    due
                }
            }
            // Time went backwards (loop mode wrapped, or a source's clock jumped): keep the
            // rhythm by scheduling this frame one previous gap after the previous frame.
            (Some(_), Some((_, last_due, gap))) => self.anchor_at((last_due + gap).max(now), stamp),
            _ => self.anchor_at(now, stamp),
        };
        let gap = match self.last {
            Some((s, _, _)) if stamp > s => scaled(stamp.seconds_since(s)),
            Some((_, _, gap)) => gap,
            None => Duration::ZERO,
        };
        self.last = Some((stamp, due, gap));
        due
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ms(n: u64) -> Duration {
        Duration::from_millis(n)
    }

    /// Deadlines as offsets from `t0` in whole milliseconds, for stamps in seconds, asking at
    /// the `asked` offsets.
    fn offsets(p: &mut Pacer, stamps: &[f64], asked: &[u64], t0: Instant) -> Vec<Duration> {
        stamps
            .iter()
            .zip(asked)
            .map(
                |(&s, &a)| match p.deadline(Stamp::from_secs_f64(s), t0 + ms(a)) {
                    Pace::At(t) => ms(((t - t0).as_secs_f64() * 1e3).round() as u64),
                    Pace::OnRequest => panic!("not single step"),
                },
            )
            .collect()
    }

    #[test]
    fn real_time_follows_the_stamps() {
        let t0 = Instant::now();
        let mut p = Pacer::new(Pacing::RealTime { speed: 1.0 });
        let got = offsets(&mut p, &[100.0, 100.04, 100.1], &[5, 6, 7], t0);
        assert_eq!(got, vec![ms(5), ms(45), ms(105)]);
    }

    #[test]
    fn speed_scales_the_pace() {
        let t0 = Instant::now();
        let mut p = Pacer::new(Pacing::RealTime { speed: 2.0 });
        let got = offsets(&mut p, &[0.0, 0.1, 0.3], &[0, 0, 0], t0);
        assert_eq!(got, vec![ms(0), ms(50), ms(150)]);
    }

    #[test]
    fn a_small_delay_catches_up_and_a_stall_reanchors() {
        let t0 = Instant::now();
        let mut p = Pacer::new(Pacing::RealTime { speed: 1.0 });
        // Frame 1 is asked for 100 ms late: still due at 100 ms (publish at once, catch up).
        // Frame 2 is asked for 2 s late: re-anchored at now; frame 3 follows from there.
        let got = offsets(&mut p, &[0.0, 0.1, 0.2, 0.3], &[0, 200, 2200, 2210], t0);
        assert_eq!(got, vec![ms(0), ms(100), ms(2200), ms(2300)]);
    }

    #[test]
    fn a_loop_wrap_keeps_the_rhythm() {
        let t0 = Instant::now();
        let mut p = Pacer::new(Pacing::RealTime { speed: 1.0 });
        let got = offsets(&mut p, &[5.0, 5.05, 5.1, 5.0, 5.05], &[0, 0, 0, 0, 0], t0);
        assert_eq!(got, vec![ms(0), ms(50), ms(100), ms(150), ms(200)]);
    }

    #[test]
    fn fixed_rate_ignores_the_stamps() {
        let t0 = Instant::now();
        let mut p = Pacer::new(Pacing::Fixed { period: ms(100) });
        let got = offsets(&mut p, &[0.0, 7.0, 7.001, 3.0], &[10, 20, 30, 40], t0);
        assert_eq!(got, vec![ms(10), ms(110), ms(210), ms(310)]);
        // Asked 1 s after frame 4 was due: a new schedule from now.
        let got = offsets(&mut p, &[0.0, 0.0], &[1400, 1400], t0);
        assert_eq!(got, vec![ms(1400), ms(1500)]);
    }

    #[test]
    fn as_fast_as_possible_is_now_and_single_step_waits() {
        let t0 = Instant::now();
        let mut p = Pacer::new(Pacing::AsFastAsPossible);
        assert_eq!(
            offsets(&mut p, &[0.0, 10.0], &[3, 4], t0),
            vec![ms(3), ms(4)]
        );
        let mut p = Pacer::new(Pacing::SingleStep);
        assert_eq!(p.deadline(Stamp::from_secs_f64(0.0), t0), Pace::OnRequest);
    }

    #[test]
    fn restart_starts_a_new_schedule() {
        let t0 = Instant::now();
        let mut p = Pacer::new(Pacing::RealTime { speed: 1.0 });
        offsets(&mut p, &[0.0, 0.5], &[0, 0], t0);
        p.restart();
        assert_eq!(
            offsets(&mut p, &[0.0, 0.5], &[900, 900], t0),
            vec![ms(900), ms(1400)]
        );
    }
}

//! When each output stream of a run is due, on the grid of steps `dt` (sim time): the plan's
//! [`Streams`] decide it, the loop asks a [`StreamClock`] at every step of the run and tells
//! the observer the answer ([`Due`]).
//!
//! | stream | due at | rule |
//! |---|---|---|
//! | record (`Observer::tick`: state, distribution, measurement) | `record.rate_hz` | [`Schedule`] |
//! | visual (`Observer::visual`: `/tf`) | `record.visual_rate_hz` | [`Schedule`] |
//! | force ellipsoids and arrows (`/viz/*`) | recorded ticks, at most `record.visual_rate_hz` | a recorded tick at least one visual period less half a step after the last taken one |
//! | scene (`/scene/static`) | visual ticks, every [`SCENE_RESEND_S`] | a visual tick at least [`SCENE_RESEND_S`] after the last taken one |
//!
//! The first tick of each stream is step 0 of the run.

/// Seconds of sim time between two sends of the scene's geometry (`/scene/static`), so a
/// viewer that opens the recording anywhere (or seeks) finds the geometry within this time.
pub const SCENE_RESEND_S: f64 = 1.0;

/// Ticks at `rate_hz` of sim time on a grid of steps `dt`: step `i` (time `i dt`) is a tick
/// when it is the first step at or after a multiple of `1 / rate_hz`, so a run of T seconds
/// has `1 + floor((T / dt - 1) rate_hz dt)` ticks (`T rate_hz` when that is whole), one per
/// step when the rate exceeds `1 / dt`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Schedule {
    /// Ticks per step, `rate_hz dt`.
    per_step: f64,
}

impl Schedule {
    /// `rate_hz` (> 0) on steps of `dt` seconds.
    pub fn new(rate_hz: f64, dt: f64) -> Schedule {
        Schedule { per_step: rate_hz * dt }
    }

    /// Whether step `i` is a tick.
    pub fn is_tick(&self, i: usize) -> bool {
        if i == 0 || self.per_step >= 1.0 {
            return true;
        }
        // Tick k is due at step k / per_step; step i takes it when i-1 < k / per_step <= i,
        // i.e. when floor(i per_step) > floor((i-1) per_step).
        let k = |j: f64| (j * self.per_step + 1e-9).floor();
        k(i as f64) > k(i as f64 - 1.0)
    }
}

/// The fewest whole steps covering `steps` (a tolerance of 1e-6 step absorbs the rounding
/// of `1 / dt`), at least 1.
fn whole_steps(steps: f64) -> usize {
    ((steps - 1e-6).ceil() as usize).max(1)
}

/// Which streams of the observer are due at one step of the run (module docs).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Due {
    /// A recorded tick: the step is measured against MuJoCo and `Observer::tick` is called.
    pub record: bool,
    /// A visual tick: `Observer::visual` is called (transforms).
    pub visual: bool,
    /// The force ellipsoids and arrows are drawn (only on recorded ticks).
    pub viz: bool,
    /// The scene's geometry is sent again (only on visual ticks).
    pub scene: bool,
}

/// The plan's decision on every stream of a run (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Streams {
    /// Recorded ticks: `record.rate_hz`.
    pub record: Schedule,
    /// Visual ticks: `record.visual_rate_hz`.
    pub visual: Schedule,
    /// Fewest steps between two drawings of the ellipsoids and arrows: one visual period
    /// `1 / visual_rate_hz` less half a step, in whole steps.
    pub viz_gap: usize,
    /// Fewest steps between two sends of the scene: [`SCENE_RESEND_S`] in whole steps.
    pub scene_gap: usize,
}

impl Streams {
    /// The streams of a run with `record.rate_hz = rate_hz` and `record.visual_rate_hz =
    /// visual_rate_hz` (both > 0) on steps of `dt` seconds.
    pub fn new(rate_hz: f64, visual_rate_hz: f64, dt: f64) -> Streams {
        Streams {
            record: Schedule::new(rate_hz, dt),
            visual: Schedule::new(visual_rate_hz, dt),
            viz_gap: whole_steps(1.0 / (visual_rate_hz * dt) - 0.5),
            scene_gap: whole_steps(SCENE_RESEND_S / dt),
        }
    }

    /// A clock at the start of the run.
    pub fn clock(&self) -> StreamClock {
        StreamClock { streams: *self, last_viz: None, last_scene: None }
    }
}

/// The running state of [`Streams`] over one run: when the thinned streams were last taken.
#[derive(Debug, Clone)]
pub struct StreamClock {
    streams: Streams,
    last_viz: Option<usize>,
    last_scene: Option<usize>,
}

impl StreamClock {
    /// What is due at step `step` of the run. Call once per step, in order (the thinned
    /// streams remember the last step they were taken).
    pub fn due(&mut self, step: usize) -> Due {
        let s = &self.streams;
        let record = s.record.is_tick(step);
        let visual = s.visual.is_tick(step);
        let after = |last: Option<usize>, gap: usize| last.is_none_or(|l| step >= l + gap);
        let viz = record && after(self.last_viz, s.viz_gap);
        let scene = visual && after(self.last_scene, s.scene_gap);
        if viz {
            self.last_viz = Some(step);
        }
        if scene {
            self.last_scene = Some(step);
        }
        Due { record, visual, viz, scene }
    }
}

#[cfg(test)]
mod tests {
    use super::{Schedule, Streams};

    #[test]
    fn schedule_counts_match_the_rate() {
        for (rate, dt, steps, want) in [(60.0, 0.001, 10_000, 600), (100.0, 0.001, 10_000, 1000), (60.0, 0.002, 5_000, 600), (2000.0, 0.001, 50, 50), (7.0, 0.001, 1000, 7)] {
            let s = Schedule::new(rate, dt);
            let n = (0..steps).filter(|&i| s.is_tick(i)).count();
            assert_eq!(n, want, "rate {rate} dt {dt}");
        }
        // 60 Hz on 1 ms steps: gaps of 16 or 17 steps.
        let s = Schedule::new(60.0, 0.001);
        let ticks: Vec<usize> = (0..1000).filter(|&i| s.is_tick(i)).collect();
        assert!(ticks.windows(2).all(|w| (16..=17).contains(&(w[1] - w[0]))), "{ticks:?}");
    }

    /// The oracle: the thinning stated in sim time, integer nanoseconds of the accumulated
    /// clock (`t += dt` each step, as MuJoCo's), taking a base tick when `t + dt / 2 >=
    /// last + period` (ellipsoids) or `t >= last + 1 s` (scene).
    fn thinned_by_time(base: &[usize], dt: f64, period_s: f64, half_step: bool) -> Vec<usize> {
        let ns = |t: f64| (t * 1e9).round() as u64;
        let (period, half) = (ns(period_s), if half_step { ns(0.5 * dt) } else { 0 });
        let mut t = 0.0;
        let mut times = Vec::new();
        let last_step = base.last().copied().unwrap_or(0);
        for _ in 0..=last_step {
            times.push(ns(t));
            t += dt;
        }
        let mut last: Option<u64> = None;
        let mut out = Vec::new();
        for &i in base {
            let ti = times[i];
            if last.is_none_or(|l| ti + half >= l + period) {
                last = Some(ti);
                out.push(i);
            }
        }
        out
    }

    #[test]
    fn thinned_streams_match_the_rule_in_sim_time() {
        for (rate, visual, dt) in [(100.0, 60.0, 0.001), (100.0, 60.0, 0.002), (200.0, 30.0, 0.001), (1000.0, 60.0, 0.001), (100.0, 60.0, 0.003), (50.0, 40.0, 0.0025), (100.0, 2000.0, 0.001), (7.0, 60.0, 0.001), (100.0, 100.0, 0.001), (60.0, 60.0, 0.001), (30.0, 60.0, 0.0005)] {
            let streams = Streams::new(rate, visual, dt);
            let steps = (10.0 / dt).round() as usize;
            let mut clock = streams.clock();
            let due: Vec<_> = (0..steps).map(|i| clock.due(i)).collect();
            let pick = |f: fn(&super::Due) -> bool| -> Vec<usize> { (0..steps).filter(|&i| f(&due[i])).collect() };
            let (record, vis) = (pick(|d| d.record), pick(|d| d.visual));
            assert_eq!(record, (0..steps).filter(|&i| streams.record.is_tick(i)).collect::<Vec<_>>());
            assert_eq!(vis, (0..steps).filter(|&i| streams.visual.is_tick(i)).collect::<Vec<_>>());
            let case = format!("rate {rate} visual {visual} dt {dt}");
            assert_eq!(pick(|d| d.viz), thinned_by_time(&record, dt, 1.0 / visual, true), "{case}");
            assert_eq!(pick(|d| d.scene), thinned_by_time(&vis, dt, super::SCENE_RESEND_S, false), "{case}");
        }
        // The shipped rates (100 Hz, 60 Hz, 1 ms): ellipsoids every other recorded tick
        // (50 per second), the scene once per second.
        let mut clock = Streams::new(100.0, 60.0, 0.001).clock();
        let due: Vec<_> = (0..2000).map(|i| clock.due(i)).collect();
        assert_eq!(due.iter().filter(|d| d.viz).count(), 100);
        assert_eq!(due.iter().filter(|d| d.scene).count(), 2);
        assert!(due.iter().all(|d| (!d.viz || d.record) && (!d.scene || d.visual)));
    }
}

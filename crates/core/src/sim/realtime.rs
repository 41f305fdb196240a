//! Pacing a loop by the wall clock: the monotonic clock's deadlines, the lateness of
//! each wake-up (the jitter) and the loop's own compute time, in fixed histograms (no
//! allocation after `new`), and the overruns. Lockstep mode (simulated time advances
//! only when a client grants steps) lives with the caller; a `Pacer` is only for the
//! wall clock.

use std::time::{Duration, Instant};

use serde::Serialize;

/// A histogram of durations in microsecond bins up to `BINS` µs (the last bin holds the rest).
#[derive(Debug, Clone)]
pub struct Histogram {
    bins: Box<[u32; BINS]>,
    count: u64,
    max_us: f64,
}

const BINS: usize = 20_000;

impl Default for Histogram {
    fn default() -> Self {
        Histogram { bins: Box::new([0; BINS]), count: 0, max_us: 0.0 }
    }
}

impl Histogram {
    pub fn record(&mut self, d: Duration) {
        let us = d.as_secs_f64() * 1e6;
        self.bins[(us as usize).min(BINS - 1)] += 1;
        self.count += 1;
        self.max_us = self.max_us.max(us);
    }

    /// The q-quantile (0..1) in µs, to the bin's upper edge.
    pub fn quantile_us(&self, q: f64) -> f64 {
        if self.count == 0 {
            return 0.0;
        }
        let rank = (q * self.count as f64).ceil().max(1.0) as u64;
        let mut seen = 0u64;
        for (k, n) in self.bins.iter().enumerate() {
            seen += *n as u64;
            if seen >= rank {
                return (k + 1) as f64;
            }
        }
        self.max_us
    }

    pub fn count(&self) -> u64 {
        self.count
    }

    pub fn max_us(&self) -> f64 {
        self.max_us
    }
}

/// The figures a paced loop reports.
#[derive(Debug, Clone, Copy, Default, Serialize, PartialEq)]
pub struct LoopFigures {
    pub periods: u64,
    /// Periods whose work ended after the next deadline.
    pub overruns: u64,
    /// The worst lateness, in periods (an overrun of more than one period skipped a deadline).
    pub worst_overrun_periods: f64,
    pub jitter_p50_us: f64,
    pub jitter_p99_us: f64,
    pub jitter_max_us: f64,
    pub compute_p50_us: f64,
    pub compute_p99_us: f64,
    pub compute_max_us: f64,
    /// Simulated time over wall time since the start, against the speed asked for.
    pub achieved_speed: f64,
}

/// Wakes a loop at period / speed on the monotonic clock and measures it.
pub struct Pacer {
    period: Duration,
    started: Instant,
    next: Instant,
    woke: Instant,
    jitter: Histogram,
    compute: Histogram,
    overruns: u64,
    worst_overrun: f64,
    periods: u64,
    simulated_period_s: f64,
}

impl Pacer {
    /// `simulated_period_s` of simulated time per wake-up, at `speed` times real time.
    pub fn new(simulated_period_s: f64, speed: f64) -> Self {
        let period = Duration::from_secs_f64(simulated_period_s / speed);
        let now = Instant::now();
        Pacer {
            period,
            started: now,
            next: now + period,
            woke: now,
            jitter: Histogram::default(),
            compute: Histogram::default(),
            overruns: 0,
            worst_overrun: 0.0,
            periods: 0,
            simulated_period_s,
        }
    }

    /// Ends a period's work and sleeps to the next deadline (sleep, then a short spin for
    /// the last 100 µs, which the kernel's timer slack would overshoot). A loop that is
    /// late does not sleep and does not try to catch up by bursts: its deadlines move on.
    pub fn wait(&mut self) {
        let done = Instant::now();
        self.compute.record(done - self.woke);
        self.periods += 1;
        if done > self.next {
            self.overruns += 1;
            let late = (done - self.next).as_secs_f64() / self.period.as_secs_f64();
            self.worst_overrun = self.worst_overrun.max(late);
            // skip the deadlines that have passed
            let missed = ((done - self.next).as_nanos() / self.period.as_nanos().max(1)) as u32 + 1;
            self.next += self.period * missed;
        }
        let spin = Duration::from_micros(100);
        let now = Instant::now();
        if self.next > now + spin {
            std::thread::sleep(self.next - now - spin);
        }
        while Instant::now() < self.next {
            std::hint::spin_loop();
        }
        self.woke = Instant::now();
        self.jitter.record(self.woke - self.next);
        self.next += self.period;
    }

    pub fn figures(&self) -> LoopFigures {
        let wall = self.started.elapsed().as_secs_f64();
        LoopFigures {
            periods: self.periods,
            overruns: self.overruns,
            worst_overrun_periods: self.worst_overrun,
            jitter_p50_us: self.jitter.quantile_us(0.5),
            jitter_p99_us: self.jitter.quantile_us(0.99),
            jitter_max_us: self.jitter.max_us(),
            compute_p50_us: self.compute.quantile_us(0.5),
            compute_p99_us: self.compute.quantile_us(0.99),
            compute_max_us: self.compute.max_us(),
            achieved_speed: if wall > 0.0 { self.periods as f64 * self.simulated_period_s / wall } else { 0.0 },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_come_from_the_bins() {
        let mut h = Histogram::default();
        for us in 1..=100 {
            h.record(Duration::from_micros(us));
        }
        assert_eq!(h.quantile_us(0.5), 51.0);
        assert_eq!(h.quantile_us(0.99), 100.0);
        assert_eq!(h.max_us(), 100.0);
    }
}

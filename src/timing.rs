//! Wall time per step, for `-v` and the batch report.

use std::time::Instant;

/// Seconds per named step, each timed from the end of the step before it.
pub(crate) struct Laps {
    clock: Instant,
    laps: Vec<(&'static str, f64)>,
}

impl Laps {
    /// Starts the clock on the first step.
    pub(crate) fn start() -> Laps {
        Laps {
            clock: Instant::now(),
            laps: Vec::new(),
        }
    }
    /// Ends the step `name` and starts the next.
    pub(crate) fn lap(&mut self, name: &'static str) {
        self.laps.push((name, self.clock.elapsed().as_secs_f64()));
        self.clock = Instant::now();
    }
    /// The steps in running order.
    pub(crate) fn into_vec(self) -> Vec<(&'static str, f64)> {
        self.laps
    }
}

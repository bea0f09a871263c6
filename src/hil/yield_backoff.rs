//! A lockstep side's yield on one core, and when it stops yielding.
//!
//! On one core at one SCHED_FIFO priority, armhil's plant and armhil-controller hand the core
//! to each other with `sched_yield` ([`Waiting::YieldThenSleep`]). A peer that does not yield
//! back (a controller that sleeps in `armhil_wait_state`, C or Python through libarmhil; a
//! thread of a lower priority on that core, such as a bridge's, that carries the samples)
//! cannot run while this side yields, so each answer would come only after the whole window.
//! Each side sees that: [`LATE_IN_A_ROW`] answers in a row that came after the window end the
//! yielding for [`SLEEP_TICKS`] ticks, then it tries again. One late answer does not: the
//! plant's status line, once a simulated second, or a page fault can delay one turn.

use crate::timing::monotonic_ns;
use crate::transport::Waiting;

/// Ticks a lockstep side sleeps at once after yields its peer did not answer.
pub const SLEEP_TICKS: u32 = 1000;
/// Answers in a row after the yield window that make a side sleep at once.
pub const LATE_IN_A_ROW: u32 = 3;

/// How the next lockstep wait goes: as configured, or sleeping while backed off.
#[derive(Clone, Copy, Debug)]
pub struct YieldBackoff {
    configured: Waiting,
    /// Waits left to sleep at once.
    sleeping_for: u32,
    /// Answers in a row that came after the yield window.
    late: u32,
}

impl YieldBackoff {
    pub fn new(configured: Waiting) -> Self {
        YieldBackoff {
            configured,
            sleeping_for: 0,
            late: 0,
        }
    }

    /// How to wait for the next answer.
    pub fn next(&mut self) -> Waiting {
        if self.sleeping_for > 0 {
            self.sleeping_for -= 1;
            return Waiting::Sleep;
        }
        self.configured
    }

    /// An answer to a wait that went as `used` and began at `began_ns` (monotonic) arrived
    /// now: [`YieldBackoff::answered`] with the time waited, read only for a yield (the other
    /// ways of waiting pay no clock read for it).
    pub fn answered_since(&mut self, used: Waiting, began_ns: u64) {
        if matches!(used, Waiting::YieldThenSleep { .. }) {
            self.answered(used, monotonic_ns().saturating_sub(began_ns));
        }
    }

    /// The answer to a wait that went as `used` came `waited_ns` after the wait began: past a
    /// yield window [`LATE_IN_A_ROW`] times in a row, the peer does not yield back, and the
    /// next waits sleep at once.
    pub fn answered(&mut self, used: Waiting, waited_ns: u64) {
        let Waiting::YieldThenSleep { window_ns } = used else {
            return;
        };
        if waited_ns <= window_ns {
            self.late = 0;
            return;
        }
        self.late += 1;
        if self.late >= LATE_IN_A_ROW {
            self.late = 0;
            self.sleeping_for = SLEEP_TICKS;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const YIELD: Waiting = Waiting::YieldThenSleep { window_ns: 50_000 };

    #[test]
    fn answers_past_the_window_in_a_row_sleep_for_a_while_then_yield_again() {
        let mut backoff = YieldBackoff::new(YIELD);
        assert_eq!(backoff.next(), YIELD);
        backoff.answered(YIELD, 4_000);
        assert_eq!(backoff.next(), YIELD, "answered while yielding: go on");
        for _ in 0..3 {
            for _ in 1..LATE_IN_A_ROW {
                backoff.answered(YIELD, 80_000);
                assert_eq!(
                    backoff.next(),
                    YIELD,
                    "late, but not {LATE_IN_A_ROW} in a row"
                );
            }
            backoff.answered(YIELD, 4_000);
        }
        for _ in 0..LATE_IN_A_ROW {
            backoff.answered(YIELD, 80_000);
        }
        for _ in 0..SLEEP_TICKS {
            let used = backoff.next();
            assert_eq!(used, Waiting::Sleep);
            backoff.answered(used, 80_000);
        }
        assert_eq!(backoff.next(), YIELD, "tried again after SLEEP_TICKS");
        // Timed from a start long past, each answer is late.
        for _ in 0..LATE_IN_A_ROW {
            backoff.answered_since(YIELD, 0);
        }
        assert_eq!(backoff.next(), Waiting::Sleep);
    }

    #[test]
    fn other_ways_of_waiting_are_left_as_they_are() {
        for waiting in [
            Waiting::Sleep,
            Waiting::Spin,
            Waiting::SpinThenSleep { window_ns: 50_000 },
        ] {
            let mut backoff = YieldBackoff::new(waiting);
            backoff.answered(waiting, 10_000_000);
            backoff.answered_since(waiting, 0);
            assert_eq!(backoff.next(), waiting);
        }
    }
}

//! The plant's miss/fault state machine: `max_consecutive` deadline misses in a row, whatever
//! their cause (no torque, a wrong one, the plant's own overrun), fault the plant, which then
//! brakes; the next answer resumes it when resuming is allowed.

/// What a tick did to the state machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MissEvent {
    /// Nothing changed state.
    None,
    /// This miss was the `max_consecutive`-th in a row: the plant faults (brakes) from now on.
    Faulted,
    /// An answer ended a fault: the plant is controlled again.
    Resumed,
}

/// Consecutive misses and the fault they cause.
#[derive(Clone, Copy, Debug)]
pub struct MissTracker {
    max_consecutive: u32,
    resume_after_fault: bool,
    consecutive: u32,
    faulted: bool,
}

impl MissTracker {
    pub fn new(max_consecutive: u32, resume_after_fault: bool) -> Self {
        MissTracker {
            max_consecutive: max_consecutive.max(1),
            resume_after_fault,
            consecutive: 0,
            faulted: false,
        }
    }

    /// Whether the plant is braked now.
    pub fn faulted(&self) -> bool {
        self.faulted
    }

    /// Misses in a row so far.
    pub fn consecutive(&self) -> u32 {
        self.consecutive
    }

    /// A torque arrived in time.
    pub fn answered(&mut self) -> MissEvent {
        self.consecutive = 0;
        if self.faulted && self.resume_after_fault {
            self.faulted = false;
            MissEvent::Resumed
        } else {
            MissEvent::None
        }
    }

    /// A tick without a valid torque in time.
    pub fn missed(&mut self) -> MissEvent {
        self.consecutive = self.consecutive.saturating_add(1);
        if !self.faulted && self.consecutive >= self.max_consecutive {
            self.faulted = true;
            MissEvent::Faulted
        } else {
            MissEvent::None
        }
    }

    /// `ticks` missed at once (the plant slept through them): as many misses; if they reach
    /// the threshold the fault is entered before the first of them is integrated, so a stall
    /// longer than the threshold brakes at once.
    pub fn missed_many(&mut self, ticks: u64) -> MissEvent {
        let total = u64::from(self.consecutive) + ticks;
        self.consecutive = total.min(u64::from(u32::MAX)) as u32;
        if !self.faulted && total >= u64::from(self.max_consecutive) {
            self.faulted = true;
            MissEvent::Faulted
        } else {
            MissEvent::None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn twenty_misses_in_a_row_fault_and_an_answer_resumes() {
        let mut t = MissTracker::new(20, true);
        for _ in 0..19 {
            assert_eq!(t.missed(), MissEvent::None);
        }
        assert!(!t.faulted());
        assert_eq!(t.missed(), MissEvent::Faulted);
        assert!(t.faulted());
        assert_eq!(t.missed(), MissEvent::None, "a fault is entered once");
        assert_eq!(t.answered(), MissEvent::Resumed);
        assert!(!t.faulted());
        assert_eq!(t.consecutive(), 0);
    }

    #[test]
    fn an_answer_between_misses_restarts_the_count() {
        let mut t = MissTracker::new(3, true);
        t.missed();
        t.missed();
        t.answered();
        t.missed();
        t.missed();
        assert!(!t.faulted());
        assert_eq!(t.missed(), MissEvent::Faulted);
    }

    #[test]
    fn without_resume_a_fault_holds() {
        let mut t = MissTracker::new(2, false);
        t.missed();
        t.missed();
        assert_eq!(t.answered(), MissEvent::None);
        assert!(t.faulted());
    }

    #[test]
    fn a_long_stall_faults_at_once_and_short_ones_add_up() {
        let mut t = MissTracker::new(20, true);
        assert_eq!(t.missed_many(500), MissEvent::Faulted);
        assert!(t.faulted());
        let mut t = MissTracker::new(20, true);
        assert_eq!(t.missed_many(10), MissEvent::None);
        assert_eq!(t.missed_many(9), MissEvent::None);
        assert_eq!(
            t.missed(),
            MissEvent::Faulted,
            "overrun ticks count toward the fault"
        );
        let mut t = MissTracker::new(20, true);
        assert_eq!(t.missed_many(0), MissEvent::None);
        assert_eq!(t.consecutive(), 0);
    }
}

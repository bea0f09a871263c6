//! The `[hil]` table of a scenario: how plant and controller run as separate processes.

use serde::Deserialize;

use crate::transport::Waiting;

/// Realtime: the plant owns a 1 kHz clock and a deadline. Lockstep: the plant waits for every
/// torque, as fast as the pair can go (bit-identical to `armhil sim`).
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Deserialize, serde::Serialize, Default, clap::ValueEnum,
)]
#[serde(rename_all = "snake_case")]
pub enum HilMode {
    #[default]
    Realtime,
    Lockstep,
}

/// What the plant applies when the torque misses its deadline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, serde::Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum MissPolicy {
    #[default]
    HoldLast,
    Zero,
}

/// HIL settings (`[hil]`); every field has a default.
#[derive(Clone, Debug, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct HilConfig {
    pub mode: HilMode,
    /// Torque deadline after the state is published, µs.
    pub deadline_us: u64,
    pub on_miss: MissPolicy,
    /// Consecutive misses that fault the plant (it brakes and holds position).
    pub max_consecutive_misses: u32,
    /// Resume stepping when a controller answers again after a fault.
    pub resume_after_fault: bool,
    /// The run fails (non-zero exit) below this share of ticks answered in time, %.
    pub required_compliance_percent: f64,
    /// Spin on the subscriber instead of blocking on events (dedicated cores only).
    pub busy_poll: bool,
    /// Sleep until this long before each tick, then spin; 0 = plain clock_nanosleep, µs.
    pub spin_us: u64,
    /// Tick phase relative to the millisecond grid, µs (off the kernel's 250 Hz tick).
    pub phase_offset_us: u64,
    /// CPU for the plant and for the controller (none: no pinning).
    pub plant_cpu: Option<usize>,
    pub controller_cpu: Option<usize>,
    /// Lockstep on events: the controller runs on the plant's CPU. The two take turns
    /// anyway (no deadline, no overlap), and a same-core wake-up costs less than a
    /// cross-core one; the other core is left to the recorder, whose trajectory.csv and
    /// run.mcap cost about as much per tick as the loop (benches/README.md, "Lockstep
    /// across two cores, spinning for the answer"). Ignored with busy-polling (two spinning
    /// processes need two cores) and when `--controller-cpu` is given.
    pub lockstep_same_core: bool,
    /// Lockstep: how long a side looks for its answer before it sleeps on the event, µs (0:
    /// it sleeps at once). The answer to a lockstep sample usually comes within a few µs
    /// (the peer's step or update), so neither side pays a wake-up; a peer slower than this
    /// costs the window and then the wake-up.
    /// - On two cores (`--controller-cpu`) a side spins on its subscriber.
    /// - On one core (the default) it yields the core between looks, and the controller
    ///   takes the plant's SCHED_FIFO priority, so that each yield hands the core to the
    ///   peer (see [`HilConfig::effective_controller_priority`]).
    ///
    /// Not used unpinned (`--no-rt`), on one core without SCHED_FIFO, nor in realtime mode.
    pub lockstep_spin_us: u64,
    /// SCHED_FIFO priorities (none: SCHED_OTHER).
    pub plant_priority: Option<i32>,
    pub controller_priority: Option<i32>,
    pub lock_memory: bool,
    /// Hold /dev/cpu_dma_latency at 0 during the run.
    pub cpu_dma_latency: bool,
    /// The controller gives up when no state arrives for this long, ms.
    pub plant_timeout_ms: u64,
    /// Both sides wait this long for their peer at start, ms.
    pub startup_timeout_ms: u64,
    /// One status line per this many seconds of run time (0: none).
    pub status_interval_s: f64,
}

impl HilConfig {
    /// The controller's CPU for this run: `controller_cpu`, or the plant's in lockstep on
    /// events (see `lockstep_same_core`).
    pub fn effective_controller_cpu(&self) -> Option<usize> {
        if self.mode == HilMode::Lockstep && !self.busy_poll && self.lockstep_same_core {
            self.plant_cpu.or(self.controller_cpu)
        } else {
            self.controller_cpu
        }
    }

    /// Whether the plant and the controller are placed on one CPU (then they take turns, and
    /// nothing the plant does while it waits overlaps the controller's work).
    pub fn shares_a_core(&self) -> bool {
        self.plant_cpu.is_some() && self.plant_cpu == self.effective_controller_cpu()
    }

    /// Whether the two sides take turns on one core at one SCHED_FIFO priority, yielding it to
    /// each other for up to `lockstep_spin_us` before they sleep (lockstep only).
    fn yields_the_core(&self) -> bool {
        self.mode == HilMode::Lockstep
            && !self.busy_poll
            && self.shares_a_core()
            && self.plant_priority.is_some()
            && self.lockstep_spin_us > 0
    }

    /// The controller's SCHED_FIFO priority for this run: `controller_priority`, or the
    /// plant's when the two yield one core to each other (a yield hands the core only to a
    /// thread of the same priority or higher, and a higher one would preempt the plant).
    pub fn effective_controller_priority(&self) -> Option<i32> {
        if self.yields_the_core() {
            self.plant_priority
        } else {
            self.controller_priority
        }
    }

    /// How each side waits for the other's sample: spinning with busy-polling; in lockstep,
    /// for `lockstep_spin_us` first, spinning on two distinct pinned cores or yielding one
    /// core (see `lockstep_spin_us`); else sleeping at once (realtime, unpinned).
    pub fn waiting(&self) -> Waiting {
        let two_cores = self.plant_cpu.is_some()
            && self.effective_controller_cpu().is_some()
            && !self.shares_a_core();
        let window_ns = self.lockstep_spin_us * 1000;
        if self.busy_poll {
            Waiting::Spin
        } else if self.mode == HilMode::Lockstep && two_cores && window_ns > 0 {
            Waiting::SpinThenSleep { window_ns }
        } else if self.yields_the_core() {
            Waiting::YieldThenSleep { window_ns }
        } else {
            Waiting::Sleep
        }
    }

    /// The same without real-time settings: no pinning, no SCHED_FIFO, no mlockall, no
    /// PM-QoS (`--no-rt`; for a process that applies its own, or shares the cores).
    pub fn without_rt(self) -> Self {
        HilConfig {
            plant_cpu: None,
            controller_cpu: None,
            plant_priority: None,
            controller_priority: None,
            lock_memory: false,
            cpu_dma_latency: false,
            ..self
        }
    }
}

impl Default for HilConfig {
    fn default() -> Self {
        HilConfig {
            mode: HilMode::Realtime,
            deadline_us: 500,
            on_miss: MissPolicy::HoldLast,
            max_consecutive_misses: 20,
            resume_after_fault: true,
            required_compliance_percent: 99.0,
            busy_poll: false,
            spin_us: 50,
            phase_offset_us: 500,
            plant_cpu: Some(0),
            controller_cpu: Some(1),
            lockstep_same_core: true,
            lockstep_spin_us: 50,
            plant_priority: Some(80),
            controller_priority: Some(70),
            lock_memory: true,
            cpu_dma_latency: true,
            plant_timeout_ms: 1000,
            startup_timeout_ms: 10_000,
            status_interval_s: 1.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lockstep_shares_the_plants_core_yields_it_there_and_spins_on_two() {
        let realtime = HilConfig::default();
        assert_eq!(realtime.effective_controller_cpu(), Some(1));
        assert_eq!(realtime.waiting(), Waiting::Sleep);
        let lockstep = HilConfig {
            mode: HilMode::Lockstep,
            ..HilConfig::default()
        };
        assert_eq!(lockstep.effective_controller_cpu(), Some(0));
        assert!(lockstep.shares_a_core());
        assert_eq!(
            lockstep.waiting(),
            Waiting::YieldThenSleep { window_ns: 50_000 },
            "a spin would keep the peer off the core: a yield hands it over"
        );
        assert_eq!(lockstep.effective_controller_priority(), Some(80));
        assert_eq!(realtime.effective_controller_priority(), Some(70));
        let one_core_no_yield = HilConfig {
            lockstep_spin_us: 0,
            ..lockstep.clone()
        };
        assert_eq!(one_core_no_yield.waiting(), Waiting::Sleep);
        assert_eq!(one_core_no_yield.effective_controller_priority(), Some(70));
        let one_core_other = HilConfig {
            plant_priority: None,
            ..lockstep.clone()
        };
        assert_eq!(one_core_other.waiting(), Waiting::Sleep, "no SCHED_FIFO");
        // `--controller-cpu 1`: the user's placement wins, and each side spins for its answer.
        let two_cores = HilConfig {
            lockstep_same_core: false,
            ..lockstep.clone()
        };
        assert_eq!(two_cores.effective_controller_cpu(), Some(1));
        assert!(!two_cores.shares_a_core());
        assert_eq!(
            two_cores.waiting(),
            Waiting::SpinThenSleep { window_ns: 50_000 }
        );
        assert_eq!(two_cores.effective_controller_priority(), Some(70));
        let no_spin = HilConfig {
            lockstep_spin_us: 0,
            ..two_cores.clone()
        };
        assert_eq!(no_spin.waiting(), Waiting::Sleep);
        let placed_on_one = HilConfig {
            controller_cpu: Some(0),
            ..two_cores.clone()
        };
        assert!(placed_on_one.shares_a_core());
        assert_eq!(
            placed_on_one.waiting(),
            Waiting::YieldThenSleep { window_ns: 50_000 }
        );
        for mode in [HilMode::Realtime, HilMode::Lockstep] {
            let spinning = HilConfig {
                mode,
                busy_poll: true,
                ..HilConfig::default()
            };
            assert_eq!(spinning.effective_controller_cpu(), Some(1));
            assert!(!spinning.shares_a_core());
            assert_eq!(spinning.waiting(), Waiting::Spin);
        }
        let unpinned = two_cores.without_rt();
        assert_eq!(unpinned.effective_controller_cpu(), None);
        assert!(!unpinned.shares_a_core());
        assert_eq!(
            unpinned.waiting(),
            Waiting::Sleep,
            "unpinned, both may share a core"
        );
        assert_eq!(lockstep.clone().without_rt().waiting(), Waiting::Sleep);
        assert_eq!(lockstep.without_rt().effective_controller_priority(), None);
    }
}

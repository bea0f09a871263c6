//! CLOCK_MONOTONIC time, absolute sleeps and the sleep-then-spin wait.

/// Now on CLOCK_MONOTONIC, ns.
#[inline]
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes the timespec we pass; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Sleeps until the absolute CLOCK_MONOTONIC time `deadline_ns` (clock_nanosleep with
/// TIMER_ABSTIME, restarted after signals unless `interrupted` says to stop).
pub fn sleep_until_ns(deadline_ns: u64, interrupted: &dyn Fn() -> bool) {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    loop {
        // SAFETY: plain syscall with a valid timespec; no remaining-time output with ABSTIME.
        let rc = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                std::ptr::null_mut(),
            )
        };
        if rc != libc::EINTR || interrupted() {
            return;
        }
    }
}

/// How the plant waits for its next tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TickWait {
    /// clock_nanosleep to the deadline.
    Sleep,
    /// clock_nanosleep to `spin_ns` before the deadline, then spin on the clock.
    SleepThenSpin { spin_ns: u64 },
}

/// Waits until `deadline_ns`; returns the wake-up time.
#[inline]
pub fn wait_until(deadline_ns: u64, how: TickWait, interrupted: &dyn Fn() -> bool) -> u64 {
    match how {
        TickWait::Sleep => sleep_until_ns(deadline_ns, interrupted),
        TickWait::SleepThenSpin { spin_ns } => {
            sleep_until_ns(deadline_ns.saturating_sub(spin_ns), interrupted);
            while monotonic_ns() < deadline_ns {
                std::hint::spin_loop();
            }
        }
    }
    monotonic_ns()
}

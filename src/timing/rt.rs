//! Real-time process settings: CPU affinity, SCHED_FIFO, mlockall and PM-QoS
//! (/dev/cpu_dma_latency). Each is applied when permitted; otherwise a warning says why.

use std::io::Write;

/// What to ask of the OS.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct RtOptions {
    /// Pin the process to this CPU.
    pub cpu: Option<usize>,
    /// SCHED_FIFO priority (1-99); `None` keeps SCHED_OTHER.
    pub fifo_priority: Option<i32>,
    /// mlockall(MCL_CURRENT | MCL_FUTURE): no page faults in the loop.
    pub lock_memory: bool,
    /// Hold /dev/cpu_dma_latency at 0 for the run (idle cores stay out of deep sleep).
    pub cpu_dma_latency_zero: bool,
}

/// Keeps the settings that must be held for the run (the PM-QoS file descriptor).
#[derive(Debug, Default)]
pub struct RtGuard {
    _dma_latency: Option<std::fs::File>,
    /// One line per setting that could not be applied.
    pub warnings: Vec<String>,
    /// One line per setting applied.
    pub applied: Vec<String>,
}

/// Applies `options` to the calling thread/process.
pub fn apply(options: &RtOptions) -> RtGuard {
    let mut guard = RtGuard::default();
    if let Some(cpu) = options.cpu {
        // SAFETY: cpu_set_t is plain data; the calls only read it.
        let rc = unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::CPU_SET(cpu, &mut set);
            libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
        };
        if rc == 0 {
            guard.applied.push(format!("pinned to CPU {cpu}"));
        } else {
            guard.warnings.push(format!(
                "cannot pin to CPU {cpu}: {}",
                std::io::Error::last_os_error()
            ));
        }
    }
    if let Some(priority) = options.fifo_priority {
        match set_scheduler(libc::SCHED_FIFO, priority) {
            Ok(()) => guard
                .applied
                .push(format!("SCHED_FIFO priority {priority}")),
            Err(e) => guard
                .warnings
                .push(format!("cannot set SCHED_FIFO {priority}: {e}")),
        }
    }
    if options.lock_memory {
        // SAFETY: plain syscall.
        let rc = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
        if rc == 0 {
            guard.applied.push("memory locked (mlockall)".into());
        } else {
            guard.warnings.push(format!(
                "cannot lock memory: {}",
                std::io::Error::last_os_error()
            ));
        }
    }
    if options.cpu_dma_latency_zero {
        match std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/cpu_dma_latency")
        {
            Ok(mut f) => match f.write_all(&0i32.to_ne_bytes()) {
                Ok(()) => {
                    guard.applied.push("/dev/cpu_dma_latency held at 0".into());
                    guard._dma_latency = Some(f);
                }
                Err(e) => guard
                    .warnings
                    .push(format!("cannot write /dev/cpu_dma_latency: {e}")),
            },
            Err(e) => guard
                .warnings
                .push(format!("cannot open /dev/cpu_dma_latency: {e}")),
        }
    }
    guard
}

/// Returns the calling thread to SCHED_OTHER, for the housekeeping of a real-time process (a
/// scan of iceoryx2's node list, a status message): under SCHED_FIFO, which does not share a
/// core by time slices, such work would hold off the process's sample threads of the same
/// priority on its core for as long as it runs. Threads the caller creates afterwards
/// inherit SCHED_OTHER; the CPU affinity stays.
pub fn leave_fifo() -> std::io::Result<()> {
    set_scheduler(libc::SCHED_OTHER, 0)
}

/// Raises the calling thread one SCHED_FIFO priority above the one it runs at (at most 99),
/// so that, on its core, it runs before the process's other threads of that priority once
/// they are runnable together. Ok(None) when the thread is not under SCHED_FIFO (nothing to
/// raise); Ok(Some(p)) gives the new priority.
pub fn raise_fifo_by_one() -> std::io::Result<Option<i32>> {
    // SAFETY: pid 0 is the calling thread.
    let policy = unsafe { libc::sched_getscheduler(0) };
    if policy != libc::SCHED_FIFO {
        return Ok(None);
    }
    let mut param = libc::sched_param { sched_priority: 0 };
    // SAFETY: valid out-pointer; pid 0 is the calling thread.
    if unsafe { libc::sched_getparam(0, &mut param) } != 0 {
        return Err(std::io::Error::last_os_error());
    }
    let raised = (param.sched_priority + 1).min(99);
    set_scheduler(libc::SCHED_FIFO, raised)?;
    Ok(Some(raised))
}

/// `sched_setscheduler` of the calling thread (pid 0) to `policy` at `priority`.
fn set_scheduler(policy: i32, priority: i32) -> std::io::Result<()> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: valid sched_param; pid 0 is the calling thread.
    let rc = unsafe { libc::sched_setscheduler(0, policy, &param) };
    if rc == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

/// [`apply`], then one warning line per setting that could not be applied, prefixed by `tool`.
pub fn apply_or_warn(tool: &str, options: &RtOptions) -> RtGuard {
    let guard = apply(options);
    for w in &guard.warnings {
        crate::note!("{tool}: warning: {w} (continuing without it)");
    }
    guard
}

#[cfg(test)]
mod tests {
    use super::*;

    fn current_priority() -> i32 {
        let mut param = libc::sched_param { sched_priority: -1 };
        // SAFETY: valid out-pointer; pid 0 is the calling thread.
        assert_eq!(unsafe { libc::sched_getparam(0, &mut param) }, 0);
        param.sched_priority
    }

    #[test]
    fn a_fifo_thread_is_raised_by_one_and_no_further_than_99_and_others_are_left_alone() {
        // A thread of its own: the test harness's threads keep their policy.
        std::thread::spawn(|| {
            assert_eq!(raise_fifo_by_one().unwrap(), None, "SCHED_OTHER stays");
            // SAFETY: pid 0 is the calling thread.
            assert_eq!(unsafe { libc::sched_getscheduler(0) }, libc::SCHED_OTHER);
            if set_scheduler(libc::SCHED_FIFO, 10).is_err() {
                // Without CAP_SYS_NICE there is no FIFO thread to raise; what that case does
                // is asserted above.
                return;
            }
            assert_eq!(raise_fifo_by_one().unwrap(), Some(11));
            assert_eq!(current_priority(), 11);
            set_scheduler(libc::SCHED_FIFO, 99).unwrap();
            assert_eq!(raise_fifo_by_one().unwrap(), Some(99));
            assert_eq!(current_priority(), 99);
            leave_fifo().unwrap();
        })
        .join()
        .unwrap();
    }
}

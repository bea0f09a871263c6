//! Long futex waits without a kernel timer of their own: a process-wide alarm thread ends
//! them instead.
//!
//! A `FUTEX_WAIT` with a timeout arms an hrtimer and cancels it on the wake-up. On this
//! machine kind that costs the wait about 0.8 µs when both sides share a core, even for a
//! 1 s timeout (a futex ping-pong on one core: 6.6 µs a round trip without timeouts, 8.2 µs
//! with them; benches/README.md). The waits of lockstep runs and of controllers are such
//! waits: their timeout is a liveness limit (200 ms, 1 s), and the peer's notification ends
//! them long before it.
//!
//! So a wait of [`COARSE_MIN`] or longer registers its futex word and its deadline here and
//! sleeps without a timeout. The alarm thread scans the table, wakes the words whose deadline
//! has passed, and sleeps until the earliest deadline it saw, or for [`SCAN_MAX`] at most:
//! a wait registered after a scan ends at least `COARSE_MIN` after it, later than the next
//! scan, so every wait is ended at its deadline (plus the thread's own wake-up). While waits
//! come and go at 1 kHz the thread wakes about 10 times a second (a fixed 10 ms scan woke it
//! 100 times). Shorter waits (the plant's realtime deadline, at most the longest period a
//! scenario can set, 100 ms) keep their kernel timeout and its precision.
//!
//! - The alarm thread only calls `FUTEX_WAKE` on a registered address; it never reads or
//!   writes the word. A waiter that has just left (its word unmapped, or the address reused)
//!   gets at worst an `EFAULT` or a spurious wake-up of a shared futex, which futex users
//!   tolerate.
//! - A wake that comes before the waiter is asleep is lost, but its slot is still registered
//!   and overdue, so the thread wakes it again [`RETRY`] later.
//! - With no registered wait for [`DORMANT_AFTER`] the thread sleeps on a futex of its own
//!   until a wait registers: an idle process is not woken at all.
//! - Registering and leaving take no lock and allocate nothing (a fixed table of [`SLOTS`]);
//!   with every slot taken, or without the thread, a wait keeps its kernel timeout.

use std::sync::atomic::{AtomicU32, AtomicU64, AtomicUsize, Ordering};
use std::sync::Once;
use std::time::Duration;

use super::futex_event::futex;
use crate::timing::monotonic_ns;

/// Waits at least this long are ended by the alarm thread; it is above the longest deadline a
/// scenario can set (its longest period, 100 ms).
pub const COARSE_MIN: Duration = Duration::from_millis(150);

/// The longest the alarm thread sleeps between two scans. Below [`COARSE_MIN`] by more than
/// a registration takes, so that a wait registered just after a scan is still in the future
/// at the next one.
const SCAN_MAX: Duration = Duration::from_millis(100);

/// How soon the thread wakes an overdue wait again (its wake may have come before the waiter
/// was asleep).
const RETRY: Duration = Duration::from_millis(10);

/// How long without a registered wait before the thread goes dormant.
const DORMANT_AFTER: Duration = Duration::from_secs(1);

/// Waits that can be registered at once (threads of one process in a long wait).
const SLOTS: usize = 64;

/// The alarm thread's stack: it sleeps, scans the table and makes syscalls. A small one, since
/// a real-time process locks every page it maps (std's default is 2 MiB).
const STACK_BYTES: usize = 64 * 1024;

/// A slot's `word` while its waiter fills in the deadline.
const CLAIMING: usize = 1;

/// A registered wait: its futex word's address (0: free) and its deadline, ns.
struct Slot {
    word: AtomicUsize,
    deadline_ns: AtomicU64,
}

static TABLE: [Slot; SLOTS] = [const {
    Slot {
        word: AtomicUsize::new(0),
        deadline_ns: AtomicU64::new(0),
    }
}; SLOTS];

/// The alarm thread: [`NOT_STARTED`], [`STARTING`], [`RUNNING`] or [`FAILED`].
static STATE: AtomicU32 = AtomicU32::new(NOT_STARTED);
const NOT_STARTED: u32 = 0;
const STARTING: u32 = 1;
const RUNNING: u32 = 2;
const FAILED: u32 = 3;

/// 1 while the alarm thread is dormant (its own futex word, process-private).
static DORMANT: AtomicU32 = AtomicU32::new(0);

/// Starts the alarm thread if it is not running yet (the first futex listener of a process
/// does, when its endpoint opens: never on the 1 kHz path, which must not allocate).
/// Returns once the thread runs (or could not be started), whichever thread starts it.
pub fn start() {
    if STATE
        .compare_exchange(NOT_STARTED, STARTING, Ordering::AcqRel, Ordering::Acquire)
        .is_err()
    {
        // Another thread is starting it: a spawn takes microseconds.
        while STATE.load(Ordering::Acquire) == STARTING {
            std::thread::sleep(Duration::from_millis(1));
        }
        return;
    }
    static AT_FORK: Once = Once::new();
    // SAFETY: the handler only stores atomics (async-signal-safe), as a fork child may.
    AT_FORK.call_once(|| unsafe {
        libc::pthread_atfork(None, None, Some(forget_in_child));
    });
    let spawned = std::thread::Builder::new()
        .name("armhil-alarm".into())
        .stack_size(STACK_BYTES)
        .spawn(run);
    let state = if spawned.is_ok() { RUNNING } else { FAILED };
    STATE.store(state, Ordering::Release);
}

/// A fork child has no alarm thread and none of its parent's other threads: its long waits
/// keep their kernel timeout until a listener of its own starts a thread again.
extern "C" fn forget_in_child() {
    for slot in &TABLE {
        slot.word.store(0, Ordering::Relaxed);
    }
    DORMANT.store(0, Ordering::Relaxed);
    STATE.store(NOT_STARTED, Ordering::Release);
}

/// A wait registered with the alarm thread; dropping it leaves the table.
pub struct Registration {
    slot: &'static Slot,
}

impl Registration {
    /// Registers a wait on `word` that ends `timeout` from now; None (keep a kernel timeout)
    /// if the timeout is shorter than [`COARSE_MIN`], the thread does not run or every slot
    /// is taken.
    #[inline]
    pub fn new(word: &AtomicU32, timeout: Duration) -> Option<Registration> {
        if timeout < COARSE_MIN || STATE.load(Ordering::Acquire) != RUNNING {
            return None;
        }
        let slot = TABLE.iter().find(|s| {
            s.word
                .compare_exchange(0, CLAIMING, Ordering::Acquire, Ordering::Relaxed)
                .is_ok()
        })?;
        let deadline = monotonic_ns().saturating_add(timeout.as_nanos() as u64);
        slot.deadline_ns.store(deadline, Ordering::Relaxed);
        // SeqCst with the dormant thread's store and scan below: one of the two sees the other.
        // A load first: the read-modify-write only when the thread is dormant (rarely).
        slot.word.store(word.as_ptr() as usize, Ordering::SeqCst);
        if DORMANT.load(Ordering::SeqCst) == 1 && DORMANT.swap(0, Ordering::SeqCst) == 1 {
            futex(
                &DORMANT,
                libc::FUTEX_WAKE | libc::FUTEX_PRIVATE_FLAG,
                1,
                None,
            );
        }
        Some(Registration { slot })
    }
}

impl Drop for Registration {
    #[inline]
    fn drop(&mut self) {
        self.slot.word.store(0, Ordering::Release);
    }
}

/// What one scan of the table found.
struct Scan {
    /// Some wait is registered (or being registered).
    any: bool,
    /// Some overdue wait was woken.
    woke: bool,
    /// The earliest deadline still ahead, ns.
    next_deadline_ns: u64,
}

impl Scan {
    /// How long the thread may sleep after this scan at `now_ns`: until the earliest deadline
    /// ahead, at most [`SCAN_MAX`]; [`RETRY`] after a wake (it may have been lost).
    fn sleep(&self, now_ns: u64) -> Duration {
        if self.woke {
            return RETRY;
        }
        let until_next = Duration::from_nanos(self.next_deadline_ns.saturating_sub(now_ns));
        until_next.min(SCAN_MAX)
    }
}

/// Wakes the overdue waits and finds the next deadline.
fn scan(now_ns: u64) -> Scan {
    #[cfg(test)]
    SCANS.fetch_add(1, Ordering::Relaxed);
    let mut found = Scan {
        any: false,
        woke: false,
        next_deadline_ns: u64::MAX,
    };
    for slot in &TABLE {
        let word = slot.word.load(Ordering::SeqCst);
        if word == 0 {
            continue;
        }
        found.any = true;
        if word == CLAIMING {
            continue; // its deadline is COARSE_MIN away: after the next scan
        }
        let deadline = slot.deadline_ns.load(Ordering::Relaxed);
        if deadline > now_ns {
            found.next_deadline_ns = found.next_deadline_ns.min(deadline);
            continue;
        }
        found.woke = true;
        // SAFETY: FUTEX_WAKE takes an address only: the kernel looks it up and fails with
        // EFAULT if nothing is mapped there; no memory is read or written through it.
        unsafe {
            libc::syscall(libc::SYS_futex, word as *const u32, libc::FUTEX_WAKE, 1);
        }
    }
    found
}

/// Scans of the table since the process started (the tests count them).
#[cfg(test)]
static SCANS: AtomicU64 = AtomicU64::new(0);

/// The alarm thread: a liveness timer, so it runs without real-time settings whatever its
/// creator had (threads inherit them).
fn run() {
    let normal = libc::sched_param { sched_priority: 0 };
    // SAFETY: pid 0 is the calling thread; the parameters are valid for SCHED_OTHER.
    unsafe { libc::sched_setscheduler(0, libc::SCHED_OTHER, &normal) };
    let mut idle_since_ns: Option<u64> = None;
    loop {
        let now = monotonic_ns();
        let found = scan(now);
        if found.any {
            idle_since_ns = None;
        } else {
            let since = *idle_since_ns.get_or_insert(now);
            if now - since >= DORMANT_AFTER.as_nanos() as u64 {
                idle_since_ns = None;
                sleep_until_a_wait_registers();
                continue;
            }
        }
        std::thread::sleep(found.sleep(now));
    }
}

/// Sleeps on [`DORMANT`] until a registration wakes the thread.
fn sleep_until_a_wait_registers() {
    DORMANT.store(1, Ordering::SeqCst);
    // A wait registered before the store above is seen here; one registered after it sees
    // DORMANT and wakes the thread.
    if scan(monotonic_ns()).any {
        DORMANT.store(0, Ordering::SeqCst);
        return;
    }
    while DORMANT.load(Ordering::SeqCst) == 1 {
        futex(
            &DORMANT,
            libc::FUTEX_WAIT | libc::FUTEX_PRIVATE_FLAG,
            1,
            None,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Instant;

    /// Sleeps on a word of its own as `FutexWait` does, with the alarm as the timer (and a
    /// kernel timeout of 10 s, so that a lost alarm fails the test instead of hanging it).
    fn sleep_registered(word: &AtomicU32, timeout: Duration) -> Duration {
        let start = Instant::now();
        let registration = Registration::new(word, timeout).expect("a free slot");
        let safety_net = libc::timespec {
            tv_sec: 10,
            tv_nsec: 0,
        };
        while start.elapsed() < timeout {
            futex(word, libc::FUTEX_WAIT, 0, Some(&safety_net));
        }
        drop(registration);
        start.elapsed()
    }

    #[test]
    fn a_long_wait_without_a_kernel_timeout_is_ended_by_the_alarm() {
        start();
        let word = AtomicU32::new(0);
        let took = sleep_registered(&word, COARSE_MIN);
        assert!(took >= COARSE_MIN, "{took:?}");
        // At the deadline (RETRY later if the wake came early), plus scheduling on a loaded
        // machine; a lost alarm leaves the wait to the 10 s safety net.
        assert!(took < COARSE_MIN + Duration::from_secs(5), "{took:?}");
        assert!(TABLE
            .iter()
            .all(|s| s.word.load(Ordering::SeqCst) != word.as_ptr() as usize));
    }

    #[test]
    fn a_dormant_alarm_thread_wakes_for_a_new_wait() {
        start();
        // Dormant or not, the wait registers and is ended: the registration wakes a dormant
        // thread. Let it go dormant first (1 s without waits in this test's process is not
        // guaranteed, other tests may wait meanwhile: either way the wait must end).
        std::thread::sleep(DORMANT_AFTER + SCAN_MAX * 2);
        let word = AtomicU32::new(0);
        let took = sleep_registered(&word, COARSE_MIN);
        assert!(took < COARSE_MIN + Duration::from_secs(5), "{took:?}");
    }

    #[test]
    fn a_waiting_process_is_scanned_about_ten_times_a_second() {
        start();
        // A wait that stays registered for a second, its deadline 10 s away: the thread sleeps
        // SCAN_MAX at a time (a fixed 10 ms period scanned 100 times meanwhile). Other tests'
        // waits add a few scans (a wake is retried after RETRY); a loaded machine only delays
        // scans.
        let word = AtomicU32::new(0);
        let registration = Registration::new(&word, Duration::from_secs(10)).expect("a slot");
        let before = SCANS.load(Ordering::Relaxed);
        std::thread::sleep(Duration::from_secs(1));
        let scans = SCANS.load(Ordering::Relaxed) - before;
        drop(registration);
        assert!(scans >= 1, "the thread did not scan in 1 s");
        assert!(scans <= 40, "{scans} scans in 1 s");
    }

    #[test]
    fn short_waits_keep_their_kernel_timeout() {
        start();
        let word = AtomicU32::new(0);
        assert!(Registration::new(&word, COARSE_MIN - Duration::from_millis(1)).is_none());
        assert!(Registration::new(&word, COARSE_MIN).is_some());
    }

    #[test]
    fn a_fork_child_forgets_the_parents_thread_and_waits() {
        start();
        let word = AtomicU32::new(0);
        let registration = Registration::new(&word, COARSE_MIN).expect("a free slot");
        // SAFETY: the child only reads atomics and calls _exit (async-signal-safe).
        let pid = unsafe { libc::fork() };
        assert!(pid >= 0, "fork failed");
        if pid == 0 {
            let forgotten = STATE.load(Ordering::Acquire) == NOT_STARTED
                && TABLE.iter().all(|s| s.word.load(Ordering::Relaxed) == 0)
                && Registration::new(&word, COARSE_MIN).is_none();
            // SAFETY: ends the child without running the parent's exit handlers.
            unsafe { libc::_exit(if forgotten { 0 } else { 1 }) };
        }
        drop(registration);
        let mut status = 0;
        // SAFETY: waits for the child forked above.
        assert_eq!(unsafe { libc::waitpid(pid, &mut status, 0) }, pid);
        assert!(
            libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0,
            "{status}"
        );
        assert_eq!(
            STATE.load(Ordering::Acquire),
            RUNNING,
            "the parent's thread runs on"
        );
    }

    #[test]
    fn the_coarse_limit_is_above_every_deadline_a_scenario_can_set() {
        let longest_period = crate::config::validate::physical::MAX_PERIOD_S;
        assert!(COARSE_MIN.as_secs_f64() > longest_period);
    }
}

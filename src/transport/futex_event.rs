//! An iceoryx2 event trigger on a futex in shared memory (a project-defined one: iceoryx2's
//! `ipc` service wakes listeners through a Unix datagram socket, and its semaphore trigger
//! waits with a timeout by polling the monotonic clock in a sleep loop).
//!
//! The word lives in the listener's event storage (shared memory, mapped by every notifier):
//! - `EMPTY` (0): nothing pending, nobody asleep;
//! - `SIGNALED` (1): a notification is pending;
//! - `SLEEPING` (2): the listener is asleep in `FUTEX_WAIT` on the word.
//!
//! A notifier swaps in `SIGNALED` and calls `FUTEX_WAKE` only when it replaced `SLEEPING`: a
//! notification costs one atomic swap, plus one syscall when the listener sleeps. The listener
//! takes a pending `SIGNALED` without a syscall, else announces `SLEEPING` and waits in
//! `FUTEX_WAIT` with a relative timeout (hrtimer on CLOCK_MONOTONIC, µs resolution), or,
//! for a timeout of [`alarm::COARSE_MIN`] or longer, without one: the process's alarm thread
//! ends such a wait ([`super::alarm`]). One
//! listener owns a word (iceoryx2 gives each listener its own storage); any number of
//! notifiers share it. The event ids themselves travel in iceoryx2's counting bit set beside
//! the word, as with every iceoryx2 trigger.

use core::fmt::Debug;
use core::mem::MaybeUninit;
use core::ptr::NonNull;
use core::time::Duration;
use std::sync::atomic::{AtomicU32, Ordering};

use iceoryx2_bb_elementary_traits::testing::abandonable::Abandonable;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use iceoryx2_bb_lock_free::mpmc::counting_bit_set::RelocatableCountingBitSet;
use iceoryx2_bb_system_types::file_name::FileName;
use iceoryx2_bb_system_types::path::Path;
use iceoryx2_cal::dynamic_storage::posix_shared_memory;
use iceoryx2_cal::event::common::EventImpl;
use iceoryx2_cal::event::trigger::{Configuration, HandlerInterface, State, WaiterInterface};
use iceoryx2_cal::event::{
    ListenerCreateError, ListenerWaitError, NotifierNotifyError, NotifierOpenError,
};
use iceoryx2_cal::named_concept::{NamedConceptPathHintRemoveError, NamedConceptRemoveError};

use super::alarm;

const EMPTY: u32 = 0;
const SIGNALED: u32 = 1;
const SLEEPING: u32 = 2;

/// The futex word, in the listener's shared-memory event storage.
#[derive(Debug)]
#[repr(C)]
pub struct FutexWord {
    word: AtomicU32,
}

// SAFETY: one `repr(C)` atomic, no pointers: valid at any address in any process.
unsafe impl ZeroCopySend for FutexWord {}

type Storage = posix_shared_memory::Storage<State<RelocatableCountingBitSet, FutexWord>>;

/// The iceoryx2 event concept of [`crate::transport::Futex`].
pub type FutexEvent =
    EventImpl<RelocatableCountingBitSet, FutexWord, Storage, FutexWake, FutexWait>;

/// `futex(2)` on a word shared between processes (no `FUTEX_PRIVATE_FLAG`), with an optional
/// relative timeout; the kernel's return value (the timing harness's futex floor calls it too).
pub fn futex(
    word: &AtomicU32,
    op: libc::c_int,
    value: u32,
    timeout: Option<&libc::timespec>,
) -> i64 {
    let timeout = timeout.map_or(std::ptr::null(), |t| t as *const libc::timespec);
    // SAFETY: the word is a live, aligned u32; the kernel only reads it (and the timespec).
    unsafe {
        libc::syscall(
            libc::SYS_futex,
            word.as_ptr(),
            op,
            value,
            timeout,
            std::ptr::null::<u32>(),
            0u32,
        )
    }
}

/// The notifier's side: a pointer to the listener's word.
#[derive(Debug)]
pub struct FutexWake {
    word: NonNull<FutexWord>,
}

// SAFETY: the word is an atomic in shared memory that outlives the handle (iceoryx2 keeps the
// storage mapped beside it); atomics may be used from any thread.
unsafe impl Send for FutexWake {}
unsafe impl Sync for FutexWake {}

impl Abandonable for FutexWake {
    unsafe fn abandon_in_place(_this: NonNull<Self>) {}
}

impl HandlerInterface<RelocatableCountingBitSet, FutexWord, Storage> for FutexWake {
    fn open(
        _name: &FileName,
        _config: &Configuration,
        mgmt: &FutexWord,
    ) -> Result<Self, NotifierOpenError> {
        Ok(FutexWake {
            word: NonNull::from(mgmt),
        })
    }

    fn notify(&self) -> Result<(), NotifierNotifyError> {
        // SAFETY: see `unsafe impl Send`.
        let word = unsafe { &self.word.as_ref().word };
        if word.swap(SIGNALED, Ordering::AcqRel) == SLEEPING {
            futex(word, libc::FUTEX_WAKE, 1, None);
        }
        Ok(())
    }
}

/// The listener's side: owns the word.
#[derive(Debug)]
pub struct FutexWait {
    word: NonNull<FutexWord>,
}

// SAFETY: as for `FutexWake`.
unsafe impl Send for FutexWait {}
unsafe impl Sync for FutexWait {}

impl Abandonable for FutexWait {
    unsafe fn abandon_in_place(_this: NonNull<Self>) {}
}

impl FutexWait {
    fn word(&self) -> &AtomicU32 {
        // SAFETY: see `unsafe impl Send` of `FutexWake`.
        unsafe { &self.word.as_ref().word }
    }

    /// Sleeps until a notifier signals or `timeout` passes (`None`: no timeout); a signal
    /// (EINTR) or a spurious wake-up returns early, which the caller's deadline loop absorbs.
    fn sleep(&self, timeout: Option<Duration>) {
        let word = self.word();
        if word
            .compare_exchange(EMPTY, SLEEPING, Ordering::AcqRel, Ordering::Acquire)
            .is_err()
        {
            // Already signaled (or, never in this protocol, already sleeping).
            word.store(EMPTY, Ordering::Release);
            return;
        }
        // A long wait (a liveness limit) is ended by the alarm thread, without a kernel timer.
        let alarm = timeout.and_then(|t| alarm::Registration::new(word, t));
        let timespec = timeout.filter(|_| alarm.is_none()).map(|t| libc::timespec {
            tv_sec: t.as_secs() as libc::time_t,
            tv_nsec: t.subsec_nanos() as libc::c_long,
        });
        futex(word, libc::FUTEX_WAIT, SLEEPING, timespec.as_ref());
        drop(alarm);
        // Woken, timed out or interrupted: take whatever is there.
        word.store(EMPTY, Ordering::Release);
    }
}

impl WaiterInterface<RelocatableCountingBitSet, FutexWord, Storage> for FutexWait {
    const IS_FILE_DESCRIPTOR_BASED: bool = false;

    unsafe fn remove(
        _name: &FileName,
        _config: &Configuration,
    ) -> Result<bool, NamedConceptRemoveError> {
        // Nothing besides the storage, which iceoryx2 removes.
        Ok(true)
    }

    fn remove_path_hint(_value: &Path) -> Result<(), NamedConceptPathHintRemoveError> {
        Ok(())
    }

    fn create(
        _name: &FileName,
        _config: &Configuration,
        mgmt: &mut MaybeUninit<FutexWord>,
    ) -> Result<Self, ListenerCreateError> {
        alarm::start();
        let word = mgmt.write(FutexWord {
            word: AtomicU32::new(EMPTY),
        });
        Ok(FutexWait {
            word: NonNull::from(&*word),
        })
    }

    fn try_wait(&self) -> Result<(), ListenerWaitError> {
        // iceoryx2 drains the event ids and calls `empty_buffer` after this.
        Ok(())
    }

    fn timed_wait(&self, timeout: Duration) -> Result<(), ListenerWaitError> {
        self.sleep(Some(timeout));
        Ok(())
    }

    fn blocking_wait(&self) -> Result<(), ListenerWaitError> {
        self.sleep(None);
        Ok(())
    }

    fn empty_buffer(&self) -> Result<(), ListenerWaitError> {
        self.word().store(EMPTY, Ordering::Release);
        Ok(())
    }
}

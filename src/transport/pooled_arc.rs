//! A thread-safe reference count whose small blocks are reused from one process-wide free
//! list: iceoryx2's port-sharing policy for ports that several threads share (the bridge's
//! outbound publishers, which Zenoh's receive threads use).
//!
//! iceoryx2's own policy for that, `MutexProtected` (the one of `ipc_threadsafe`), keeps
//! each value in an `Arc` beside a recursive, process-local POSIX mutex: one heap allocation
//! per loaned sample. [`PooledArc`] is the same design, an atomic count and the value behind
//! the same iceoryx2 mutex (recursive: iceoryx2 locks a port's state again from inside a
//! locked section, when a sample's bookkeeping hands its chunk back), but its block
//! ([`block_pool`]) goes back to a free list of the process when the last owner drops it, and
//! the next `new`, on any thread, takes it from there. Larger values (port states, created
//! once at setup) get a block of their own, as with `Arc`.
//!
//! The free list is behind a mutex of this process's, held for a pointer pop or push. It is
//! only the bridge's (the plant and the controllers use [`PooledRc`](super::pooled_rc)), so
//! no 1 kHz loop ever waits on it. Its blocks stay with the process.

use core::fmt::Debug;
use core::ops::Deref;
use core::ptr::NonNull;
use std::sync::atomic::{fence, AtomicUsize, Ordering};
use std::sync::{Mutex as StdMutex, MutexGuard as StdMutexGuard, PoisonError};

use iceoryx2_bb_elementary_traits::testing::abandonable::Abandonable;
use iceoryx2_bb_posix::mutex::{Handle, Mutex, MutexBuilder, MutexGuard, MutexHandle, MutexType};
use iceoryx2_cal::arc_sync_policy::{ArcSyncPolicy, ArcSyncPolicyCreationError, LockGuard};

use super::block_pool::{self, FreeList};

/// The count and the value behind its mutex, in one block.
struct Shared<T: Debug> {
    owners: AtomicUsize,
    handle: MutexHandle<T>,
}

/// The process's free blocks.
static FREE: StdMutex<FreeList> = StdMutex::new(FreeList::new());

fn free_list() -> StdMutexGuard<'static, FreeList> {
    // A panic while the list was held cannot have left it half-changed (a pop or a push).
    FREE.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Shared ownership of a `T` across threads, each access behind a recursive mutex
/// (iceoryx2's `MutexProtected`), with small blocks reused process-wide.
pub struct PooledArc<T: Debug> {
    shared: NonNull<Shared<T>>,
}

// SAFETY: as `Arc<Mutex<T>>`: the count is atomic and every access to the value holds its
// mutex, so a `T: Send` may be reached from any thread.
unsafe impl<T: Send + Debug> Send for PooledArc<T> {}
// SAFETY: as above.
unsafe impl<T: Send + Debug> Sync for PooledArc<T> {}

impl<T: Debug> PooledArc<T> {
    /// Whether `Shared<T>` fits a pooled block (decided per type, at compile time).
    const POOLED: bool = block_pool::fits::<Shared<T>>();

    fn shared(&self) -> &Shared<T> {
        // SAFETY: the block lives while an owner (this one) does.
        unsafe { self.shared.as_ref() }
    }

    /// A block for a `Shared<T>`: the process's next free one, else a new one.
    fn take_block() -> NonNull<Shared<T>> {
        let reused = if Self::POOLED {
            free_list().pop()
        } else {
            None
        };
        reused.unwrap_or_else(block_pool::allocate)
    }

    /// Gives an emptied block back: to the process's list, or to the allocator.
    ///
    /// # Safety
    /// `block` came from [`Self::take_block`] and its contents have been dropped.
    unsafe fn give_back(block: NonNull<Shared<T>>) {
        if Self::POOLED {
            // SAFETY: a pooled block whose contents are gone (the contract).
            unsafe { free_list().push(block) };
        } else {
            // SAFETY: a block of `take_block`, unused.
            unsafe { block_pool::deallocate(block) };
        }
    }

    fn mutex(&self) -> Mutex<'_, '_, T> {
        // SAFETY: `new` initialised the handle, and it lives as long as the block.
        unsafe { Mutex::from_handle(&self.shared().handle) }
    }
}

impl<T: Debug> Clone for PooledArc<T> {
    fn clone(&self) -> Self {
        // Relaxed, as `Arc`: a new owner comes from an existing one.
        if self.shared().owners.fetch_add(1, Ordering::Relaxed) > isize::MAX as usize {
            std::process::abort();
        }
        PooledArc {
            shared: self.shared,
        }
    }
}

impl<T: Debug> Drop for PooledArc<T> {
    fn drop(&mut self) {
        if self.shared().owners.fetch_sub(1, Ordering::Release) != 1 {
            return;
        }
        // Every other owner's use of the value happens before it is dropped (as `Arc`).
        fence(Ordering::Acquire);
        // SAFETY: the last owner: drop the mutex and the value, then the block is unused.
        unsafe {
            core::ptr::drop_in_place(&raw mut (*self.shared.as_ptr()).handle);
            Self::give_back(self.shared);
        }
    }
}

impl<T: Debug> Debug for PooledArc<T> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("PooledArc")
            .field("owners", &self.shared().owners.load(Ordering::Relaxed))
            .finish_non_exhaustive()
    }
}

impl<T: Send + Debug + Abandonable> Abandonable for PooledArc<T> {
    /// As iceoryx2's `MutexProtected`: the last owner abandons the value under its lock (and
    /// leaks the block); any other owner only gives up its share.
    unsafe fn abandon_in_place(this: NonNull<Self>) {
        // SAFETY: the caller passes a live `PooledArc` that it will not use or drop again.
        unsafe {
            let owner = this.as_ref();
            if owner.shared().owners.load(Ordering::Acquire) == 1 {
                let mut guard = lock_or_die(&owner.mutex(), owner);
                T::abandon_in_place(NonNull::from(&mut *guard));
            } else {
                core::ptr::drop_in_place(this.as_ptr());
            }
        }
    }
}

/// The value's lock, or a panic naming the owner: a process-local mutex that is neither
/// robust nor error-checking only fails on a broken invariant (as `MutexProtected`).
fn lock_or_die<'h, T: Debug>(mutex: &Mutex<'_, 'h, T>, owner: &impl Debug) -> MutexGuard<'h, T> {
    match mutex.lock() {
        Ok(guard) => guard,
        Err(e) => panic!("{owner:?}: cannot lock a port's state ({e:?})"),
    }
}

/// Access to the value: its mutex held.
pub struct Guard<'parent, T: Debug> {
    guard: MutexGuard<'parent, T>,
}

impl<T: Debug> Deref for Guard<'_, T> {
    type Target = T;

    fn deref(&self) -> &T {
        &self.guard
    }
}

impl<'parent, T: Send + Debug + Abandonable> LockGuard<'parent, T> for Guard<'parent, T> {}

impl<T: Send + Debug + Abandonable> ArcSyncPolicy<T> for PooledArc<T> {
    type LockGuard<'parent>
        = Guard<'parent, T>
    where
        Self: 'parent,
        T: 'parent;

    fn new(value: T) -> Result<Self, ArcSyncPolicyCreationError> {
        let shared = Self::take_block();
        // SAFETY: the block is unused, sized and aligned for a `Shared<T>`; the handle is
        // initialised in place, where it stays (a POSIX mutex must not move).
        unsafe {
            shared.as_ptr().write(Shared {
                owners: AtomicUsize::new(1),
                handle: MutexHandle::new(),
            });
            let created = MutexBuilder::new()
                .is_interprocess_capable(false)
                .mutex_type(MutexType::Recursive)
                .create(value, &(*shared.as_ptr()).handle)
                .map(|_| ());
            if let Err(e) = created {
                core::ptr::drop_in_place(shared.as_ptr());
                Self::give_back(shared);
                return Err(match e {
                    iceoryx2_bb_posix::mutex::MutexCreationError::InsufficientMemory
                    | iceoryx2_bb_posix::mutex::MutexCreationError::InsufficientResources => {
                        ArcSyncPolicyCreationError::InsufficientResources
                    }
                    _ => ArcSyncPolicyCreationError::InternalFailure,
                });
            }
        }
        Ok(PooledArc { shared })
    }

    fn lock(&self) -> Guard<'_, T> {
        Guard {
            guard: lock_or_die(&self.mutex(), self),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;
    use std::sync::atomic::AtomicU32;
    use std::sync::Arc;

    #[derive(Debug)]
    struct Counted(Arc<AtomicU32>, Cell<u64>);

    impl Drop for Counted {
        fn drop(&mut self) {
            self.0.fetch_add(1, Ordering::Relaxed);
        }
    }

    // The tests only drop values, never abandon them.
    impl Abandonable for Counted {
        unsafe fn abandon_in_place(_this: NonNull<Self>) {}
    }

    // SAFETY (test only): the Cell is only touched with the value's lock held.
    unsafe impl Send for Counted {}

    /// The process's list is shared by this module's tests, which run in parallel: each
    /// holds this while it takes and frees blocks, so that none takes another's.
    static ONE_AT_A_TIME: StdMutex<()> = StdMutex::new(());

    fn one_at_a_time() -> StdMutexGuard<'static, ()> {
        ONE_AT_A_TIME.lock().unwrap_or_else(PoisonError::into_inner)
    }

    fn counted(value: u64) -> (PooledArc<Counted>, Arc<AtomicU32>) {
        let drops = Arc::new(AtomicU32::new(0));
        let shared = PooledArc::new(Counted(drops.clone(), Cell::new(value))).unwrap();
        (shared, drops)
    }

    #[test]
    fn the_value_is_dropped_once_with_its_last_owner_on_any_thread() {
        let _serial = one_at_a_time();
        let (first, drops) = counted(7);
        let second = first.clone();
        std::thread::spawn(move || drop(first)).join().unwrap();
        assert_eq!(
            drops.load(Ordering::Relaxed),
            0,
            "dropped while an owner is left"
        );
        assert_eq!(second.lock().1.get(), 7);
        std::thread::spawn(move || drop(second)).join().unwrap();
        assert_eq!(drops.load(Ordering::Relaxed), 1);
    }

    #[test]
    fn the_lock_excludes_other_threads_and_is_recursive() {
        let _serial = one_at_a_time();
        let (shared, _) = counted(0);
        std::thread::scope(|s| {
            for _ in 0..2 {
                s.spawn(|| {
                    for _ in 0..20_000 {
                        let outer = shared.lock();
                        let inner = shared.lock(); // the same thread again: no deadlock
                        inner.1.set(outer.1.get() + 1);
                    }
                });
            }
        });
        assert_eq!(shared.lock().1.get(), 40_000);
    }

    #[test]
    fn a_block_freed_on_one_thread_serves_the_next_loan_of_another() {
        let _serial = one_at_a_time();
        let (first, _) = counted(1);
        let address = first.shared.as_ptr() as usize;
        std::thread::spawn(move || drop(first)).join().unwrap();
        let (second, _) = counted(2);
        assert_eq!(
            second.shared.as_ptr() as usize,
            address,
            "the block was not reused"
        );
        assert_eq!(second.lock().1.get(), 2);
    }

    #[derive(Debug)]
    struct Large([u64; 40]);

    impl Abandonable for Large {
        unsafe fn abandon_in_place(_this: NonNull<Self>) {}
    }

    #[test]
    fn a_large_value_gets_a_block_of_its_own() {
        let _serial = one_at_a_time();
        const { assert!(!PooledArc::<Large>::POOLED && PooledArc::<Counted>::POOLED) };
        let big = PooledArc::new(Large([3; 40])).unwrap();
        let copy = big.clone();
        drop(big);
        assert_eq!(copy.lock().0[39], 3);
    }
}

//! A single-threaded reference count whose small blocks are reused from a per-thread free
//! list: iceoryx2's port-sharing policy for the endpoints' service types.
//!
//! iceoryx2 0.10 wraps each loaned sample's bookkeeping in its service type's
//! `ArcThreadSafetyPolicy` (for `ipc::Service` an `Rc`): one heap allocation per published
//! sample, inside the plant's 1 kHz loop and the controller's. [`PooledRc`] is the same
//! shared, single-threaded ownership, but its block ([`block_pool`]) goes back to its
//! thread's free list when the last owner drops it, and the next `new` of that thread takes
//! it from there. After the first loan of a thread, loan after loan reuses one block: no
//! allocator call. Larger values (port states, created once at setup) get a block of their
//! own from the allocator, as with `Rc`.
//!
//! `PooledRc` is neither `Send` nor `Sync`, so a block is always freed on the thread that
//! took it; a thread's list is returned to the allocator when the thread exits.

use core::cell::{Cell, RefCell};
use core::fmt::Debug;
use core::marker::PhantomData;
use core::ops::Deref;
use core::ptr::NonNull;

use iceoryx2_bb_elementary_traits::testing::abandonable::Abandonable;
use iceoryx2_cal::arc_sync_policy::{ArcSyncPolicy, ArcSyncPolicyCreationError, LockGuard};

use super::block_pool::{self, FreeList};

/// The count and the value, in one block.
struct Shared<T> {
    owners: Cell<usize>,
    value: T,
}

/// This thread's free blocks; returned to the allocator when the thread exits.
struct ThreadFreeList(RefCell<FreeList>);

impl Drop for ThreadFreeList {
    fn drop(&mut self) {
        self.0.get_mut().release();
    }
}

thread_local! {
    static FREE: ThreadFreeList = const { ThreadFreeList(RefCell::new(FreeList::new())) };
}

/// Shared ownership of a `T`, one thread only (iceoryx2's `SingleThreaded`, `Rc` inside),
/// with small blocks reused per thread.
pub struct PooledRc<T> {
    shared: NonNull<Shared<T>>,
    /// Not `Send`, not `Sync`: the count is a plain cell and the block goes back to this
    /// thread's list.
    _not_send: PhantomData<*const Shared<T>>,
}

impl<T> PooledRc<T> {
    /// Whether `Shared<T>` fits a pooled block (decided per type, at compile time).
    const POOLED: bool = block_pool::fits::<Shared<T>>();

    fn shared(&self) -> &Shared<T> {
        // SAFETY: the block lives while an owner (this one) does.
        unsafe { self.shared.as_ref() }
    }

    /// A block for a `Shared<T>`: this thread's next free one, else a new one.
    fn take_block() -> NonNull<Shared<T>> {
        let reused = if Self::POOLED {
            FREE.try_with(|free| free.0.try_borrow_mut().ok()?.pop())
                .ok()
                .flatten()
        } else {
            None
        };
        reused.unwrap_or_else(block_pool::allocate)
    }

    /// Gives an emptied block back: to this thread's list, or to the allocator.
    ///
    /// # Safety
    /// `block` came from [`Self::take_block`] and its value has been dropped or abandoned.
    unsafe fn give_back(block: NonNull<Shared<T>>) {
        if Self::POOLED {
            let pushed = FREE.try_with(|free| match free.0.try_borrow_mut() {
                Ok(mut list) => {
                    // SAFETY: a pooled block whose value is gone (the contract).
                    unsafe { list.push(block) };
                    true
                }
                Err(_) => false,
            });
            if pushed == Ok(true) {
                return;
            }
        }
        // SAFETY: a block of `take_block`, unused.
        unsafe { block_pool::deallocate(block) };
    }
}

impl<T> Clone for PooledRc<T> {
    fn clone(&self) -> Self {
        let owners = &self.shared().owners;
        owners.set(owners.get() + 1);
        PooledRc {
            shared: self.shared,
            _not_send: PhantomData,
        }
    }
}

impl<T> Drop for PooledRc<T> {
    fn drop(&mut self) {
        let owners = &self.shared().owners;
        let left = owners.get() - 1;
        owners.set(left);
        if left == 0 {
            // SAFETY: the last owner: drop the value, then the block is unused.
            unsafe {
                core::ptr::drop_in_place(&mut (*self.shared.as_ptr()).value);
                Self::give_back(self.shared);
            }
        }
    }
}

impl<T: Debug> Debug for PooledRc<T> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("PooledRc")
            .field("value", &self.shared().value)
            .finish()
    }
}

impl<T: Send + Debug + Abandonable> Abandonable for PooledRc<T> {
    /// As iceoryx2's `SingleThreaded`: the last owner abandons the value (and leaks its
    /// block); any other owner only gives up its share.
    unsafe fn abandon_in_place(this: NonNull<Self>) {
        // SAFETY: the caller passes a live `PooledRc` that it will not use or drop again.
        unsafe {
            let shared = this.as_ref().shared;
            if (*shared.as_ptr()).owners.get() == 1 {
                T::abandon_in_place(NonNull::from(&mut (*shared.as_ptr()).value));
            } else {
                core::ptr::drop_in_place(this.as_ptr());
            }
        }
    }
}

/// Access to the value: a borrow of its owner (one thread, so no lock is needed).
pub struct Guard<'parent, T> {
    value: &'parent T,
}

impl<T> Deref for Guard<'_, T> {
    type Target = T;

    fn deref(&self) -> &T {
        self.value
    }
}

impl<'parent, T: Send + Debug + Abandonable> LockGuard<'parent, T> for Guard<'parent, T> {}

impl<T: Send + Debug + Abandonable> ArcSyncPolicy<T> for PooledRc<T> {
    type LockGuard<'parent>
        = Guard<'parent, T>
    where
        Self: 'parent,
        T: 'parent;

    fn new(value: T) -> Result<Self, ArcSyncPolicyCreationError> {
        let shared = Self::take_block();
        // SAFETY: the block is unused, sized and aligned for a `Shared<T>`.
        unsafe {
            shared.as_ptr().write(Shared {
                owners: Cell::new(1),
                value,
            })
        };
        Ok(PooledRc {
            shared,
            _not_send: PhantomData,
        })
    }

    fn lock(&self) -> Guard<'_, T> {
        Guard {
            value: &self.shared().value,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug)]
    struct Counted<'a>(&'a Cell<u32>, [u64; 4]);

    impl Drop for Counted<'_> {
        fn drop(&mut self) {
            self.0.set(self.0.get() + 1);
        }
    }

    // The tests only drop values, never abandon them.
    impl Abandonable for Counted<'_> {
        unsafe fn abandon_in_place(_this: NonNull<Self>) {}
    }

    // SAFETY (test only): the values never leave the test's thread.
    unsafe impl Send for Counted<'_> {}

    #[test]
    fn the_value_is_dropped_once_with_its_last_owner() {
        let drops = Cell::new(0);
        let first = PooledRc::new(Counted(&drops, [7; 4])).unwrap();
        let second = first.clone();
        assert_eq!(first.lock().1, [7; 4]);
        drop(first);
        assert_eq!(drops.get(), 0, "dropped while an owner is left");
        assert_eq!(second.lock().1, [7; 4]);
        drop(second);
        assert_eq!(drops.get(), 1);
    }

    #[test]
    fn a_freed_small_block_is_the_next_one_taken() {
        let drops = Cell::new(0);
        let first = PooledRc::new(Counted(&drops, [1; 4])).unwrap();
        let address = first.shared.as_ptr() as usize;
        drop(first);
        let second = PooledRc::new(Counted(&drops, [2; 4])).unwrap();
        assert_eq!(
            second.shared.as_ptr() as usize,
            address,
            "the block was not reused"
        );
        assert_eq!(second.lock().1, [2; 4]);
    }

    #[derive(Debug)]
    struct Large([u64; 40]);

    impl Abandonable for Large {
        unsafe fn abandon_in_place(_this: NonNull<Self>) {}
    }

    #[test]
    fn a_large_value_gets_a_block_of_its_own() {
        const { assert!(!PooledRc::<Large>::POOLED && PooledRc::<Counted>::POOLED) };
        let big = PooledRc::new(Large([3; 40])).unwrap();
        let copy = big.clone();
        drop(big);
        assert_eq!(copy.lock().0[39], 3);
    }
}

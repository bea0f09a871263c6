//! Small heap blocks of one size, kept on free lists for reuse: the storage of the pooled
//! port-sharing policies ([`PooledRc`](super::pooled_rc::PooledRc) per thread,
//! [`PooledArc`](super::pooled_arc::PooledArc) per process).
//!
//! A value that fits a block ([`fits`]) lives in one of [`BLOCK_BYTES`] bytes; a block freed
//! goes on a [`FreeList`] and the next value taken from that list reuses it, so after the first
//! loans neither taking nor giving back calls the allocator. Larger values get a block of
//! their own size from the allocator. The list is intrusive (a free block's first word links
//! the next), so a free never allocates either.

use core::alloc::Layout;
use core::ptr::NonNull;
use std::alloc::{alloc, dealloc, handle_alloc_error};

/// Size of a pooled block, bytes (a loan's bookkeeping, iceoryx2 0.10's
/// `ChunkMutInnerSharedState`, takes 32 bytes; with a count, and for `PooledArc` iceoryx2's
/// process-local mutex beside it, it fits: tests/no_allocation.rs would count an allocation
/// per loan otherwise).
const BLOCK_BYTES: usize = 128;
/// Alignment of a pooled block, bytes.
const BLOCK_ALIGN: usize = 16;
const BLOCK: Layout = match Layout::from_size_align(BLOCK_BYTES, BLOCK_ALIGN) {
    Ok(layout) => layout,
    Err(_) => panic!("a valid block layout"),
};

/// Whether a `T` fits a pooled block (decided per type, at compile time).
pub const fn fits<T>() -> bool {
    let layout = Layout::new::<T>();
    layout.size() <= BLOCK_BYTES && layout.align() <= BLOCK_ALIGN
}

/// The layout of a `T`'s block: a pooled block when it [`fits`], else `T`'s own.
const fn layout<T>() -> Layout {
    if fits::<T>() {
        BLOCK
    } else {
        Layout::new::<T>()
    }
}

/// A new block for a `T` from the allocator (uninitialised). `T` must not be zero-sized.
pub fn allocate<T>() -> NonNull<T> {
    let layout = layout::<T>();
    // SAFETY: the layout has a non-zero size (the pooled types hold a count).
    let block = unsafe { alloc(layout) };
    NonNull::new(block)
        .unwrap_or_else(|| handle_alloc_error(layout))
        .cast()
}

/// Gives a block back to the allocator.
///
/// # Safety
/// `block` came from [`allocate::<T>`] (or a [`FreeList`] of `T`s that fit) and is unused.
pub unsafe fn deallocate<T>(block: NonNull<T>) {
    // SAFETY: allocated with this layout (see the contract).
    unsafe { dealloc(block.as_ptr().cast(), layout::<T>()) };
}

/// A free block: its first word links the next.
struct FreeBlock {
    next: *mut FreeBlock,
}

/// A stack of unused pooled blocks.
pub struct FreeList {
    head: *mut FreeBlock,
}

// SAFETY: the list owns plain unused memory; whoever holds the list may hand it out.
unsafe impl Send for FreeList {}

impl FreeList {
    pub const fn new() -> Self {
        FreeList {
            head: core::ptr::null_mut(),
        }
    }

    /// The block freed last, if any (uninitialised; holds any `T` that [`fits`]).
    pub fn pop<T>(&mut self) -> Option<NonNull<T>> {
        debug_assert!(fits::<T>());
        let block = NonNull::new(self.head)?;
        // SAFETY: a block on the list is unused and starts with its link.
        self.head = unsafe { block.as_ref().next };
        Some(block.cast())
    }

    /// Puts an unused block on the list.
    ///
    /// # Safety
    /// `block` is a pooled block (from [`allocate`] or a list, of a `T` that [`fits`]) whose
    /// value has been dropped or abandoned, and nothing else refers to it.
    pub unsafe fn push<T>(&mut self, block: NonNull<T>) {
        debug_assert!(fits::<T>());
        let block = block.as_ptr().cast::<FreeBlock>();
        // SAFETY: the block is unused and at least a pointer in size and alignment.
        unsafe { block.write(FreeBlock { next: self.head }) };
        self.head = block;
    }

    /// Returns every block on the list to the allocator.
    pub fn release(&mut self) {
        while let Some(block) = self.pop::<FreeBlock>() {
            // SAFETY: every block on the list is a pooled block and unused.
            unsafe { deallocate(block) };
        }
    }
}

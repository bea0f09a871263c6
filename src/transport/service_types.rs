//! armhil's own iceoryx2 service types: iceoryx2's `ipc` setup with one change each.
//! - [`IpcPooled`]: the port-sharing policy ([`PooledRc`](super::pooled_rc::PooledRc)
//!   instead of `Rc`), so that a loan allocates nothing. Everything in shared memory and every
//!   socket is `ipc`'s: raw `ipc` peers meet it in the same domain. The endpoints' samples and
//!   stock wake-ups use it.
//! - [`IpcPooledThreadsafe`]: the same for ports that threads share (`ipc_threadsafe` with
//!   [`PooledArc`](super::pooled_arc::PooledArc) instead of an `Arc` and a mutex per value):
//!   the bridge's outbound samples and stock wake-ups.
//! - [`Futex`], [`FutexThreadsafe`]: the event trigger
//!   ([`FutexEvent`](super::futex_event::FutexEvent) instead of a Unix datagram socket). Only
//!   the wake-up services (`state_ready`, `torque_ready`) use them, in a domain of their own
//!   (see [`super::wakeup`]).

use core::fmt::Debug;

use iceoryx2_bb_elementary_traits::testing::abandonable::Abandonable;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use iceoryx2_cal::arc_sync_policy::{
    mutex_protected::MutexProtected, single_threaded::SingleThreaded,
};
use iceoryx2_cal::shm_allocator::bump_allocator::BumpAllocator;
use iceoryx2_cal::shm_allocator::pool_allocator::PoolAllocator;
use iceoryx2_cal::{
    bag, dynamic_storage, event, hash, monitoring, reactor, resizable_shared_memory, serialize,
    shared_memory, static_storage, zero_copy_connection,
};

use super::pooled_arc::PooledArc;
use super::pooled_rc::PooledRc;

/// One service type: `ipc`'s building blocks, the given event trigger and the given
/// thread-safety policy of the ports.
macro_rules! ipc_service {
    ($(#[$doc:meta])* $name:ident, $event:ty, $policy:ident) => {
        $(#[$doc])*
        #[derive(Debug, Clone)]
        pub struct $name {}

        impl iceoryx2::service::Service for $name {
            type StaticStorage = static_storage::recommended::Ipc;
            type ConfigSerializer = serialize::recommended::Recommended;
            type PersistentDynamicStorage<T: Debug + Send + Sync + ZeroCopySend + 'static> =
                dynamic_storage::recommended::PersistentIpc<T>;
            type Bag = bag::recommended::Recommended;
            type DynamicStorage<T: Debug + Send + Sync + ZeroCopySend + 'static> =
                dynamic_storage::recommended::Ipc<T>;
            type ServiceNameHasher = hash::recommended::Recommended;
            type SharedMemory = shared_memory::recommended::Ipc<PoolAllocator>;
            type ResizableSharedMemory = resizable_shared_memory::recommended::Ipc<PoolAllocator>;
            type Connection = zero_copy_connection::recommended::Ipc;
            type Event = $event;
            type Monitoring = monitoring::recommended::Ipc;
            type Reactor = reactor::recommended::Ipc;
            type ArcThreadSafetyPolicy<T: Send + Debug + Abandonable> = $policy<T>;
            type BlackboardMgmt<KeyType: Send + Sync + Debug + ZeroCopySend + 'static> =
                dynamic_storage::recommended::Ipc<KeyType>;
            type BlackboardPayload = shared_memory::recommended::Ipc<BumpAllocator>;
            type UniqueId = iceoryx2::unique_id_generator::unique_system_id::UniqueSystemId;
        }

        impl iceoryx2::service::internal::ServiceInternal<$name> for $name {}
    };
}

ipc_service!(
    /// `ipc` whose loans allocate nothing, ports used on one thread (the plant, the
    /// controllers).
    IpcPooled,
    event::recommended::Ipc,
    PooledRc
);

ipc_service!(
    /// `ipc` whose loans allocate nothing, ports shared between threads behind a mutex of
    /// this process's (the bridge's Zenoh callbacks).
    IpcPooledThreadsafe,
    event::recommended::Ipc,
    PooledArc
);

ipc_service!(
    /// Futex wake-ups, ports used on one thread (the plant, the controllers).
    Futex,
    super::futex_event::FutexEvent,
    SingleThreaded
);

ipc_service!(
    /// Futex wake-ups, ports shared between threads behind a mutex of this process's
    /// (the bridge's Zenoh callbacks).
    FutexThreadsafe,
    super::futex_event::FutexEvent,
    MutexProtected
);

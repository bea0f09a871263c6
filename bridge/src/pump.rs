//! The two pumps of a bridge: samples of the local domain out to Zenoh, samples from Zenoh
//! into the local domain. Each runs on a thread of its own, with ports of its own; they
//! share only atomics.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use armhil::timing::{monotonic_ns, stop_requested};
use armhil::transport::{Inbound, Outbound};
use armhil::wire::{StateSample, TorqueSample};
use zenoh::Wait;

use crate::link::LinkError;

/// A wire sample the bridge carries as its bytes (`#[repr(C)]`, no padding, every bit pattern
/// a valid value: u32, u64 and f64 fields only; the wire's layout test pins the sizes).
pub trait WireSample: Copy + std::fmt::Debug + iceoryx2::prelude::ZeroCopySend + 'static {}

impl WireSample for StateSample {}
impl WireSample for TorqueSample {}

/// The sample's bytes, as they lie in shared memory.
fn bytes_of<T: WireSample>(sample: &T) -> &[u8] {
    // SAFETY: T is a #[repr(C)] struct of plain numbers without padding; the slice borrows it.
    unsafe { std::slice::from_raw_parts((sample as *const T).cast::<u8>(), size_of::<T>()) }
}

/// A sample from exactly `size_of::<T>()` bytes (None for any other length).
pub fn sample_from<T: WireSample>(bytes: &[u8]) -> Option<T> {
    if bytes.len() != size_of::<T>() {
        return None;
    }
    // SAFETY: the length is T's size and every bit pattern is a valid T (numbers only).
    Some(unsafe { std::ptr::read_unaligned(bytes.as_ptr().cast::<T>()) })
}

/// What a pump did, read by the progress line and the summary.
#[derive(Default)]
pub struct Counters {
    /// Samples passed on.
    pub relayed: AtomicU64,
    /// Payloads from Zenoh that are no sample of this wire (wrong size): dropped.
    pub malformed: AtomicU64,
    /// Samples that could not be published (loan or send failed, link refused): dropped.
    pub lost: AtomicU64,
}

impl Counters {
    fn count(counter: &AtomicU64) {
        counter.fetch_add(1, Ordering::Relaxed);
    }

    pub fn get(counter: &AtomicU64) -> u64 {
        counter.load(Ordering::Relaxed)
    }
}

/// When each recent state was passed on: (seq, CLOCK_MONOTONIC ns) in a ring indexed by seq,
/// written by one pump and read by the other, so that the answer's wait is known.
pub struct StateTimes {
    slots: [(AtomicU64, AtomicU64); 64],
}

impl Default for StateTimes {
    fn default() -> Self {
        StateTimes {
            slots: std::array::from_fn(|_| (AtomicU64::new(u64::MAX - 1), AtomicU64::new(0))),
        }
    }
}

impl StateTimes {
    pub fn record(&self, seq: u64, now_ns: u64) {
        let (slot_seq, slot_time) = &self.slots[(seq % 64) as usize];
        slot_time.store(now_ns, Ordering::Relaxed);
        slot_seq.store(seq, Ordering::Release);
    }

    /// Nanoseconds since state `seq` was passed on, if it is still in the ring.
    pub fn since(&self, seq: u64, now_ns: u64) -> Option<u64> {
        let (slot_seq, slot_time) = &self.slots[(seq % 64) as usize];
        (slot_seq.load(Ordering::Acquire) == seq)
            .then(|| now_ns.saturating_sub(slot_time.load(Ordering::Relaxed)))
    }
}

/// Local samples out to Zenoh until a stop is requested: wakes on the local peer's event,
/// takes every queued sample and puts each (`touch` sees it first, with the time).
pub fn local_to_zenoh<T: WireSample>(
    inbound: &Inbound<T>,
    publisher: &zenoh::pubsub::Publisher<'static>,
    counters: &Counters,
    mut touch: impl FnMut(&T, u64),
) {
    while !stop_requested() {
        inbound.wait(100_000_000);
        while let Some(sample) = inbound.receive() {
            touch(&sample, monotonic_ns());
            match publisher.put(bytes_of(&sample)).wait() {
                Ok(()) => Counters::count(&counters.relayed),
                Err(_) => Counters::count(&counters.lost),
            }
        }
    }
}

/// Samples from Zenoh into the local domain, published from Zenoh's receive thread the
/// moment each arrives (no hand-over to another thread); `touch` may change what the relay
/// owns (the publish time, the measured wait). Runs until the returned subscriber is dropped.
pub fn zenoh_to_local<T: WireSample + Send>(
    session: &zenoh::Session,
    key: &str,
    outbound: Outbound<T>,
    counters: Arc<Counters>,
    touch: impl Fn(&mut T, u64) + Send + Sync + 'static,
) -> Result<zenoh::pubsub::Subscriber<()>, LinkError> {
    session
        .declare_subscriber(key.to_string())
        .callback(move |message| {
            let Some(mut sample) = sample_from::<T>(&message.payload().to_bytes()) else {
                Counters::count(&counters.malformed);
                return;
            };
            touch(&mut sample, monotonic_ns());
            match outbound.publish(sample) {
                Ok(()) => Counters::count(&counters.relayed),
                Err(_) => Counters::count(&counters.lost),
            }
        })
        .wait()
        .map_err(|e| LinkError(format!("cannot subscribe to {key}: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_survive_their_bytes_and_other_lengths_are_refused() {
        let state = StateSample::new(7, 0.007, &[0.1, -0.2, 0.3], &[1.0, 2.0, 3.0], 9);
        let back: StateSample = sample_from(bytes_of(&state)).unwrap();
        assert_eq!(back, state);
        let torque = TorqueSample::answer(7, &[1.5; 7], 42);
        let back: TorqueSample = sample_from(bytes_of(&torque)).unwrap();
        assert_eq!(back, torque);
        assert!(sample_from::<TorqueSample>(bytes_of(&state)).is_none());
        assert!(sample_from::<StateSample>(&bytes_of(&state)[..295]).is_none());
    }

    #[test]
    fn state_times_answer_only_for_the_seq_they_hold() {
        let times = StateTimes::default();
        times.record(5, 1_000);
        assert_eq!(times.since(5, 1_750), Some(750));
        assert_eq!(times.since(69, 2_000), None, "same slot, other seq");
        times.record(69, 3_000);
        assert_eq!(times.since(5, 3_100), None, "overwritten");
        assert_eq!(times.since(u64::MAX, 0), None, "an empty slot holds no seq");
    }
}

//! Timing: the absolute-deadline clock, real-time process settings, stop signals and
//! latency histograms.

mod clock;
mod histograms;
mod rt;
mod signals;

pub use clock::{monotonic_ns, sleep_until_ns, wait_until, TickWait};
pub use histograms::{table_header, LatencyHistogram, REPORTED_PERCENTILES};
pub use rt::{
    apply as apply_rt, apply_or_warn as apply_rt_or_warn, leave_fifo, raise_fifo_by_one, RtGuard,
    RtOptions,
};
pub use signals::{install_stop_handler, stop_requested, stop_signal};

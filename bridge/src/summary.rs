//! What a bridge did, printed at exit and optionally written as JSON.

use std::time::Duration;

use hdrhistogram::Histogram;

use crate::pump::Counters;
use crate::sides::Shared;

/// A histogram of waits, ns (1 ns to 60 s, 3 significant digits).
pub fn histogram() -> Histogram<u64> {
    Histogram::new_with_bounds(1, 60_000_000_000, 3).expect("valid histogram bounds")
}

/// The summary of a bridge's life.
pub struct Summary {
    side: &'static str,
    prefix: String,
    seconds: f64,
    out: [u64; 3],
    inbound: [u64; 3],
    /// Percentiles (µs) of the wait between passing a state on and receiving its torque, as
    /// this bridge saw it: (p50, p99, p99.9, max, count).
    wait_us: Option<(f64, f64, f64, f64, u64)>,
    /// Heap allocations of the whole process while it ran (Zenoh's included).
    allocations: u64,
}

fn counts(c: &Counters) -> [u64; 3] {
    [
        Counters::get(&c.relayed),
        Counters::get(&c.malformed),
        Counters::get(&c.lost),
    ]
}

impl Summary {
    pub fn new(
        side: &'static str,
        prefix: &str,
        elapsed: Duration,
        shared: &Shared,
        allocations: u64,
    ) -> Self {
        let waits = shared.waits.lock().ok().map(|h| h.clone());
        let us = |h: &Histogram<u64>, q: f64| h.value_at_quantile(q) as f64 / 1e3;
        Summary {
            side,
            prefix: prefix.to_string(),
            seconds: elapsed.as_secs_f64(),
            out: counts(&shared.out),
            inbound: counts(&shared.inbound),
            wait_us: waits.filter(|h| !h.is_empty()).map(|h| {
                (
                    us(&h, 0.5),
                    us(&h, 0.99),
                    us(&h, 0.999),
                    h.max() as f64 / 1e3,
                    h.len(),
                )
            }),
            allocations,
        }
    }

    /// Which wait this side measures.
    fn wait_meaning(&self) -> &'static str {
        if self.side == "plant" {
            "state out to torque in: network both ways, the far host's hops, controller compute"
        } else {
            "state published here to torque received here: the local hops and controller compute"
        }
    }

    /// Heap allocations per second of the run.
    fn allocations_per_second(&self) -> f64 {
        self.allocations as f64 / self.seconds.max(1e-9)
    }

    pub fn text(&self) -> String {
        let (out_kind, in_kind) = if self.side == "plant" {
            ("states", "torques")
        } else {
            ("torques", "states")
        };
        let mut text = format!(
            "armhil-bridge ({} side, prefix {:?}, {:.1} s): {out_kind} out {}, {in_kind} in {} (malformed {}, lost {})",
            self.side,
            self.prefix,
            self.seconds,
            self.out[0],
            self.inbound[0],
            self.inbound[1],
            self.out[2] + self.inbound[2]
        );
        text += &format!(
            "\n  heap allocations: {} ({:.0}/s: the liveness scans of the node list and Zenoh's send and receive paths; none in the local peer's process)",
            self.allocations,
            self.allocations_per_second()
        );
        if let Some((p50, p99, p999, max, n)) = self.wait_us {
            text += &format!(
                "\n  wait ({}), {n} samples: p50 {p50:.1} us, p99 {p99:.1} us, p99.9 {p999:.1} us, max {max:.1} us",
                self.wait_meaning()
            );
        }
        text
    }

    pub fn json(&self) -> String {
        let wait = self.wait_us.map(|(p50, p99, p999, max, n)| {
            serde_json::json!({"count": n, "p50_us": p50, "p99_us": p99, "p99_9_us": p999, "max_us": max, "meaning": self.wait_meaning()})
        });
        serde_json::to_string_pretty(&serde_json::json!({
            "side": self.side,
            "prefix": self.prefix,
            "seconds": self.seconds,
            "out": {"relayed": self.out[0], "lost": self.out[2]},
            "in": {"relayed": self.inbound[0], "malformed": self.inbound[1], "lost": self.inbound[2]},
            "wait": wait,
            "allocations": self.allocations,
            "allocations_per_second": self.allocations_per_second(),
        }))
        .expect("summary serialises")
    }
}

//! Latency histograms (HdrHistogram, ns resolution, 3 significant digits), their percentile
//! table, and HdrHistogram's percentile-distribution text format (.hgrm).

use std::fmt::Write as _;

use hdrhistogram::Histogram;

/// Percentiles the report prints.
pub const REPORTED_PERCENTILES: [f64; 5] = [50.0, 90.0, 99.0, 99.9, 99.99];

/// A fixed-range histogram of durations in ns (1 ns to 10 s): recording never allocates.
#[derive(Clone, Debug)]
pub struct LatencyHistogram {
    pub name: String,
    pub histogram: Histogram<u64>,
}

impl LatencyHistogram {
    pub fn new(name: impl Into<String>) -> Self {
        LatencyHistogram {
            name: name.into(),
            histogram: Histogram::new_with_bounds(1, 10_000_000_000, 3)
                .expect("valid histogram bounds"),
        }
    }

    /// Records one duration (clamped to the range), ns.
    #[inline]
    pub fn record_ns(&mut self, ns: u64) {
        self.histogram.saturating_record(ns.max(1));
    }

    pub fn count(&self) -> u64 {
        self.histogram.len()
    }

    /// Value at percentile `p` (0-100), µs.
    pub fn percentile_us(&self, p: f64) -> f64 {
        self.histogram.value_at_quantile(p / 100.0) as f64 / 1e3
    }

    pub fn max_us(&self) -> f64 {
        self.histogram.max() as f64 / 1e3
    }

    /// One table row: name, count, p50 .. p99.99, max in µs.
    pub fn table_row(&self) -> String {
        let mut row = format!("{:<28}{:>9}", self.name, self.count());
        for p in REPORTED_PERCENTILES {
            let _ = write!(row, "{:>10.1}", self.percentile_us(p));
        }
        let _ = write!(row, "{:>10.1}", self.max_us());
        row
    }

    /// The percentile distribution in HdrHistogram's .hgrm text format, values in µs.
    pub fn to_hgrm(&self) -> String {
        let h = &self.histogram;
        let mut out = String::from("       Value     Percentile TotalCount 1/(1-Percentile)\n\n");
        let mut total = 0u64;
        for v in h.iter_quantiles(1) {
            total += v.count_since_last_iteration();
            let q = v.quantile_iterated_to();
            let inverse = if q < 1.0 {
                format!("{:14.2}", 1.0 / (1.0 - q))
            } else {
                String::new()
            };
            let _ = writeln!(
                out,
                "{:12.3} {:14.12} {:10} {inverse}",
                v.value_iterated_to() as f64 / 1e3,
                q,
                total,
            );
        }
        let _ = writeln!(
            out,
            "#[Mean    = {:12.3}, StdDeviation   = {:12.3}]\n#[Max     = {:12.3}, Total count    = {:12}]\n#[Buckets = {:12}, SubBuckets     = {:12}]",
            h.mean() / 1e3,
            h.stdev() / 1e3,
            h.max() as f64 / 1e3,
            h.len(),
            h.buckets(),
            h.distinct_values()
        );
        out
    }
}

/// Header matching [`LatencyHistogram::table_row`].
pub fn table_header() -> String {
    let mut row = format!("{:<28}{:>9}", "[us]", "count");
    for p in REPORTED_PERCENTILES {
        let _ = write!(row, "{:>10}", format!("p{p}"));
    }
    let _ = write!(row, "{:>10}", "max");
    row
}

//! Order statistics of a few repeated measurements, for the bench harnesses' tables.

/// `(median, least, greatest)` of `values` (not empty); the median of an even count is the
/// mean of the middle two.
pub fn median_range(values: &[f64]) -> (f64, f64, f64) {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    let median = if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    };
    (median, sorted[0], sorted[n - 1])
}

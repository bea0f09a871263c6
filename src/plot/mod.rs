//! PNG plots (plotters, DejaVu Sans embedded: no system fonts needed): a run's trajectory
//! panels and the percentile distribution of latency histograms.

mod latency;
mod trajectory;

use std::sync::Once;

use plotters::style::FontStyle;

pub use latency::plot_percentiles;
pub use trajectory::write_plots;

static FONT: Once = Once::new();

/// Registers the embedded font once per process (plotters has no font otherwise).
fn register_font() {
    FONT.call_once(|| {
        // The embedded font is valid; a failure would only mean text-less plots.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

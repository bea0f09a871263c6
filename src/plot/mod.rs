//! PNG plots (plotters, DejaVu Sans embedded: no system fonts needed): a run's trajectory
//! panels, the percentile distribution of latency histograms and work-precision diagrams.

mod latency;
mod trajectory;
mod work_precision;

use std::sync::Once;

use plotters::style::FontStyle;

pub use latency::plot_percentiles;
pub use trajectory::write_plots;
pub use work_precision::{plot_work_precision, WorkPrecisionSeries};

static FONT: Once = Once::new();

/// Line colours, in order (matplotlib's first eight).
const PALETTE: [plotters::style::RGBColor; 8] = [
    plotters::style::RGBColor(31, 119, 180),
    plotters::style::RGBColor(214, 39, 40),
    plotters::style::RGBColor(44, 160, 44),
    plotters::style::RGBColor(148, 103, 189),
    plotters::style::RGBColor(255, 127, 14),
    plotters::style::RGBColor(140, 86, 75),
    plotters::style::RGBColor(227, 119, 194),
    plotters::style::RGBColor(127, 127, 127),
];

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

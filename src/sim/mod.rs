//! Offline simulation of a scenario (`armhil sim`): the loop, its outputs and plots.

mod output;
pub(crate) mod plots;
mod run;
mod setup;
mod summary;

pub use output::{
    column_names, format_row, read_trajectory_csv, write_trajectory_csv, CsvTable,
    TrajectoryCsvWriter,
};
pub use plots::write_plots;
pub use run::{simulate, Row, RunRecord, SimLoop};
pub use setup::{build, build_for, load, BuiltinController, LoopSettings, SimSetup};
pub use summary::{RunSummary, SimSummary, SummaryAccumulator};

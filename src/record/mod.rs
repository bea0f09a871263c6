//! What a run leaves behind: the rows of a run ([`Row`]), `trajectory.csv` (the reference
//! trajectories' columns), `summary.json` figures, the recorder thread that writes the HIL
//! plant's ticks without blocking its loop, and the run folder that holds them.

mod csv;
mod recorder;
mod row;
mod run_folder;
mod summary;
mod writeback;

pub use csv::{column_names, format_row, write_trajectory_csv, TrajectoryCsvWriter};
pub use recorder::{
    Recorder, RecordingSummary, TickRecord, WhenFull, CHANNEL_CAPACITY, HIL_COLUMNS,
};
pub use row::{Row, RunRecord};
pub use run_folder::{
    check_usable, run_id, update_latest, RunFolder, RunFolderError, LATEST_LINK, PARTIAL_SUFFIX,
    RUNNING_MARKER,
};
pub use summary::{
    RunSummary, SimSummary, SummaryAccumulator, DIVERGED_QD_RAD_S, DIVERGED_Q_RAD,
    ERROR_WINDOW_START_S,
};

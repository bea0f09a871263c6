//! The run recorder: a thread that writes every tick to CSV and to the run's view (run.mcap,
//! and the live Foxglove server with `--live`), fed by a bounded crossbeam channel. The 1 kHz
//! loop only `try_send`s: it never blocks on disk or network; a full channel drops the row and
//! counts it, and the count is reported.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::thread::JoinHandle;

use crossbeam_channel::{bounded, Sender, TrySendError};

use super::{column_names, format_row, Row};
use crate::view::{RunView, TickTiming};

/// Capacity of the channel: 30 s of 1 kHz ticks.
pub const CHANNEL_CAPACITY: usize = 30_000;

/// One recorded tick: the `armhil sim` columns plus the HIL ones.
#[derive(Clone, Copy, Debug)]
pub struct TickRecord<const N: usize> {
    pub row: Row<N>,
    /// State publish to torque receive, µs (NaN on a miss).
    pub round_trip_us: f64,
    /// The torque did not arrive by the deadline (held or zero torque applied).
    pub missed: bool,
    /// The plant was faulted (braked) over this period.
    pub faulted: bool,
    /// Plant wake-up after the tick's deadline, µs (NaN in lockstep or a slept-through tick).
    pub wake_lateness_us: f64,
    /// Compute time the controller reported, µs (NaN on a miss).
    pub controller_compute_us: f64,
    /// The plant step that produced this state, µs (NaN for the first tick).
    pub plant_step_us: f64,
}

impl<const N: usize> TickRecord<N> {
    fn timing(&self) -> TickTiming {
        TickTiming {
            round_trip_us: self.round_trip_us,
            wake_lateness_us: self.wake_lateness_us,
            controller_compute_us: self.controller_compute_us,
            plant_step_us: self.plant_step_us,
            missed: self.missed,
            faulted: self.faulted,
        }
    }
}

/// What the recorder thread did.
#[derive(Clone, Debug)]
pub struct RecordingSummary {
    pub path: PathBuf,
    pub rows_written: u64,
    /// Rows not recorded: the channel was full, or writing had failed.
    pub rows_dropped: u64,
    /// Why writing stopped early (disk full, I/O error), if it did.
    pub error: Option<String>,
}

/// Handle of a running recorder.
pub struct Recorder<const N: usize> {
    sender: Option<Sender<TickRecord<N>>>,
    /// Rows written, and what failed (the message names the file).
    handle: Option<JoinHandle<(u64, Option<String>)>>,
    path: PathBuf,
    dropped: u64,
}

/// Extra columns after the `armhil sim` ones.
pub const HIL_COLUMNS: [&str; 3] = ["rtt_us", "missed", "faulted"];

impl<const N: usize> Recorder<N> {
    /// Creates `path` and starts the writer thread (the header is written at once, so a file
    /// that cannot be written fails here, before the run); every tick also goes to `view`.
    pub fn start(
        path: &Path,
        comment: &str,
        with_reference: bool,
        mut view: RunView<N>,
    ) -> std::io::Result<Self> {
        let file = std::fs::File::create(path)?;
        let mut out = std::io::BufWriter::with_capacity(1 << 20, file);
        writeln!(out, "# {}", comment.replace('\n', " "))?;
        let mut header = column_names(N, with_reference);
        header.extend(HIL_COLUMNS.iter().map(|c| c.to_string()));
        writeln!(out, "{}", header.join(","))?;
        out.flush()?;
        let (sender, receiver) = bounded::<TickRecord<N>>(CHANNEL_CAPACITY);
        let shown = path.display().to_string();
        let csv_error = move |e: std::io::Error| format!("{shown}: {e}");
        let handle = std::thread::Builder::new()
            .name("armhil-recorder".into())
            .spawn(move || {
                let mut line = String::with_capacity(1024);
                let mut written = 0u64;
                for tick in receiver {
                    line.clear();
                    format_row(&tick.row, &mut line);
                    use std::fmt::Write as _;
                    let _ = write!(
                        line,
                        ",{},{},{}",
                        tick.round_trip_us, tick.missed as u8, tick.faulted as u8
                    );
                    if let Err(e) = writeln!(out, "{line}") {
                        // Stop here: the loop sees a closed channel and counts every later row.
                        let _ = view.finish();
                        return (written, Some(csv_error(e)));
                    }
                    view.tick(&tick.row, Some(&tick.timing()));
                    written += 1;
                }
                let csv = out
                    .into_inner()
                    .map_err(|e| e.into_error())
                    .and_then(|f| f.sync_all());
                let mcap = view.finish();
                match (csv, mcap) {
                    (Ok(()), Ok(())) => (written, None),
                    (Err(e), _) => (written, Some(csv_error(e))),
                    (Ok(()), Err(e)) => (written, Some(e.to_string())),
                }
            })?;
        Ok(Recorder {
            sender: Some(sender),
            handle: Some(handle),
            path: path.to_path_buf(),
            dropped: 0,
        })
    }

    /// Hands a tick to the writer without blocking; counts it if it cannot be taken.
    #[inline]
    pub fn record(&mut self, tick: TickRecord<N>) {
        if let Some(sender) = &self.sender {
            match sender.try_send(tick) {
                Ok(()) => {}
                Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => {
                    self.dropped += 1
                }
            }
        }
    }

    /// Rows dropped so far.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Closes the channel, waits for the writer to flush and sync, and reports (an I/O
    /// failure is part of the summary; rows buffered but not written count as dropped).
    pub fn finish(mut self) -> RecordingSummary {
        drop(self.sender.take());
        let (written, error) = match self.handle.take().map(|h| h.join()) {
            Some(Ok(result)) => result,
            Some(Err(_)) => (0, Some("recorder thread panicked".to_string())),
            None => (0, None),
        };
        RecordingSummary {
            path: self.path.clone(),
            rows_written: written,
            rows_dropped: self.dropped,
            error,
        }
    }
}

//! The run recorder: a thread that writes every tick to CSV and to the run's view (run.mcap,
//! and the live Foxglove server with `--live`), fed by a bounded crossbeam channel.
//! - Realtime ([`WhenFull::Drop`]): the 1 kHz loop only `try_send`s, so it never blocks on
//!   disk or network; a full channel drops the row and counts it.
//! - Lockstep ([`WhenFull::Wait`]): there is no deadline, so the loop waits for room and no
//!   row is lost to the loop outrunning the writer.
//!
//! Either way a dropped row is counted, and a run that dropped one fails (the report says so).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crossbeam_channel::{bounded, Receiver, Sender, TryRecvError, TrySendError};

use super::csv::push_number;
use super::writeback::StreamedFile;
use super::{column_names, format_row, Row};
use crate::view::{RunView, TickTiming};

/// Largest capacity of the channel: 30 s of 1 kHz ticks. A shorter run gets a channel of
/// its own length (see [`Recorder::start`]).
pub const CHANNEL_CAPACITY: usize = 30_000;

/// How often a waiting loop looks whether the writer has made room. The writer takes about
/// 11 µs per row, so it writes about 18 rows per look.
const DRAIN_POLL: Duration = Duration::from_micros(200);

/// How often a lockstep writer that has caught up looks for rows again (see [`next_tick`]).
const WRITER_POLL: Duration = Duration::from_millis(1);

/// A writer that has taken no row for this long is stuck (a stalled disk): a loop asked to
/// stop gives up waiting for it.
const STUCK_AFTER: Duration = Duration::from_millis(100);

/// What [`Recorder::record`] does when the channel is full.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WhenFull {
    /// Drop the row and count it: the loop never waits on the writer (realtime).
    Drop,
    /// Wait for room (lockstep, which has no deadline): until the writer has emptied half the
    /// channel, so that a loop that outruns it hands over half a channel at a time, not one
    /// wake-up per row. The row is dropped and counted only when the writer has failed, or
    /// when a stop is asked for while the writer is stuck.
    Wait,
}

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
    when_full: WhenFull,
    dropped: u64,
}

/// Extra columns after the `armhil sim` ones.
pub const HIL_COLUMNS: [&str; 3] = ["rtt_us", "missed", "faulted"];

/// The writer's next tick, None once the loop has closed the channel and it is empty.
/// - Realtime ([`WhenFull::Drop`]): it sleeps in the channel, and the loop's send wakes it,
///   off the deadline's path (a period has hundreds of µs to spare).
/// - Lockstep ([`WhenFull::Wait`]): it looks every [`WRITER_POLL`] when it has caught up,
///   and is never woken. A writer that waits in the channel takes each row as soon as it is
///   sent, so it reads the channel's counters right after every write of the loop's; taking
///   them a millisecond's worth at a time made the default lockstep loop 2 to 7 % faster on
///   the paper's scenario (benches/README.md), with as many `futex` calls as before.
fn next_tick<const N: usize>(
    receiver: &Receiver<TickRecord<N>>,
    when_full: WhenFull,
) -> Option<TickRecord<N>> {
    match when_full {
        WhenFull::Drop => receiver.recv().ok(),
        WhenFull::Wait => loop {
            match receiver.try_recv() {
                Ok(tick) => return Some(tick),
                Err(TryRecvError::Empty) => std::thread::sleep(WRITER_POLL),
                Err(TryRecvError::Disconnected) => return None,
            }
        },
    }
}

impl<const N: usize> Recorder<N> {
    /// Creates `path` and starts the writer thread (the header is written at once, so a file
    /// that cannot be written fails here, before the run); every tick also goes to `view`.
    /// The channel holds `rows`, the run's length in ticks, up to [`CHANNEL_CAPACITY`]: a run
    /// that fits never fills it, and a short run does not allocate (and, under `mlockall`,
    /// fault in) the 10 MB a 30 000-row channel takes before its first tick.
    pub fn start(
        path: &Path,
        comment: &str,
        with_reference: bool,
        view: RunView<N>,
        when_full: WhenFull,
        rows: usize,
    ) -> std::io::Result<Self> {
        Self::start_with_capacity(
            path,
            comment,
            with_reference,
            view,
            when_full,
            rows.clamp(1, CHANNEL_CAPACITY),
        )
    }

    fn start_with_capacity(
        path: &Path,
        comment: &str,
        with_reference: bool,
        mut view: RunView<N>,
        when_full: WhenFull,
        capacity: usize,
    ) -> std::io::Result<Self> {
        let mut out = StreamedFile::create(path)?;
        writeln!(out, "# {}", comment.replace('\n', " "))?;
        let mut header = column_names(N, with_reference);
        header.extend(HIL_COLUMNS.iter().map(|c| c.to_string()));
        writeln!(out, "{}", header.join(","))?;
        out.flush()?;
        let (sender, receiver) = bounded::<TickRecord<N>>(capacity);
        let shown = path.display().to_string();
        let csv_error = move |e: std::io::Error| format!("{shown}: {e}");
        let handle = std::thread::Builder::new()
            .name("armhil-recorder".into())
            .spawn(move || {
                let mut line = String::with_capacity(1024);
                let mut written = 0u64;
                let flag = |set: bool| if set { ",1" } else { ",0" };
                while let Some(tick) = next_tick(&receiver, when_full) {
                    line.clear();
                    format_row(&tick.row, &mut line);
                    push_number(&mut line, tick.round_trip_us);
                    line.push_str(flag(tick.missed));
                    line.push_str(flag(tick.faulted));
                    line.push('\n');
                    if let Err(e) = out.write_all(line.as_bytes()) {
                        // Stop here: the loop sees a closed channel and counts every later row.
                        let _ = view.finish();
                        return (written, Some(csv_error(e)));
                    }
                    view.tick(&tick.row, Some(&tick.timing()));
                    written += 1;
                }
                let csv = out.finish();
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
            when_full,
            dropped: 0,
        })
    }

    /// Hands a tick to the writer (without blocking, or waiting for room: see [`WhenFull`]);
    /// counts it if it cannot be taken.
    #[inline]
    pub fn record(&mut self, mut tick: TickRecord<N>) {
        let Some(sender) = &self.sender else {
            return;
        };
        let taken = loop {
            match sender.try_send(tick) {
                Ok(()) => break true,
                Err(TrySendError::Full(t))
                    if self.when_full == WhenFull::Wait && self.wait_for_room(sender) =>
                {
                    tick = t
                }
                Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => break false,
            }
        };
        if !taken {
            self.dropped += 1;
        }
    }

    /// Sleeps, [`DRAIN_POLL`] at a time, until the writer has emptied half the channel; false
    /// if the writer has stopped (it failed), or if a stop is asked for and the writer has
    /// taken no row for [`STUCK_AFTER`].
    #[cold]
    fn wait_for_room(&self, sender: &Sender<TickRecord<N>>) -> bool {
        let half = sender.capacity().unwrap_or(0) / 2;
        let mut queued = sender.len();
        let mut last_progress = Instant::now();
        while queued > half {
            if self.handle.as_ref().is_none_or(|h| h.is_finished()) {
                return false;
            }
            if crate::timing::stop_requested() && last_progress.elapsed() > STUCK_AFTER {
                return false;
            }
            std::thread::sleep(DRAIN_POLL);
            let now_queued = sender.len();
            if now_queued < queued {
                last_progress = Instant::now();
            }
            queued = now_queued;
        }
        true
    }

    /// Rows dropped so far.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Closes the channel after the last tick: the writer drains it, then flushes and syncs
    /// the files while the caller goes on ([`Recorder::finish`] waits for it). A tick
    /// recorded after this is not taken.
    pub fn close(&mut self) {
        drop(self.sender.take());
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::JointVector;
    use crate::view::ViewSetup;

    /// A scratch folder of the test's own, and a run view (run.mcap) in it.
    fn scratch(tag: &str) -> (PathBuf, RunView<6>) {
        let dir =
            std::env::temp_dir().join(format!("armhil-recorder-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let model = crate::config::load_model::<6>(&crate::config::irb120_config_path()).unwrap();
        let view = RunView::create(
            &dir.join("run.mcap"),
            1e-3,
            ViewSetup {
                model: &model,
                with_reference: false,
                with_timing: true,
                live: None,
            },
        )
        .unwrap();
        (dir, view)
    }

    /// A recorder with a 16-row channel into a scratch folder of its own.
    fn small_recorder(tag: &str, when_full: WhenFull) -> (Recorder<6>, PathBuf) {
        let (dir, view) = scratch(tag);
        let csv = dir.join("trajectory.csv");
        let recorder =
            Recorder::start_with_capacity(&csv, "test", false, view, when_full, 16).unwrap();
        (recorder, dir)
    }

    fn tick(k: u64) -> TickRecord<6> {
        TickRecord {
            row: Row {
                t: k as f64 * 1e-3,
                q: JointVector::from_element(0.1),
                qd: JointVector::zeros(),
                tau: JointVector::zeros(),
                desired: None,
            },
            round_trip_us: 10.0,
            missed: false,
            faulted: false,
            wake_lateness_us: f64::NAN,
            controller_compute_us: 1.0,
            plant_step_us: 3.0,
        }
    }

    #[test]
    fn a_waiting_recorder_loses_no_row_to_a_loop_that_outruns_it() {
        // 3000 rows into a 16-row channel as fast as the loop can send them: the writer
        // (CSV and MCAP, about 11 µs a row) falls behind at once, and a dropping recorder
        // loses nearly all of them (by hand: 2996 of the 3000 with WhenFull::Drop).
        let (mut recorder, dir) = small_recorder("wait", WhenFull::Wait);
        for k in 0..3000 {
            recorder.record(tick(k));
        }
        assert_eq!(recorder.dropped(), 0);
        let summary = recorder.finish();
        assert_eq!((summary.rows_written, summary.rows_dropped), (3000, 0));
        assert!(summary.error.is_none(), "{:?}", summary.error);
        let csv = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
        let rows: Vec<&str> = csv.lines().skip(2).collect();
        assert_eq!(rows.len(), 3000);
        assert!(rows[2999].starts_with("2.999,"), "{}", rows[2999]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_dropping_recorder_loses_no_row_of_a_run_that_fits_its_channel() {
        // The realtime mode: 2000 rows (a 2 s run) sent at once, far faster than the writer
        // takes them. The channel is the run's length, so none is dropped (with the 16-row
        // channel above nearly all would be); a run longer than 30 s gets the largest channel.
        let (dir, view) = scratch("fits");
        let csv = dir.join("trajectory.csv");
        let mut recorder =
            Recorder::start(&csv, "test", false, view, WhenFull::Drop, 2000).unwrap();
        assert_eq!(recorder.sender.as_ref().unwrap().capacity(), Some(2000));
        for k in 0..2000 {
            recorder.record(tick(k));
        }
        assert_eq!(recorder.dropped(), 0);
        let summary = recorder.finish();
        assert_eq!((summary.rows_written, summary.rows_dropped), (2000, 0));
        std::fs::remove_dir_all(&dir).unwrap();

        let (dir, view) = scratch("long");
        let csv = dir.join("trajectory.csv");
        let long =
            Recorder::<6>::start(&csv, "test", false, view, WhenFull::Drop, 3_600_001).unwrap();
        assert_eq!(
            long.sender.as_ref().unwrap().capacity(),
            Some(CHANNEL_CAPACITY)
        );
        assert_eq!(long.finish().rows_written, 0);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

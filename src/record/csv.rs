//! `trajectory.csv`: the column layout of the reference trajectories (tests/data/traj_*.csv).

use std::io::Write;
use std::path::Path;

use super::writeback::StreamedFile;
use super::Row;

/// Column names: `t, q1..qN, qd1..qdN, tau1..tauN` and, with a reference trajectory,
/// `q1_des.., qd1_des.., qdd1_des.., e1..eN` (`e = q_des - q`).
pub fn column_names(dof: usize, with_reference: bool) -> Vec<String> {
    let mut names = vec!["t".to_string()];
    let mut group = |prefix: &str, suffix: &str| {
        names.extend((1..=dof).map(|i| format!("{prefix}{i}{suffix}")));
    };
    group("q", "");
    group("qd", "");
    group("tau", "");
    if with_reference {
        group("q", "_des");
        group("qd", "_des");
        group("qdd", "_des");
        group("e", "");
    }
    names
}

/// Appends one row's fields (shortest round-trip decimals by Żmij, comma-separated, no
/// newline) in the order of [`column_names`]. Żmij writes what `{}` does for the same value
/// (`NaN`, `inf` alike) but integers as `2.0` and large or small magnitudes in exponent form
/// (`1e-7`); every CSV reader parses both. It is several times faster than `{}`, and about
/// twice as fast as Ryū, which wrote these digits before.
pub fn format_row<const N: usize>(row: &Row<N>, line: &mut String) {
    line.push_str(zmij::Buffer::new().format(row.t));
    let mut push = |values: &[f64]| {
        for v in values {
            push_number(line, *v);
        }
    };
    push(row.q.as_slice());
    push(row.qd.as_slice());
    push(row.tau.as_slice());
    if let Some(d) = &row.desired {
        push(d.q.as_slice());
        push(d.qd.as_slice());
        push(d.qdd.as_slice());
        push((d.q - row.q).as_slice());
    }
}

/// Appends `,` and `v` in trajectory.csv's digits (those of [`format_row`]): for columns
/// after the row's, such as the HIL ones.
pub fn push_number(line: &mut String, v: f64) {
    line.push(',');
    line.push_str(zmij::Buffer::new().format(v));
}

/// Writes trajectory.csv row by row, as the run goes (a long run is never held in memory).
pub struct TrajectoryCsvWriter {
    out: StreamedFile,
    line: String,
}

impl TrajectoryCsvWriter {
    /// Creates `path` with a leading `#` comment line and the header.
    pub fn create<const N: usize>(
        path: &Path,
        comment: &str,
        with_reference: bool,
    ) -> std::io::Result<Self> {
        let mut out = StreamedFile::create(path)?;
        writeln!(out, "# {}", comment.replace('\n', " "))?;
        writeln!(out, "{}", column_names(N, with_reference).join(","))?;
        Ok(TrajectoryCsvWriter {
            out,
            line: String::with_capacity(64 * 8),
        })
    }

    pub fn write<const N: usize>(&mut self, row: &Row<N>) -> std::io::Result<()> {
        self.line.clear();
        format_row(row, &mut self.line);
        self.line.push('\n');
        self.out.write_all(self.line.as_bytes())
    }

    /// Flushes and syncs the file.
    pub fn finish(self) -> std::io::Result<()> {
        self.out.finish()
    }
}

/// Writes the rows with a leading `#` comment line and the header.
pub fn write_trajectory_csv<const N: usize>(
    path: &Path,
    comment: &str,
    rows: &[Row<N>],
) -> std::io::Result<()> {
    let with_reference = rows.first().is_some_and(|r| r.desired.is_some());
    let mut out = TrajectoryCsvWriter::create::<N>(path, comment, with_reference)?;
    for row in rows {
        out.write(row)?;
    }
    out.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::TrajectorySample;
    use crate::dynamics::JointVector;

    #[test]
    fn every_field_reads_back_to_the_same_bits() {
        let tricky = [
            1e-300,
            -0.0,
            2.0,
            1547.123456789012,
            f64::NAN,
            f64::INFINITY,
        ];
        let v = |k: f64| JointVector::<2>::new(tricky[(k as usize) % 6], 0.1 * k);
        let row = Row::<2> {
            t: 0.001,
            q: v(0.0),
            qd: v(1.0),
            tau: v(2.0),
            desired: Some(TrajectorySample {
                q: v(3.0),
                qd: v(4.0),
                qdd: v(5.0),
            }),
        };
        let mut line = String::new();
        format_row(&row, &mut line);
        // The shortest digits, in the forms every CSV reader (and trajectory.csv's readers
        // in tests/) parse.
        assert!(
            line.starts_with(
                "0.001,1e-300,0.0,-0.0,0.1,2.0,0.2,1547.123456789012,0.30000000000000004,NaN,0.4,inf,"
            ),
            "{line}"
        );
        let fields: Vec<f64> = line.split(',').map(|f| f.parse().unwrap()).collect();
        let e = row.desired.unwrap().q - row.q;
        let expected: Vec<f64> = std::iter::once(row.t)
            .chain(row.q.iter().copied())
            .chain(row.qd.iter().copied())
            .chain(row.tau.iter().copied())
            .chain(row.desired.unwrap().q.iter().copied())
            .chain(row.desired.unwrap().qd.iter().copied())
            .chain(row.desired.unwrap().qdd.iter().copied())
            .chain(e.iter().copied())
            .collect();
        assert_eq!(fields.len(), column_names(2, true).len());
        for (got, want) in fields.iter().zip(&expected) {
            assert!(
                got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                "{got} vs {want} in {line}"
            );
        }
    }
}

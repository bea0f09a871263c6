//! Reading a trajectory CSV back (ours or the reference's), for comparisons in the tests.

use std::path::Path;

/// A CSV table read back: header names and numeric rows.
#[derive(Clone, Debug)]
pub struct CsvTable {
    pub columns: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl CsvTable {
    /// Index of a column by name.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// All values of a named column.
    pub fn values(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.column(name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }
}

/// Reads a trajectory CSV (ours or the reference's): `#` lines skipped, then a header.
pub fn read_trajectory_csv(path: &Path) -> Result<CsvTable, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty());
    let header = lines
        .next()
        .ok_or_else(|| format!("{}: no header", path.display()))?;
    let columns: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
    let mut rows = Vec::new();
    for (n, line) in lines.enumerate() {
        let row: Vec<f64> = line
            .split(',')
            .map(|s| s.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| format!("{}: data row {}: {e}", path.display(), n + 1))?;
        if row.len() != columns.len() {
            return Err(format!(
                "{}: data row {} has {} fields, header has {}",
                path.display(),
                n + 1,
                row.len(),
                columns.len()
            ));
        }
        rows.push(row);
    }
    Ok(CsvTable { columns, rows })
}

/// Asserts that the recording `hil_csv` holds the rows of the offline run `sim_csv` bit for
/// bit, in the columns both have (the HIL recording adds timing columns at the end).
pub fn assert_rows_bit_identical(hil_csv: &Path, sim_csv: &Path, label: &str) {
    let hil = read_trajectory_csv(hil_csv).unwrap();
    let sim = read_trajectory_csv(sim_csv).unwrap();
    assert_eq!(hil.rows.len(), sim.rows.len(), "{label}: row count");
    assert_eq!(&hil.columns[..sim.columns.len()], &sim.columns[..]);
    for (k, (a, b)) in hil.rows.iter().zip(&sim.rows).enumerate() {
        for (c, (x, y)) in a.iter().zip(b).enumerate() {
            assert!(
                x.to_bits() == y.to_bits(),
                "{label}: row {k} column {}: {x} vs {y}",
                sim.columns[c]
            );
        }
    }
}

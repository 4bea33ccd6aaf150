//! Table: `timeseries.csv` read back as named numeric columns (for plots and reports).

use std::collections::HashMap;

/// Columns of a CSV by header name; non-numeric cells read as NaN.
#[derive(Debug, Clone, Default)]
pub struct Table {
    names: Vec<String>,
    columns: HashMap<String, Vec<f64>>,
}

impl Table {
    /// Parses CSV text with a header line.
    pub fn parse(csv: &str) -> Self {
        let mut lines = csv.lines();
        let names: Vec<String> = lines
            .next()
            .unwrap_or("")
            .split(',')
            .map(str::to_string)
            .collect();
        let mut cols: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
        for line in lines.filter(|l| !l.is_empty()) {
            for (i, cell) in line.split(',').enumerate().take(names.len()) {
                cols[i].push(cell.parse().unwrap_or(f64::NAN));
            }
        }
        Table {
            columns: names.iter().cloned().zip(cols).collect(),
            names,
        }
    }

    /// A column, empty if missing.
    pub fn column(&self, name: &str) -> &[f64] {
        self.columns.get(name).map_or(&[], |v| v.as_slice())
    }

    /// Header names in order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.columns.get("time_s").map_or(0, |c| c.len())
    }

    /// Whether the table has no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

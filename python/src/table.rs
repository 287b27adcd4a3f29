//! A CSV file as typed columns (the project's CSV outputs: `points.csv`, `contact_points.csv`,
//! `connections.csv`), each column typed by what all its cells parse as.

use std::path::Path;

use crate::error::ReadError;

/// One column of a table: the narrowest type every cell parses as.
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    /// Every cell an integer in i64.
    Int(Vec<i64>),
    /// Every cell a non-negative integer, some beyond i64 (u64 seeds).
    UInt(Vec<u64>),
    /// Every non-empty cell a number (Rust's f64 syntax: `1e-5`, `NaN`, `inf`); empty cells NaN.
    Float(Vec<f64>),
    /// Every cell `true` or `false`.
    Bool(Vec<bool>),
    /// Anything else, as written.
    Str(Vec<String>),
}

impl Column {
    /// Types the cells of one column (see [`Column`] for the order of the tries).
    fn infer(cells: Vec<String>) -> Self {
        if let Some(v) = cells.iter().map(|c| c.parse::<i64>().ok()).collect() {
            return Column::Int(v);
        }
        if let Some(v) = cells.iter().map(|c| c.parse::<u64>().ok()).collect() {
            return Column::UInt(v);
        }
        let any_number = cells.iter().any(|c| !c.is_empty());
        let floats: Option<Vec<f64>> = cells
            .iter()
            .map(|c| {
                if c.is_empty() {
                    Some(f64::NAN)
                } else {
                    c.parse::<f64>().ok()
                }
            })
            .collect();
        if let (true, Some(v)) = (any_number || cells.is_empty(), floats) {
            return Column::Float(v);
        }
        let bools: Option<Vec<bool>> = cells
            .iter()
            .map(|c| match c.as_str() {
                "true" => Some(true),
                "false" => Some(false),
                _ => None,
            })
            .collect();
        match bools {
            Some(v) => Column::Bool(v),
            None => Column::Str(cells),
        }
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        match self {
            Column::Int(v) => v.len(),
            Column::UInt(v) => v.len(),
            Column::Float(v) => v.len(),
            Column::Bool(v) => v.len(),
            Column::Str(v) => v.len(),
        }
    }

    /// True for a column without rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A table: column names in file order with their columns, all of one length.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    /// (header name, column) in the file's order.
    pub columns: Vec<(String, Column)>,
}

impl Table {
    /// Reads a CSV file with a header line.
    ///
    /// Errors: `ReadError::Io` when the file cannot be read, `ReadError::Format` for a
    /// malformed CSV (ragged rows, duplicate or empty header names), naming the file and line.
    pub fn read_csv(path: &Path) -> Result<Self, ReadError> {
        let bytes = std::fs::read(path).map_err(|e| ReadError::io(path, e))?;
        Self::parse_csv(path, &bytes)
    }

    /// Parses CSV bytes; `path` only names the source in errors.
    pub fn parse_csv(path: &Path, bytes: &[u8]) -> Result<Self, ReadError> {
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(bytes);
        let header: Vec<String> = reader
            .headers()
            .map_err(|e| ReadError::format(path, format!("malformed CSV header: {e}")))?
            .iter()
            .map(str::to_string)
            .collect();
        for (k, name) in header.iter().enumerate() {
            if name.is_empty() {
                return Err(ReadError::format(
                    path,
                    format!("column {} has an empty header name", k + 1),
                ));
            }
            if header[..k].contains(name) {
                return Err(ReadError::format(
                    path,
                    format!("column name '{name}' appears twice in the header"),
                ));
            }
        }
        let mut cells: Vec<Vec<String>> = vec![Vec::new(); header.len()];
        for (i, rec) in reader.records().enumerate() {
            // Line numbers count the header as line 1.
            let rec = rec.map_err(|e| ReadError::format(path, format!("line {}: {e}", i + 2)))?;
            for (col, cell) in cells.iter_mut().zip(rec.iter()) {
                col.push(cell.to_string());
            }
        }
        let columns = header
            .into_iter()
            .zip(cells)
            .map(|(name, c)| (name, Column::infer(c)))
            .collect();
        Ok(Self { columns })
    }

    /// Number of rows (0 for a table without columns).
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, |(_, c)| c.len())
    }

    /// The column called `name`.
    pub fn column(&self, name: &str) -> Option<&Column> {
        self.columns.iter().find(|(n, _)| n == name).map(|(_, c)| c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Table, ReadError> {
        Table::parse_csv(Path::new("t.csv"), text.as_bytes())
    }

    #[test]
    fn columns_take_the_narrowest_type() {
        // u64::MAX = 18446744073709551615 does not fit in i64, so the seed column is UInt.
        let t = parse(
            "i,seed,x_cm,ok,name\n1,18446744073709551615,1e-5,true,ice\n2,3,,false,silicate\n",
        )
        .unwrap();
        assert_eq!(t.rows(), 2);
        assert_eq!(t.column("i"), Some(&Column::Int(vec![1, 2])));
        assert_eq!(t.column("seed"), Some(&Column::UInt(vec![u64::MAX, 3])));
        match t.column("x_cm") {
            // "1e-5" parses to the f64 nearest 10^-5; the empty cell is NaN.
            Some(Column::Float(v)) => assert!(v[0] == 1e-5 && v[1].is_nan()),
            other => panic!("x_cm: {other:?}"),
        }
        assert_eq!(t.column("ok"), Some(&Column::Bool(vec![true, false])));
        assert_eq!(
            t.column("name"),
            Some(&Column::Str(vec!["ice".into(), "silicate".into()]))
        );
    }

    #[test]
    fn floats_round_trip_rust_display() {
        // Rust's `{}` of an f64 is the shortest string that parses back to the same bits.
        let x = 0.1 + 0.2;
        let t = parse(&format!("v\n{x}\n{}\n", f64::MIN_POSITIVE)).unwrap();
        assert_eq!(
            t.column("v"),
            Some(&Column::Float(vec![x, f64::MIN_POSITIVE]))
        );
    }

    #[test]
    fn ragged_rows_and_bad_headers_are_format_errors() {
        let e = parse("a,b\n1,2\n3\n").unwrap_err().to_string();
        assert!(e.contains("t.csv") && e.contains("line 3"), "{e}");
        let e = parse("a,a\n1,2\n").unwrap_err().to_string();
        assert!(e.contains("'a' appears twice"), "{e}");
        let e = parse("a,\n1,2\n").unwrap_err().to_string();
        assert!(e.contains("column 2"), "{e}");
    }

    #[test]
    fn a_header_without_rows_is_an_empty_table() {
        let t = parse("i,j,x_cm\n").unwrap();
        assert_eq!(t.rows(), 0);
        assert_eq!(t.columns.len(), 3);
    }

    #[test]
    fn a_missing_file_is_an_io_error_naming_it() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("p.csv");
        let e = Table::read_csv(&missing).unwrap_err();
        assert!(matches!(e, ReadError::Io { .. }));
        assert!(e.to_string().contains(missing.to_str().unwrap()));
    }
}

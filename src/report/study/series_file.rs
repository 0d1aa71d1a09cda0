//! Reading a run's `series.csv` (written by `src/sim/run/series.rs`) for the figures.

use std::collections::BTreeMap;
use std::path::Path;

use super::error::StudyError;

/// The columns of one series file.
#[derive(Debug, Clone, Default)]
pub struct Series {
    /// `t_s` (s).
    pub t: Vec<f64>,
    /// Every other column by name; an empty cell is `None`.
    pub columns: BTreeMap<String, Vec<Option<f64>>>,
}

impl Series {
    /// Read `path`.
    ///
    /// # Errors
    /// [`StudyError::Read`], or `Format` naming the line and column of a cell that is not a
    /// number (or a row of the wrong length).
    pub fn read(path: &Path) -> Result<Series, StudyError> {
        let text = std::fs::read_to_string(path).map_err(|source| StudyError::Read { path: path.to_owned(), hint: String::new(), source })?;
        let bad = |m: String| StudyError::Format { path: path.to_owned(), message: m };
        let mut lines = text.lines();
        let head: Vec<&str> = lines.next().ok_or_else(|| bad("empty: expected a header line".into()))?.split(',').collect();
        if head.first() != Some(&"t_s") {
            return Err(bad(format!("line 1: the first column is {:?}; expected `t_s`", head.first().unwrap_or(&""))));
        }
        let mut cols: Vec<Vec<Option<f64>>> = vec![Vec::new(); head.len()];
        for (n, line) in lines.enumerate() {
            let cells: Vec<&str> = line.split(',').collect();
            if cells.len() != head.len() {
                return Err(bad(format!("line {}: {} cells; the header has {}", n + 2, cells.len(), head.len())));
            }
            for (k, c) in cells.iter().enumerate() {
                let v = if c.is_empty() {
                    None
                } else {
                    Some(c.parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(|| bad(format!("line {}, column `{}`: {c:?} is not a number", n + 2, head[k])))?)
                };
                cols[k].push(v);
            }
        }
        let t = cols.remove(0).into_iter().map(|x| x.unwrap_or(f64::NAN)).collect::<Vec<_>>();
        if t.iter().any(|x| x.is_nan()) {
            return Err(bad("a row has no `t_s`".into()));
        }
        let columns = head[1..].iter().map(|h| (*h).to_owned()).zip(cols).collect();
        Ok(Series { t, columns })
    }

    /// `(t, value)` of column `name` where the value is present.
    pub fn points(&self, name: &str) -> Vec<(f64, f64)> {
        self.columns.get(name).map_or_else(Vec::new, |c| self.t.iter().zip(c).filter_map(|(t, v)| v.map(|v| (*t, v))).collect())
    }
}

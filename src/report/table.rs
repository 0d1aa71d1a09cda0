//! The one way coload draws a plain-text table for a terminal: columns of fixed width (in
//! characters), each left- or right-aligned, separated by a gap (one space unless a column
//! says otherwise). A value wider than its column pushes the rest of the row right; it is
//! never cut. A value that was not measured is `-` ([`fixed`], [`or_dash`]).
//!
//! Used by every table coload prints: the distribution ([`super::distribution_table`]), the
//! run summary ([`super::summary::render_table`]), `coload validate` and `coload inspect`.

use std::fmt::{Display, Write as _};

/// How a cell sits in its column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Align {
    Left,
    Right,
}

/// One column: width (characters), alignment, and the text before it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Column {
    width: usize,
    align: Align,
    gap: &'static str,
}

impl Column {
    /// Left-aligned, `width` characters (0: as wide as its cell), after one space.
    pub const fn left(width: usize) -> Column {
        Column { width, align: Align::Left, gap: " " }
    }

    /// Right-aligned, `width` characters, after one space.
    pub const fn right(width: usize) -> Column {
        Column { width, align: Align::Right, gap: " " }
    }

    /// The same column after `gap` instead of one space (the first column has no gap).
    #[cfg_attr(not(feature = "sim"), allow(dead_code))] // used by validate's tables
    pub const fn after(self, gap: &'static str) -> Column {
        Column { gap, ..self }
    }
}

/// A table's columns; rows are written as they come, so a table can sit among other lines.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Table {
    columns: Vec<Column>,
}

impl Table {
    /// A table of `columns`.
    pub fn new(columns: impl Into<Vec<Column>>) -> Table {
        Table { columns: columns.into() }
    }

    /// One row without its newline: `cells` fill the first columns in order (a row with fewer
    /// cells than columns ends early, e.g. a total under the first few columns).
    ///
    /// # Panics
    /// With more cells than columns.
    pub fn line(&self, cells: &[&dyn Display]) -> String {
        assert!(cells.len() <= self.columns.len(), "table row of {} cells for {} columns", cells.len(), self.columns.len());
        let mut out = String::new();
        for (i, (col, cell)) in self.columns.iter().zip(cells).enumerate() {
            if i > 0 {
                out.push_str(col.gap);
            }
            let text = cell.to_string();
            let w = col.width;
            let _ = match col.align {
                Align::Left => write!(out, "{text:<w$}"),
                Align::Right => write!(out, "{text:>w$}"),
            };
        }
        out
    }

    /// [`Table::line`] and a newline, appended to `out`.
    pub fn row(&self, out: &mut String, cells: &[&dyn Display]) {
        out.push_str(&self.line(cells));
        out.push('\n');
    }

    /// The table's full width: every column and gap.
    pub fn width(&self) -> usize {
        self.columns.iter().enumerate().map(|(i, c)| c.width + if i > 0 { c.gap.len() } else { 0 }).sum()
    }

    /// A rule of `-` across the table's full width, and a newline.
    pub fn rule(&self) -> String {
        let mut r = "-".repeat(self.width());
        r.push('\n');
        r
    }
}

/// `v` with `prec` decimals, `-` when not measured; from 1e9 in magnitude in scientific
/// notation with `prec` decimals (`8.6684e13`), which keeps a blown-up figure (an unstable
/// run's powers) in its column.
pub fn fixed(v: Option<f64>, prec: usize) -> String {
    or_dash(v, |x| if x.abs() >= 1e9 && x.is_finite() { format!("{x:.prec$e}") } else { format!("{x:.prec$}") })
}

/// `v` with at least `digits` significant digits and at least `min_decimals` decimals, in
/// fixed notation (`0.046` at 2 digits, `12.3` at 2 digits and 1 decimal); scientific
/// (`4.6e-12`) below 1e-9 and non-finite values as Rust prints them. A small figure never
/// reads as zero (`x0.0` for a real-time factor of 0.046).
pub fn significant(v: f64, digits: usize, min_decimals: usize) -> String {
    let a = v.abs();
    if !v.is_finite() || v == 0.0 {
        return format!("{v:.min_decimals$}");
    }
    if a < 1e-9 {
        let p = digits.saturating_sub(1);
        return format!("{v:.p$e}");
    }
    // Decimals for `digits` significant digits: the first digit is at 10^floor(log10 a).
    let lead = a.log10().floor() as i64;
    let need = (digits as i64 - 1 - lead).max(0) as usize;
    let d = need.max(min_decimals);
    format!("{v:.d$}")
}

/// `v` through `show`, `-` when not measured.
pub fn or_dash<T>(v: Option<T>, show: impl FnOnce(T) -> String) -> String {
    v.map_or_else(|| "-".to_owned(), show)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_switches_to_scientific_for_huge_figures_only() {
        assert_eq!(fixed(Some(2767.50817), 4), "2767.5082");
        assert_eq!(fixed(Some(999_999_999.0), 1), "999999999.0");
        assert_eq!(fixed(Some(86_683_708_737_751.36), 4), "8.6684e13");
        assert_eq!(fixed(Some(-1e9), 2), "-1.00e9");
        assert_eq!(fixed(None, 4), "-");
        assert_eq!(fixed(Some(f64::INFINITY), 1), "inf");
    }

    #[test]
    fn columns_pad_align_and_never_cut() {
        let t = Table::new([Column::left(5), Column::right(6), Column::left(4).after("  "), Column::left(0)]);
        assert_eq!(t.line(&[&"arm", &1.5, &"ok", &"end"]), "arm      1.5  ok   end");
        // Wider than its column: the rest moves right.
        assert_eq!(t.line(&[&"a_long_name", &"x"]), "a_long_name      x");
        assert_eq!(t.line(&[&"total"]), "total");
        assert_eq!(t.width(), 5 + 1 + 6 + 2 + 4 + 1);
        assert_eq!(t.rule(), format!("{}\n", "-".repeat(19)));
        let mut out = String::new();
        t.row(&mut out, &[&"", &fixed(None, 3), &fixed(Some(2.0), 2)]);
        assert_eq!(out, "           -  2.00\n");
        assert_eq!(or_dash(Some(3u64), |n| format!("{n} ns")), "3 ns");
    }

    #[test]
    fn small_figures_keep_their_significant_digits() {
        // Real-time factors of the 5, 16, 32 and 64-arm rings of issue 12.
        assert_eq!(significant(12.3, 2, 1), "12.3");
        assert_eq!(significant(1.36, 2, 1), "1.4");
        assert_eq!(significant(0.30, 2, 1), "0.30");
        assert_eq!(significant(0.046, 2, 1), "0.046");
        assert_eq!(significant(0.000_123_4, 2, 1), "0.00012");
        assert_eq!(significant(250.0, 2, 1), "250.0");
        assert_eq!(significant(4.6e-12, 2, 1), "4.6e-12");
        assert_eq!(significant(0.0, 2, 1), "0.0");
        assert_eq!(significant(-0.046, 2, 1), "-0.046");
        // 0.0996 rounds up to the next decade: still two digits, one decimal more than needed.
        assert_eq!(significant(0.0996, 2, 1), "0.100");
    }

    #[test]
    #[should_panic(expected = "table row of 2 cells for 1 columns")]
    fn more_cells_than_columns_is_a_bug() {
        Table::new([Column::left(3)]).line(&[&"a", &"b"]);
    }
}

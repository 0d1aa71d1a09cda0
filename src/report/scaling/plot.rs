//! The figure of `coload scaling`: solve time (us) against the number of arms N, both axes
//! logarithmic, one line per method through its medians and a lighter, thinner one through
//! the 99th percentiles. On log-log axes a polynomial cost `N^k` is a straight line of slope k;
//! `paper`'s `2^N` subsets bend its line upwards.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::ScalingRow;
use crate::distributor::Method;
use crate::report::study::figure::{Draw, LABEL, LEGEND_H, Mark, TICK, TITLE, colour, err, legend, tick};

/// The figure's size (px).
pub(super) const SIZE: (u32, u32) = (1000, 700);

/// One method's measured points.
#[derive(Debug, Clone)]
pub struct Line {
    pub method: String,
    /// `(N, median us, p99 us)`, in increasing N.
    pub points: Vec<(f64, f64, f64)>,
    /// The smallest N asked for at which the method was not run (skipped).
    pub skipped_from: Option<usize>,
}

/// The figure.
#[derive(Debug, Clone)]
pub struct ScalingPlot {
    pub lines: Vec<Line>,
    /// Every N asked for, increasing.
    pub arms: Vec<usize>,
    /// Problems per method and N.
    pub samples: usize,
}

impl ScalingPlot {
    /// The measured rows of `methods` (in that order), times in microseconds.
    pub fn new(rows: &[ScalingRow], methods: &[Method], samples: usize) -> Self {
        let mut arms: Vec<usize> = rows.iter().map(|r| r.arms).collect();
        arms.sort_unstable();
        arms.dedup();
        let lines = methods
            .iter()
            .map(|m| {
                let mut mine: Vec<&ScalingRow> = rows.iter().filter(|r| r.method == m.as_str()).collect();
                mine.sort_by_key(|r| r.arms);
                let points = mine
                    .iter()
                    .filter_map(|r| Some((r.arms as f64, r.median_ns? as f64 / 1e3, r.p99_ns? as f64 / 1e3)))
                    .filter(|&(_, med, p99)| med > 0.0 && p99 > 0.0)
                    .collect();
                let skipped_from = mine.iter().find(|r| r.skipped.is_some()).map(|r| r.arms);
                Line { method: m.as_str().to_owned(), points, skipped_from }
            })
            .collect();
        ScalingPlot { lines, arms, samples }
    }
}

/// A log axis' label: `0.5`, `20`, `5000`, and past 10^4 `2e4`, `1e6` (the ticks are 1, 2
/// and 5 times powers of ten).
fn log_label(v: &f64) -> String {
    if *v >= 1e4 {
        let e = v.log10().floor();
        let k = (*v / 10f64.powf(e)).round();
        return format!("{k}e{e}");
    }
    tick(v)
}

/// The ticks of a log axis over `[lo, hi]`: 1, 2 and 5 times the powers of ten.
fn one_two_five(lo: f64, hi: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let mut decade = 10f64.powf(lo.log10().floor());
    while decade <= hi {
        for k in [1.0, 2.0, 5.0] {
            let v = k * decade;
            if v >= lo && v <= hi {
                out.push(v);
            }
        }
        decade *= 10.0;
    }
    out
}

impl Draw for ScalingPlot {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let all = || self.lines.iter().flat_map(|l| l.points.iter().flat_map(|&(_, a, b)| [a, b]));
        let lo = all().fold(f64::INFINITY, f64::min);
        let hi = all().fold(0.0, f64::max);
        let (y0, y1) = if lo.is_finite() && hi > 0.0 { (lo / 1.6, hi * 1.6) } else { (0.1, 10.0) };
        let n_lo = self.arms.first().copied().unwrap_or(1).max(1) as f64;
        let n_hi = self.arms.last().copied().unwrap_or(2).max(2) as f64;
        let (x0, x1) = (n_lo / 1.15, n_hi * 1.15);
        let body = root.titled("Solver time against the number of arms (log-log)", ("sans-serif", TITLE)).map_err(err)?;
        let (strip, body) = body.split_vertically(LEGEND_H);
        let entries: Vec<(String, Mark)> = self.lines.iter().enumerate().map(|(i, l)| (l.method.clone(), Mark::Line(colour(i), None))).collect();
        legend(&strip, 90, &entries)?;
        let (note, body) = body.split_vertically(LEGEND_H - 8);
        let text = format!(
            "circles and thick lines: median of {} seeded problems; light triangles and thin lines: their 99th percentile",
            self.samples
        );
        note.draw(&Text::new(text, (90, (LEGEND_H as i32 - 8) / 2), ("sans-serif", TICK).into_font().color(&BLACK).pos(Pos::new(HPos::Left, VPos::Center))))
            .map_err(err)?;
        let x_keys: Vec<f64> = self.arms.iter().map(|&n| n as f64).collect();
        let y_keys = one_two_five(y0, y1);
        let mut chart = ChartBuilder::on(&body)
            .margin(14)
            .margin_right(30)
            .x_label_area_size(55)
            .y_label_area_size(85)
            .build_cartesian_2d((x0..x1).log_scale().with_key_points(x_keys), (y0..y1).log_scale().with_key_points(y_keys))
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("number of arms N (log scale)")
            .y_desc("solve time per problem (us, log scale)")
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&log_label)
            .label_style(("sans-serif", TICK))
            .axis_desc_style(("sans-serif", LABEL))
            .bold_line_style(RGBColor(225, 225, 225))
            .light_line_style(TRANSPARENT)
            .draw()
            .map_err(err)?;
        for (i, l) in self.lines.iter().enumerate() {
            let c = colour(i);
            let light = c.mix(0.45);
            chart.draw_series(LineSeries::new(l.points.iter().map(|p| (p.0, p.2)), light.stroke_width(1))).map_err(err)?;
            chart.draw_series(l.points.iter().map(|p| TriangleMarker::new((p.0, p.2), 6, light.filled()))).map_err(err)?;
            chart.draw_series(LineSeries::new(l.points.iter().map(|p| (p.0, p.1)), c.stroke_width(3))).map_err(err)?;
            chart.draw_series(l.points.iter().map(|p| Circle::new((p.0, p.1), 5, c.filled()))).map_err(err)?;
            // Where a method stops short of the largest N, say why beside its last point.
            if let (Some(from), Some(last)) = (l.skipped_from, l.points.last()) {
                let why = if l.method == "paper" { "2^N subsets" } else { "dense in N" };
                let label = format!("{}: {why}, not run at N >= {from}", l.method);
                let style = ("sans-serif", TICK).into_font().color(&c).pos(Pos::new(HPos::Left, VPos::Center));
                chart
                    .draw_series(std::iter::once(EmptyElement::at((last.0, last.1)) + Text::new(label, (10, -14), style)))
                    .map_err(err)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_one_two_five_inside_the_range() {
        assert_eq!(one_two_five(0.3, 60.0), vec![0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0]);
        assert_eq!(one_two_five(1.0, 1.0), vec![1.0]);
        let labels: Vec<String> = [0.5, 20.0, 5000.0, 1e4, 2e5, 5e6].iter().map(log_label).collect();
        assert_eq!(labels, ["0.5", "20", "5000", "1e4", "2e5", "5e6"]);
    }
}

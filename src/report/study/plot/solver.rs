//! Solver time by method: every run's median and 99th percentile of the distributor's wall
//! time per step (us, log scale), the methods side by side.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::super::figure::{Draw, LABEL, LEGEND_H, Mark, TICK, TITLE, colour, err, legend, tick};

/// A log axis' label at 1, 2 and 5 times a power of ten, none elsewhere (the other ticks
/// stay as unlabelled marks).
fn one_two_five(v: &f64) -> String {
    let m = *v / 10f64.powf(v.log10().floor());
    if [1.0, 2.0, 5.0].iter().any(|k| (m - k).abs() < 1e-6) { tick(v) } else { String::new() }
}

/// The figure.
#[derive(Debug, Clone)]
pub struct SolverPlot {
    /// Per method: every run's `(median us, p99 us)`.
    pub methods: Vec<(String, Vec<(f64, f64)>)>,
}

impl Draw for SolverPlot {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let all = || self.methods.iter().flat_map(|(_, r)| r.iter().flat_map(|&(a, b)| [a, b])).filter(|x| *x > 0.0);
        let lo = all().fold(f64::INFINITY, f64::min);
        let hi = all().fold(0.0, f64::max);
        let (lo, hi) = if lo.is_finite() && hi > 0.0 { (lo / 1.5, hi * 1.5) } else { (0.1, 10.0) };
        // A segmented integer range holds both ends: `0..n - 1` is the n methods.
        let n = self.methods.len().max(1) as i32;
        let names: Vec<String> = self.methods.iter().map(|(m, _)| m.clone()).collect();
        let (cm, cp) = (colour(0), colour(5));
        let body = root.titled("Solver time per step", ("sans-serif", TITLE)).map_err(err)?;
        let (strip, body) = body.split_vertically(LEGEND_H);
        legend(&strip, 100, &[("median of a run".into(), Mark::Circle(cm)), ("99th percentile of a run".into(), Mark::Triangle(cp))])?;
        let mut chart = ChartBuilder::on(&body)
            .margin(12)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d((0..n - 1).into_segmented(), (lo..hi).log_scale())
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("method")
            .y_desc("distributor wall time per step (us)")
            .x_label_formatter(&|v| match v {
                SegmentValue::CenterOf(i) | SegmentValue::Exact(i) => names.get(*i as usize).cloned().unwrap_or_default(),
                SegmentValue::Last => String::new(),
            })
            .y_label_formatter(&one_two_five)
            .y_labels(30)
            .label_style(("sans-serif", TICK))
            .axis_desc_style(("sans-serif", LABEL))
            .light_line_style(TRANSPARENT)
            .disable_x_mesh()
            .draw()
            .map_err(err)?;
        let medians: Vec<(SegmentValue<i32>, f64)> =
            self.methods.iter().enumerate().flat_map(|(i, (_, r))| r.iter().map(move |&(m, _)| (SegmentValue::CenterOf(i as i32), m))).filter(|p| p.1 > 0.0).collect();
        let p99s: Vec<(SegmentValue<i32>, f64)> =
            self.methods.iter().enumerate().flat_map(|(i, (_, r))| r.iter().map(move |&(_, p)| (SegmentValue::CenterOf(i as i32), p))).filter(|p| p.1 > 0.0).collect();
        chart.draw_series(medians.into_iter().map(|p| Circle::new(p, 6, cm.filled()))).map_err(err)?;
        chart.draw_series(p99s.into_iter().map(|p| TriangleMarker::new(p, 7, cp.filled()))).map_err(err)?;
        Ok(())
    }
}

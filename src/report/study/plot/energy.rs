//! The price of the constraint: each constrained point's energy above its unconstrained
//! baseline (%) against how tight its caps are (the tightest capped arm's cap over that arm's
//! unconstrained peak power; below 1 the cap binds), one line per method.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::super::figure::{Draw, LABEL, LEGEND_H, Mark, TICK, TITLE, colour, err, legend, padded, tick};

/// The figure.
#[derive(Debug, Clone)]
pub struct EnergyPlot {
    /// Per method: `(tightness, energy cost %)`, sorted by tightness.
    pub methods: Vec<(String, Vec<(f64, f64)>)>,
}

impl Draw for EnergyPlot {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let pts = || self.methods.iter().flat_map(|(_, p)| p.iter());
        let (x0, x1) = padded(pts().map(|p| p.0).fold(f64::INFINITY, f64::min), pts().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max));
        let (y0, y1) = padded(pts().map(|p| p.1).fold(0.0, f64::min), pts().map(|p| p.1).fold(0.0, f64::max));
        let body = root.titled("Energy cost of the caps", ("sans-serif", TITLE)).map_err(err)?;
        let (strip, body) = body.split_vertically(LEGEND_H);
        let entries: Vec<(String, Mark)> = self.methods.iter().enumerate().map(|(i, (m, _))| (m.clone(), Mark::Circle(colour(i)))).collect();
        legend(&strip, 100, &entries)?;
        let mut chart = ChartBuilder::on(&body)
            .margin(12)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("cap / unconstrained peak power, tightest capped arm (ratio)")
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .light_line_style(TRANSPARENT)
            .y_desc("energy over the unconstrained run (%)")
            .label_style(("sans-serif", TICK))
            .axis_desc_style(("sans-serif", LABEL))
            .draw()
            .map_err(err)?;
        for (i, (_, p)) in self.methods.iter().enumerate() {
            let c = colour(i);
            chart.draw_series(LineSeries::new(p.iter().copied(), c.stroke_width(2))).map_err(err)?;
            chart.draw_series(p.iter().map(|&xy| Circle::new(xy, 5, c.filled()))).map_err(err)?;
        }
        Ok(())
    }
}

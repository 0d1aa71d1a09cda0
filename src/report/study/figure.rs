//! One figure drawn twice from the same code: `figures/<name>.png` (plotters' bitmap backend,
//! text from the bundled font: [`super::glyph`]) and `figures/<name>.svg` (plotters' SVG
//! backend), and the SVG text kept for the HTML page, which inlines it.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::error::StudyError;
use super::glyph::GlyphBackend;

/// Something that draws itself on any plotters backend.
pub trait Draw {
    /// Draw on `root` (already filled white).
    ///
    /// # Errors
    /// plotters' error, as text.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// A figure written to disk.
#[derive(Debug, Clone)]
pub struct Figure {
    /// File stem in `figures/`.
    pub name: String,
    /// What it shows, for the page (one sentence).
    pub caption: String,
    pub png: PathBuf,
    pub svg: PathBuf,
    /// The SVG document, for inlining.
    pub svg_text: String,
}

/// Text of a plotters error.
pub fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

fn draw_on<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, plot: &impl Draw) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    plot.draw(&root)?;
    root.present().map_err(err)
}

/// Draw `plot` at `size` px into `dir/<name>.png` and `.svg`.
///
/// # Errors
/// [`StudyError::Figure`] naming the file; `Write` when the SVG cannot be written.
pub fn render(dir: &Path, name: &str, caption: &str, size: (u32, u32), plot: &impl Draw) -> Result<Figure, StudyError> {
    let png = dir.join(format!("{name}.png"));
    let svg = dir.join(format!("{name}.svg"));
    let fail = |path: &Path, message: String| StudyError::Figure { path: path.to_owned(), message };
    let mut svg_text = String::new();
    draw_on(SVGBackend::with_string(&mut svg_text, size).into_drawing_area(), plot).map_err(|m| fail(&svg, m))?;
    super::write_atomic(&svg, svg_text.as_bytes())?;
    // Drawn beside the file and renamed into place, like every file of the report.
    // (ending in .png: plotters picks the image format by the extension).
    let mut tmp = super::temp_beside(&png).into_os_string();
    tmp.push(".png");
    let tmp = PathBuf::from(tmp);
    let drawn = draw_on(GlyphBackend(BitMapBackend::new(&tmp, size)).into_drawing_area(), plot).map_err(|m| fail(&png, m));
    if let Err(e) = drawn.and_then(|()| std::fs::rename(&tmp, &png).map_err(|source| StudyError::Write { path: png.clone(), source })) {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    Ok(Figure { name: name.to_owned(), caption: caption.to_owned(), png, svg, svg_text })
}

/// The colours of the figures' series (a colour-blind safe palette, Okabe and Ito).
pub const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(230, 159, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(213, 94, 0),
    RGBColor(0, 0, 0),
];

/// Colour number `i` of [`PALETTE`].
pub fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// `[lo, hi]` widened by 5 % each side (and to a unit range when flat).
pub fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    if span <= f64::EPSILON * hi.abs().max(1.0) {
        let d = (hi.abs() * 0.05).max(1e-9);
        return (lo - d, hi + d);
    }
    (lo - 0.05 * span, hi + 0.05 * span)
}

/// The font size of axis labels and legends (px).
pub const LABEL: u32 = 18;
/// The font size of tick labels (px).
pub const TICK: u32 = 15;
/// The font size of titles (px).
pub const TITLE: u32 = 20;

/// A tick label: at most 6 significant digits, without trailing zeros (`250`, `0.05`,
/// `1.5e-7`).
pub fn tick(v: &f64) -> String {
    super::table::trimmed(*v, 6)
}

#[cfg(test)]
mod tests {
    use super::tick;

    #[test]
    fn tick_labels_have_no_trailing_zeros() {
        assert_eq!(tick(&250.0), "250");
        assert_eq!(tick(&0.05), "0.05");
        assert_eq!(tick(&1.5e-8), "1.5e-8");
        assert_eq!(tick(&-2e-9), "-2e-9");
        assert_eq!(tick(&150.0000001), "150");
    }
}

/// What a legend entry shows.
#[derive(Debug, Clone, Copy)]
pub enum Mark {
    /// A line; dashed with `(dash, gap)` px when given.
    Line(RGBColor, Option<(i32, i32)>),
    /// A filled circle.
    Circle(RGBColor),
    /// A filled triangle.
    Triangle(RGBColor),
    /// Series style `i` of [`series_style`]: its line and its marker.
    Series(usize),
    /// No mark: the entry is a note.
    None,
}

/// How series `i` of a figure whose series may lie on top of one another is drawn: colour,
/// line width and dash, marker shape and size. The first series drawn is the widest and its
/// marker the largest and open, later ones narrower, dashed and smaller, so that where the
/// series coincide every one stays visible (series 0 at the rim, the last at the centre).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeriesStyle {
    pub colour: RGBColor,
    /// Line width (px).
    pub width: u32,
    /// `(dash, gap)` (px); `None` for a solid line.
    pub dash: Option<(u32, u32)>,
    pub marker: Marker,
}

/// Marker shapes of [`SeriesStyle`], sizes in px.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Marker {
    /// An open circle of radius `r`.
    Ring(u32),
    /// An open square of half-side `h`.
    Square(u32),
    /// A filled triangle of size `s`.
    Triangle(u32),
    /// A filled circle of radius `r`.
    Dot(u32),
}

/// Series style `i` (four distinct ones, then again with the next colours).
pub fn series_style(i: usize) -> SeriesStyle {
    let colour = colour(i);
    match i % 4 {
        0 => SeriesStyle { colour, width: 6, dash: None, marker: Marker::Ring(11) },
        1 => SeriesStyle { colour, width: 3, dash: Some((14, 6)), marker: Marker::Square(7) },
        2 => SeriesStyle { colour, width: 2, dash: Some((4, 4)), marker: Marker::Triangle(5) },
        _ => SeriesStyle { colour, width: 1, dash: Some((2, 6)), marker: Marker::Dot(2) },
    }
}

/// Draw `marker` at `(x, y)` px of `area` in `c`.
pub fn draw_marker<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, (x, y): (i32, i32), marker: Marker, c: RGBColor) -> Result<(), String> {
    let p = |v: u32| v as i32;
    match marker {
        Marker::Ring(r) => area.draw(&Circle::new((x, y), r, c.stroke_width(2))),
        Marker::Square(h) => area.draw(&Rectangle::new([(x - p(h), y - p(h)), (x + p(h), y + p(h))], c.stroke_width(2))),
        Marker::Triangle(s) => area.draw(&TriangleMarker::new((x, y), s, c.filled())),
        Marker::Dot(r) => area.draw(&Circle::new((x, y), r, c.filled())),
    }
    .map_err(err)
}

/// A polyline through `pts` (px) dashed as `dash` (solid when `None`).
pub fn draw_line<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, pts: &[(i32, i32)], width: u32, dash: Option<(u32, u32)>, c: RGBColor) -> Result<(), String> {
    let style = c.stroke_width(width);
    let Some((on, off)) = dash else {
        return area.draw(&PathElement::new(pts.to_vec(), style)).map_err(err);
    };
    // The dash pattern runs on along the whole polyline (not restarted at each vertex).
    let (on, off) = (f64::from(on), f64::from(off));
    let mut phase = 0.0; // distance into the current on+off period
    for w in pts.windows(2) {
        let ((x0, y0), (x1, y1)) = ((f64::from(w[0].0), f64::from(w[0].1)), (f64::from(w[1].0), f64::from(w[1].1)));
        let len = (x1 - x0).hypot(y1 - y0);
        let mut d = 0.0;
        while d < len {
            let left = if phase < on { on - phase } else { on + off - phase };
            let step = left.min(len - d);
            if phase < on {
                let at = |s: f64| ((x0 + (x1 - x0) * s / len).round() as i32, (y0 + (y1 - y0) * s / len).round() as i32);
                area.draw(&PathElement::new(vec![at(d), at(d + step)], style)).map_err(err)?;
            }
            d += step;
            phase = (phase + step) % (on + off);
        }
    }
    Ok(())
}

/// Height of a legend strip (px).
pub const LEGEND_H: u32 = 34;

/// A one-line legend drawn in `strip` (a band above the plot, so that it never covers data),
/// from `x0` px.
///
/// # Errors
/// plotters' error, as text.
pub fn legend<DB: DrawingBackend>(strip: &DrawingArea<DB, Shift>, x0: i32, entries: &[(String, Mark)]) -> Result<(), String> {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    let y = (LEGEND_H / 2) as i32;
    let mut x = x0;
    for (label, mark) in entries {
        match *mark {
            Mark::Line(c, None) => strip.draw(&PathElement::new(vec![(x, y), (x + 36, y)], c.stroke_width(3))).map_err(err)?,
            Mark::Line(c, Some((dash, gap))) => {
                let mut a = x;
                while a < x + 36 {
                    strip.draw(&PathElement::new(vec![(a, y), ((a + dash).min(x + 36), y)], c.stroke_width(3))).map_err(err)?;
                    a += dash + gap;
                }
            }
            Mark::Circle(c) => strip.draw(&Circle::new((x + 18, y), 6, c.filled())).map_err(err)?,
            Mark::Triangle(c) => strip.draw(&TriangleMarker::new((x + 18, y), 7, c.filled())).map_err(err)?,
            Mark::Series(i) => {
                let st = series_style(i);
                draw_line(strip, &[(x, y), (x + 36, y)], st.width.min(4), st.dash.map(|(a, b)| (a.min(10), b.min(5))), st.colour)?;
                draw_marker(strip, (x + 18, y), st.marker, st.colour)?;
            }
            Mark::None => x -= 44,
        }
        let font = TextStyle::from(("sans-serif", LABEL).into_font());
        strip.draw(&Text::new(label.clone(), (x + 44, y), font.clone().color(&BLACK).pos(Pos::new(HPos::Left, VPos::Center)))).map_err(err)?;
        let (w, _) = strip.estimate_text_size(label, &font).map_err(err)?;
        x += 44 + w as i32 + 40;
    }
    Ok(())
}

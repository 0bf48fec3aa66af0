//! SVG line plots (learning curves, demonstration vs. reproduction, trajectories).
//!
//! A [`Figure`] is a grid of [`Panel`]s, each a set of named [`Series`] drawn as lines or
//! points with a legend. It renders with `plotters`' SVG backend (text as SVG `<text>`, no
//! fonts needed), so the files open in any browser or image viewer.

use std::path::Path;

use plotters::prelude::*;

/// Matplotlib's "tab10" colours: distinct, readable, colour-blind friendly enough.
const TAB10: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    Line,
    /// A thin grey line (e.g. raw data under its filtered version).
    Faint,
    Points,
}

/// One named curve of a panel.
#[derive(Debug, Clone)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    pub style: Style,
}

impl Series {
    pub fn line(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            points,
            style: Style::Line,
        }
    }
    pub fn faint(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            style: Style::Faint,
            ..Series::line(name, points)
        }
    }
    pub fn points(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            style: Style::Points,
            ..Series::line(name, points)
        }
    }
}

/// One chart of a figure.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// Same scale on both axes (for spatial projections such as a top view).
    pub equal_axes: bool,
}

impl Panel {
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            ..Panel::default()
        }
    }
    pub fn with(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }
    pub fn equal_axes(mut self) -> Self {
        self.equal_axes = true;
        self
    }

    /// Whether any of its points is finite (a panel without one cannot be drawn).
    pub fn has_data(&self) -> bool {
        self.ranges().is_some()
    }

    /// Axis ranges over the finite points, padded by 5 %; `None` when nothing is finite.
    fn ranges(&self) -> Option<((f64, f64), (f64, f64))> {
        let pts = self
            .series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|(x, y)| x.is_finite() && y.is_finite());
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        let mut any = false;
        for &(x, y) in pts {
            any = true;
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        if !any {
            return None;
        }
        let pad = |a: f64, b: f64| {
            let span = (b - a).max(1e-9);
            (a - 0.05 * span, b + 0.05 * span)
        };
        if self.equal_axes {
            let half = 0.5 * (x1 - x0).max(y1 - y0);
            let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
            return Some((pad(cx - half, cx + half), pad(cy - half, cy + half)));
        }
        Some((pad(x0, x1), pad(y0, y1)))
    }
}

/// A titled grid of panels.
#[derive(Debug, Clone)]
pub struct Figure {
    pub title: String,
    pub panels: Vec<Panel>,
    pub columns: usize,
    /// Size of one panel in pixels.
    pub panel_size: (u32, u32),
}

/// Why a figure could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("plot {0:?} has no panels")]
    Empty(String),
    #[error("panel {0:?} has no finite points")]
    NoData(String),
    #[error("cannot draw {path}: {reason}")]
    Draw { path: String, reason: String },
}

impl Figure {
    pub fn new(title: impl Into<String>, columns: usize) -> Self {
        Figure {
            title: title.into(),
            panels: Vec::new(),
            columns: columns.max(1),
            panel_size: (480, 340),
        }
    }
    pub fn with(mut self, p: Panel) -> Self {
        self.panels.push(p);
        self
    }

    /// Writes the figure as an SVG file.
    pub fn save_svg(&self, path: &Path) -> Result<(), PlotError> {
        let svg = self.to_svg()?;
        std::fs::write(path, svg).map_err(|e| PlotError::Draw {
            path: path.display().to_string(),
            reason: e.to_string(),
        })
    }

    /// The figure as SVG text (to inline in a page).
    pub fn to_svg(&self) -> Result<String, PlotError> {
        if self.panels.is_empty() {
            return Err(PlotError::Empty(self.title.clone()));
        }
        let ranges = self
            .panels
            .iter()
            .map(|p| p.ranges().ok_or_else(|| PlotError::NoData(p.title.clone())))
            .collect::<Result<Vec<_>, _>>()?;
        let err = |e: &dyn std::fmt::Display| PlotError::Draw {
            path: self.title.clone(),
            reason: e.to_string(),
        };
        let cols = self.columns.min(self.panels.len());
        let rows = self.panels.len().div_ceil(cols);
        let size = (
            self.panel_size.0 * cols as u32,
            self.panel_size.1 * rows as u32 + 40,
        );
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
            root.fill(&WHITE).map_err(|e| err(&e))?;
            let root = root
                .titled(&self.title, ("sans-serif", 20))
                .map_err(|e| err(&e))?;
            for ((area, panel), ((x0, x1), (y0, y1))) in root
                .split_evenly((rows, cols))
                .iter()
                .zip(&self.panels)
                .zip(ranges)
            {
                let mut chart = ChartBuilder::on(area)
                    .caption(&panel.title, ("sans-serif", 15))
                    .margin(10)
                    .x_label_area_size(34)
                    .y_label_area_size(52)
                    .build_cartesian_2d(x0..x1, y0..y1)
                    .map_err(|e| err(&e))?;
                chart
                    .configure_mesh()
                    .x_desc(panel.x_label.as_str())
                    .y_desc(panel.y_label.as_str())
                    .light_line_style(WHITE.mix(0.0))
                    .draw()
                    .map_err(|e| err(&e))?;
                let mut next_colour = 0;
                for s in &panel.series {
                    let colour = match s.style {
                        Style::Faint => RGBColor(150, 150, 150).to_rgba(),
                        _ => {
                            next_colour += 1;
                            TAB10[(next_colour - 1) % TAB10.len()].to_rgba()
                        }
                    };
                    let pts = s
                        .points
                        .iter()
                        .copied()
                        .filter(|(x, y)| x.is_finite() && y.is_finite());
                    let anno = match s.style {
                        Style::Line => chart
                            .draw_series(LineSeries::new(pts, colour.stroke_width(2)))
                            .map_err(|e| err(&e))?,
                        Style::Faint => chart
                            .draw_series(LineSeries::new(pts, colour.stroke_width(1)))
                            .map_err(|e| err(&e))?,
                        Style::Points => chart
                            .draw_series(pts.map(|p| Circle::new(p, 2, colour.filled())))
                            .map_err(|e| err(&e))?,
                    };
                    anno.label(s.name.as_str()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(2))
                    });
                }
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK.mix(0.4))
                    .position(SeriesLabelPosition::UpperRight)
                    .draw()
                    .map_err(|e| err(&e))?;
            }
            root.present().map_err(|e| err(&e))?;
        }
        Ok(svg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_an_svg_with_every_series_and_label() {
        let dir = std::env::temp_dir().join(format!("hsr_plot_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("f.svg");
        let sine: Vec<_> = (0..50)
            .map(|i| (i as f64 * 0.1, (i as f64 * 0.1).sin()))
            .collect();
        Figure::new("test figure", 2)
            .with(Panel::new("sine", "t (s)", "y (m)").with(Series::line("sin", sine.clone())))
            .with(
                Panel::new("top view", "x (m)", "y (m)")
                    .equal_axes()
                    .with(Series::points("pts", sine))
                    .with(Series::faint("diag", vec![(0.0, 0.0), (1.0, 1.0)])),
            )
            .save_svg(&path)
            .unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(svg.starts_with("<svg"), "{}", &svg[..40.min(svg.len())]);
        for text in [
            "test figure",
            "sine",
            "top view",
            "t (s)",
            "sin",
            "pts",
            "diag",
        ] {
            assert!(svg.contains(text), "missing {text:?}");
        }
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn refuses_panels_without_finite_data() {
        let path = std::env::temp_dir().join("hsr_plot_never_written.svg");
        let e = Figure::new("f", 1)
            .with(Panel::new("nan", "x", "y").with(Series::line("s", vec![(f64::NAN, 1.0)])))
            .save_svg(&path)
            .unwrap_err();
        assert!(matches!(e, PlotError::NoData(ref p) if p == "nan"), "{e}");
        assert!(Figure::new("f", 1).save_svg(&path).is_err());
    }
}

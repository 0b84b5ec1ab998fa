//! Plots of a run: one figure per `plot` of the process, one curve per variable and outer sweep
//! value, axes labelled with names and units, as SVG and PNG.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::prelude::*;

/// One curve: its label and points.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

/// A figure to draw.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub curves: Vec<Curve>,
}

/// DejaVu Sans, embedded (its licence, Bitstream Vera's with the DejaVu changes in the public
/// domain, allows redistribution; the text is in `fonts/DejaVuSans-LICENSE.txt` beside this
/// crate), so plots need no font on the machine and look the same on every one.
static FONT: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

/// Registers the embedded font with plotters once.
fn font_registered() -> bool {
    static DONE: OnceLock<bool> = OnceLock::new();
    *DONE.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_ok()
    })
}

/// A file name from a plot title.
pub fn file_stem(title: &str) -> String {
    let s: String = title
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    let s = s.trim_matches('_').to_string();
    if s.is_empty() { "plot".to_string() } else { s }
}

fn bounds(curves: &[Curve]) -> ((f64, f64), (f64, f64)) {
    let mut x = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = (f64::INFINITY, f64::NEG_INFINITY);
    for c in curves {
        for &(a, b) in &c.points {
            if a.is_finite() && b.is_finite() {
                x = (x.0.min(a), x.1.max(a));
                y = (y.0.min(b), y.1.max(b));
            }
        }
    }
    let widen = |(lo, hi): (f64, f64)| {
        if !lo.is_finite() {
            (0.0, 1.0)
        } else if hi - lo <= 1e-300 + 1e-12 * lo.abs() {
            (lo - 0.5 * lo.abs().max(1.0), hi + 0.5 * hi.abs().max(1.0))
        } else {
            let pad = 0.05 * (hi - lo);
            (lo - pad, hi + pad)
        }
    };
    (widen(x), widen(y))
}

/// A tick label a reader takes in at a glance: plain digits from 1e-3 to 1e5 (`140`, `0.25`,
/// `1.025`), otherwise a mantissa and exponent (`1.6e6`, `2.5e-5`); at most four significant
/// digits, trailing zeros dropped.
pub fn tick_label(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return if v == 0.0 { "0".into() } else { v.to_string() };
    }
    let a = v.abs();
    // Ticks come from a range whose steps are round, so four significant digits show them.
    let trim = |s: String| {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    };
    if (1e-3..1e5).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        trim(format!("{v:.decimals$}"))
    } else {
        let e = a.log10().floor() as i32;
        let m = v / 10f64.powi(e);
        // A mantissa rounded up to 10 moves to the next exponent.
        let (m, e) = if trim(format!("{:.3}", m.abs())) == "10" {
            (m / 10.0, e + 1)
        } else {
            (m, e)
        };
        format!("{}e{e}", trim(format!("{m:.3}")))
    }
}

/// Where the legend goes: the corner (or side) of the plot whose box of the legend's size
/// holds the fewest points of the curves; the upper right when several hold none.
/// `size` is the legend's width and height as shares of the plot's.
fn legend_place(
    curves: &[Curve],
    bounds: ((f64, f64), (f64, f64)),
    size: (f64, f64),
) -> SeriesLabelPosition {
    let ((x0, x1), (y0, y1)) = bounds;
    let (w, h) = (size.0.min(1.0), size.1.min(1.0));
    // Each place as the share of the plot its box starts at (left, bottom), in order of
    // preference.
    let places = [
        (SeriesLabelPosition::UpperRight, 1.0 - w, 1.0 - h),
        (SeriesLabelPosition::UpperLeft, 0.0, 1.0 - h),
        (SeriesLabelPosition::LowerRight, 1.0 - w, 0.0),
        (SeriesLabelPosition::LowerLeft, 0.0, 0.0),
        (SeriesLabelPosition::MiddleRight, 1.0 - w, 0.5 - h / 2.0),
        (SeriesLabelPosition::MiddleLeft, 0.0, 0.5 - h / 2.0),
        (SeriesLabelPosition::UpperMiddle, 0.5 - w / 2.0, 1.0 - h),
        (SeriesLabelPosition::LowerMiddle, 0.5 - w / 2.0, 0.0),
    ];
    // Points along each segment (so that a steep line through a box counts), as shares of the
    // plot.
    let mut samples = Vec::new();
    for c in curves {
        for pair in c.points.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            for k in 0..4 {
                let t = f64::from(k) / 4.0;
                let (x, y) = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
                samples.push(((x - x0) / (x1 - x0), (y - y0) / (y1 - y0)));
            }
        }
    }
    let mut best = (usize::MAX, SeriesLabelPosition::UpperRight);
    for (place, left, bottom) in places {
        let n = samples
            .iter()
            .filter(|(sx, sy)| (left..=left + w).contains(sx) && (bottom..=bottom + h).contains(sy))
            .count();
        if n < best.0 {
            best = (n, place);
        }
    }
    best.1
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    fig: &Figure,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let ((x0, x1), (y0, y1)) = bounds(&fig.curves);
    let (width, height) = root.dim_in_pixel();
    let mut chart = ChartBuilder::on(&root)
        .caption(&fig.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(&fig.x_label)
        .y_desc(&fig.y_label)
        .x_label_formatter(&|v| tick_label(*v))
        .y_label_formatter(&|v| tick_label(*v))
        .draw()
        .map_err(|e| e.to_string())?;
    for (i, c) in fig.curves.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        chart
            .draw_series(LineSeries::new(
                c.points
                    .iter()
                    .copied()
                    .filter(|(a, b)| a.is_finite() && b.is_finite()),
                color.stroke_width(2),
            ))
            .map_err(|e| e.to_string())?
            .label(c.label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
    }
    // The legend's size in pixels (labels of about 7 px a character, 20 px a line, the margins)
    // as shares of the plot area (the figure less the label areas, margins and caption).
    let chars = fig
        .curves
        .iter()
        .map(|c| c.label.chars().count())
        .max()
        .unwrap_or(0);
    let legend = (
        (7.0 * chars as f64 + 60.0) / (f64::from(width) - 104.0).max(1.0),
        (20.0 * fig.curves.len() as f64 + 30.0) / (f64::from(height) - 110.0).max(1.0),
    );
    let place = legend_place(&fig.curves, ((x0, x1), (y0, y1)), legend);
    chart
        .configure_series_labels()
        .position(place)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}

/// A heat map: `z[j][i]` at time `times[i]` and sweep value `ys[j]`, with a colour bar.
#[derive(Clone, Debug, PartialEq)]
pub struct Heat {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub z_label: String,
    pub times: Vec<f64>,
    pub ys: Vec<f64>,
    pub z: Vec<Vec<f64>>,
}

/// The colour of `f` in [0, 1] on the viridis map (its anchor colours, which are in the public
/// domain, interpolated linearly), dark blue to yellow; grey for a value that is not a number.
pub fn viridis(f: f64) -> RGBColor {
    const ANCHORS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    if !f.is_finite() {
        return RGBColor(160, 160, 160);
    }
    let x = f.clamp(0.0, 1.0) * (ANCHORS.len() - 1) as f64;
    let i = (x.floor() as usize).min(ANCHORS.len() - 2);
    let t = x - i as f64;
    let (a, b) = (ANCHORS[i], ANCHORS[i + 1]);
    let mix = |p: f64, q: f64| (p + t * (q - p)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The edges of cells centred on sorted `centres`: midway between neighbours, and as far
/// outside the ends as the nearest neighbour (half a unit for a single value).
fn edges(centres: &[f64]) -> Vec<f64> {
    let n = centres.len();
    if n == 1 {
        let h = if centres[0] == 0.0 {
            0.5
        } else {
            0.05 * centres[0].abs()
        };
        return vec![centres[0] - h, centres[0] + h];
    }
    let mut e = Vec::with_capacity(n + 1);
    e.push(centres[0] - 0.5 * (centres[1] - centres[0]));
    for w in centres.windows(2) {
        e.push(0.5 * (w[0] + w[1]));
    }
    e.push(centres[n - 1] + 0.5 * (centres[n - 1] - centres[n - 2]));
    e
}

fn draw_heat<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    fig: &Heat,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (width, _) = root.dim_in_pixel();
    let (left, bar) = root.split_horizontally(width.saturating_sub(140));
    let (te, ye) = (edges(&fig.times), edges(&fig.ys));
    let finite = fig.z.iter().flatten().copied().filter(|v| v.is_finite());
    let (mut z0, mut z1) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if z0 > z1 {
        (z0, z1) = (0.0, 1.0);
    }
    if z0 == z1 {
        (z0, z1) = (z0 - 0.5, z1 + 0.5);
    }
    let mut chart = ChartBuilder::on(&left)
        .caption(&fig.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(te[0]..te[te.len() - 1], ye[0]..ye[ye.len() - 1])
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(&fig.x_label)
        .y_desc(&fig.y_label)
        .x_label_formatter(&|v| tick_label(*v))
        .y_label_formatter(&|v| tick_label(*v))
        .draw()
        .map_err(|e| e.to_string())?;
    let cells = fig.z.iter().enumerate().flat_map(|(j, row)| {
        let (te, ye) = (&te, &ye);
        row.iter().enumerate().map(move |(i, v)| {
            Rectangle::new(
                [(te[i], ye[j]), (te[i + 1], ye[j + 1])],
                viridis((v - z0) / (z1 - z0)).filled(),
            )
        })
    });
    chart.draw_series(cells).map_err(|e| e.to_string())?;
    // The colour bar: the map from z0 to z1, labelled with `z`'s name and unit.
    let mut scale = ChartBuilder::on(&bar)
        .margin_top(46)
        .margin_bottom(57)
        .margin_right(12)
        .y_label_area_size(90)
        .build_cartesian_2d(0.0..1.0, z0..z1)
        .map_err(|e| e.to_string())?;
    scale
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(&fig.z_label)
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .y_label_formatter(&|v| tick_label(*v))
        .draw()
        .map_err(|e| e.to_string())?;
    let levels = 100;
    scale
        .draw_series((0..levels).map(|k| {
            let (a, b) = (k as f64 / levels as f64, (k + 1) as f64 / levels as f64);
            Rectangle::new(
                [(0.0, z0 + a * (z1 - z0)), (1.0, z0 + b * (z1 - z0))],
                viridis(0.5 * (a + b)).filled(),
            )
        }))
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}

/// Writes the heat map as `dir/<stem>.svg` and `.png`; returns the files.
pub fn write_heat(dir: &Path, stem: &str, fig: &Heat) -> Result<Vec<PathBuf>, String> {
    if !font_registered() {
        return Err("the embedded plot font could not be loaded".to_string());
    }
    if fig.times.is_empty() || fig.ys.is_empty() {
        return Ok(Vec::new());
    }
    let svg = dir.join(format!("{stem}.svg"));
    draw_heat(SVGBackend::new(&svg, (960, 600)).into_drawing_area(), fig)?;
    let png = dir.join(format!("{stem}.png"));
    draw_heat(
        BitMapBackend::new(&png, (960, 600)).into_drawing_area(),
        fig,
    )?;
    Ok(vec![svg, png])
}

/// Writes `dir/<stem>.svg` and `dir/<stem>.png`; returns the files.
pub fn write(dir: &Path, stem: &str, fig: &Figure) -> Result<Vec<PathBuf>, String> {
    let svg = write_one(dir, stem, fig, Format::Svg)?;
    let png = write_one(dir, stem, fig, Format::Png)?;
    Ok(vec![svg, png])
}

/// The two files of a figure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Svg,
    Png,
}

/// Writes the figure as `dir/<stem>.svg` or `.png`; returns the file. Each file is drawn on its
/// own, so that the files of several figures can be drawn at once.
pub fn write_one(dir: &Path, stem: &str, fig: &Figure, format: Format) -> Result<PathBuf, String> {
    if !font_registered() {
        return Err("the embedded plot font could not be loaded".to_string());
    }
    Ok(match format {
        Format::Svg => {
            let svg = dir.join(format!("{stem}.svg"));
            draw(SVGBackend::new(&svg, (960, 600)).into_drawing_area(), fig)?;
            svg
        }
        Format::Png => {
            let png = dir.join(format!("{stem}.png"));
            draw(
                BitMapBackend::new(&png, (960, 600)).into_drawing_area(),
                fig,
            )?;
            png
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_are_short_and_plain_where_they_can_be() {
        for (v, want) in [
            (0.0, "0"),
            (140.0, "140"),
            (0.25, "0.25"),
            (1.025, "1.025"),
            (-3.5, "-3.5"),
            (1200.0, "1200"),
            (0.001, "0.001"),
            (99999.0, "99999"),
            (1.6e6, "1.6e6"),
            (3.8e7, "3.8e7"),
            (2.5e-5, "2.5e-5"),
            (-1.2e-4, "-1.2e-4"),
            (9.9996e5, "1e6"),
            (1e5, "1e5"),
        ] {
            assert_eq!(tick_label(v), want, "{v}");
        }
    }

    fn line(from: (f64, f64), to: (f64, f64)) -> Curve {
        Curve {
            label: "c".into(),
            points: (0..=50)
                .map(|k| {
                    let t = f64::from(k) / 50.0;
                    (from.0 + t * (to.0 - from.0), from.1 + t * (to.1 - from.1))
                })
                .collect(),
        }
    }

    #[test]
    fn the_legend_goes_where_the_curves_are_not() {
        let b = ((0.0, 1.0), (0.0, 1.0));
        let size = (0.3, 0.2);
        // A falling curve crosses the upper left and the lower right: upper right is free.
        let falling = [line((0.0, 1.0), (1.0, 0.0))];
        assert_eq!(
            legend_place(&falling, b, size),
            SeriesLabelPosition::UpperRight
        );
        // A rising one fills the upper right and the lower left: the upper left is next.
        let rising = [line((0.0, 0.0), (1.0, 1.0))];
        assert_eq!(
            legend_place(&rising, b, size),
            SeriesLabelPosition::UpperLeft
        );
        // Flat lines at the top and across the middle leave the bottom.
        let flat = [line((0.0, 0.95), (1.0, 0.95)), line((0.0, 0.5), (1.0, 0.5))];
        assert_eq!(
            legend_place(&flat, b, size),
            SeriesLabelPosition::LowerRight
        );
    }
}

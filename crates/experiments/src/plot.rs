//! PNG charts for the reports: series of points joined by lines (or scatter only) on a linear y axis
//! and a linear or logarithmic x axis, with ticks, labels and a legend, drawn with `viz`'s raster
//! image and bitmap font.

use crate::error::Result;
use std::path::Path;
use viz::{draw_text, text_width, Image, Rgb, GLYPH_HEIGHT};

/// One named series.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

/// A chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// Join points by lines (false: scatter).
    pub lines: bool,
    /// Fixed y range; `None` fits the data.
    pub y_range: Option<(f64, f64)>,
    /// Logarithmic x axis (points at x <= 0 are left out), ticks at 1, 2 and 5 times powers of ten.
    pub log_x: bool,
}

pub(crate) const PALETTE: [Rgb; 6] = [
    [31, 119, 180],
    [214, 39, 40],
    [44, 160, 44],
    [148, 103, 189],
    [255, 127, 14],
    [23, 190, 207],
];
/// Width of the plotting area (pixels); the image widens with the legend instead.
const PLOT_WIDTH: i64 = 540;
const HEIGHT: u32 = 560;
const LEFT: i64 = 90;
/// The legend column's narrowest width: swatch, gap and names, which widen it as they need.
const MIN_LEGEND: i64 = 270;
/// Where a legend name starts, from the plotting area's right edge (after its swatch).
const LEGEND_TEXT: i64 = 42;
pub(crate) const INK: Rgb = [40, 44, 52];
pub(crate) const GRID: Rgb = [225, 228, 232];
const TOP: i64 = 72;
const BOTTOM: i64 = 70;

/// Round tick positions covering `[lo, hi]` (steps of 1, 2 or 5 times a power of ten).
pub(crate) fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).max(1e-12);
    let raw = span / 5.0;
    let p = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * p);
    let mut t = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while t <= hi + 1e-9 * span {
        out.push(t);
        t += step;
    }
    out
}

/// The values 1, 2 and 5 times a power of ten whose logarithms lie in `[lo, hi]` (log10 units).
fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let mut out = Vec::new();
    for k in lo.floor() as i32..=hi.ceil() as i32 {
        for m in [1.0, 2.0, 5.0] {
            let v = m * 10f64.powi(k);
            if (lo - 1e-9..=hi + 1e-9).contains(&v.log10()) {
                out.push(v);
            }
        }
    }
    out
}

/// A tick value as short text: trailing zeros dropped, scientific outside [0.01, 1e4).
pub(crate) fn label(v: f64) -> String {
    let v = if v.abs() < 1e-12 { 0.0 } else { v };
    if v == 0.0 || (v.abs() >= 0.01 && v.abs() < 1e4) {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{v:.1e}")
    }
}

fn line(img: &mut Image, (x0, y0): (f64, f64), (x1, y1): (f64, f64), colour: Rgb, width: i64) {
    let n = ((x1 - x0).abs().max((y1 - y0).abs()).ceil() as i64).max(1);
    for k in 0..=n {
        let f = k as f64 / n as f64;
        let (x, y) = (x0 + f * (x1 - x0), y0 + f * (y1 - y0));
        img.fill_rect(
            x as i64 - width / 2,
            y as i64 - width / 2,
            width as u32,
            width as u32,
            colour,
        );
    }
}

impl Chart {
    /// Renders the chart.
    pub fn render(&self) -> Result<Image> {
        let legend = self
            .series
            .iter()
            .map(|s| LEGEND_TEXT + text_width(&s.name, 2) as i64 + 16)
            .fold(MIN_LEGEND, i64::max);
        let mut img = Image::new((LEFT + PLOT_WIDTH + legend) as u32, HEIGHT, [255, 255, 255])?;
        let placed = |s: &Series| -> Vec<(f64, f64)> {
            s.points
                .iter()
                .map(|&(x, y)| (if self.log_x { x.log10() } else { x }, y))
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect()
        };
        let pts: Vec<(f64, f64)> = self.series.iter().flat_map(placed).collect();
        let (mut x0, mut x1) = pts
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.0), b.max(p.0))
            });
        let (mut y0, mut y1) = self.y_range.unwrap_or_else(|| {
            pts.iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                    (a.min(p.1), b.max(p.1))
                })
        });
        if !x0.is_finite() {
            (x0, x1) = (0.0, 1.0);
        }
        if !y0.is_finite() {
            (y0, y1) = (0.0, 1.0);
        }
        if x1 - x0 < 1e-12 {
            (x0, x1) = (x0 - 0.5, x1 + 0.5);
        }
        if y1 - y0 < 1e-12 {
            (y0, y1) = (y0 - 0.5, y1 + 0.5);
        }
        let pad = 0.05 * (x1 - x0);
        let (x0, x1) = (x0 - pad, x1 + pad);
        let (pw, ph) = (PLOT_WIDTH as f64, (HEIGHT as i64 - TOP - BOTTOM) as f64);
        let sx = |x: f64| LEFT as f64 + (x - x0) / (x1 - x0) * pw;
        let sy = |y: f64| TOP as f64 + (1.0 - (y - y0) / (y1 - y0)) * ph;
        for t in ticks(y0, y1) {
            let y = sy(t);
            line(&mut img, (LEFT as f64, y), (LEFT as f64 + pw, y), GRID, 1);
            let s = label(t);
            draw_text(
                &mut img,
                LEFT - 8 - text_width(&s, 2) as i64,
                y as i64 - 7,
                &s,
                2,
                INK,
            );
        }
        let x_ticks: Vec<(f64, f64)> = if self.log_x {
            log_ticks(x0, x1)
                .into_iter()
                .map(|v| (v.log10(), v))
                .collect()
        } else {
            ticks(x0, x1).into_iter().map(|v| (v, v)).collect()
        };
        for (at, t) in x_ticks {
            let x = sx(at);
            line(&mut img, (x, TOP as f64), (x, TOP as f64 + ph), GRID, 1);
            let s = label(t);
            draw_text(
                &mut img,
                x as i64 - text_width(&s, 2) as i64 / 2,
                TOP + ph as i64 + 8,
                &s,
                2,
                INK,
            );
        }
        line(
            &mut img,
            (LEFT as f64, TOP as f64 + ph),
            (LEFT as f64 + pw, TOP as f64 + ph),
            INK,
            2,
        );
        line(
            &mut img,
            (LEFT as f64, TOP as f64),
            (LEFT as f64, TOP as f64 + ph),
            INK,
            2,
        );
        draw_text(&mut img, LEFT, 10, &self.title, 3, INK);
        let xl = &self.x_label;
        draw_text(
            &mut img,
            LEFT + (pw as i64 - text_width(xl, 2) as i64) / 2,
            HEIGHT as i64 - 28,
            xl,
            2,
            INK,
        );
        draw_text(&mut img, 8, TOP - 26, &self.y_label, 2, INK);
        for (k, s) in self.series.iter().enumerate() {
            let colour = PALETTE[k % PALETTE.len()];
            let mut sorted = placed(s);
            sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
            if self.lines {
                for w in sorted.windows(2) {
                    line(
                        &mut img,
                        (sx(w[0].0), sy(w[0].1)),
                        (sx(w[1].0), sy(w[1].1)),
                        colour,
                        3,
                    );
                }
            }
            for &(x, y) in &sorted {
                img.fill_rect(sx(x) as i64 - 4, sy(y) as i64 - 4, 9, 9, colour);
            }
            let ly = TOP + 10 + k as i64 * (GLYPH_HEIGHT as i64 * 2 + 12);
            let lx = LEFT + PLOT_WIDTH + 20;
            img.fill_rect(lx, ly, 14, 14, colour);
            draw_text(
                &mut img,
                LEFT + PLOT_WIDTH + LEGEND_TEXT,
                ly,
                &s.name,
                2,
                INK,
            );
        }
        Ok(img)
    }

    /// Renders and writes the chart as PNG (atomically).
    pub fn write_png(&self, path: &Path) -> Result<()> {
        Ok(self.render()?.write_png(path)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        let t = ticks(0.0, 1.0);
        assert_eq!(t.len(), 6);
        assert!(t
            .iter()
            .enumerate()
            .all(|(i, v)| (v - 0.2 * i as f64).abs() < 1e-9));
        let t = ticks(3.0, 97.0);
        assert_eq!(t.first(), Some(&20.0));
        assert!(t.windows(2).all(|w| (w[1] - w[0] - 20.0).abs() < 1e-9));
    }

    #[test]
    fn series_are_drawn_in_their_colours() {
        let chart = Chart {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![
                Series {
                    name: "a".into(),
                    points: vec![(0.0, 0.0), (1.0, 1.0)],
                },
                Series {
                    name: "b".into(),
                    points: vec![(0.0, 1.0), (1.0, 0.0)],
                },
            ],
            lines: true,
            y_range: Some((0.0, 1.0)),
            log_x: false,
        };
        let img = chart.render().unwrap();
        assert_eq!(img.width() as i64, LEFT + PLOT_WIDTH + MIN_LEGEND);
        let count = |c: Rgb| img.pixels().iter().filter(|p| p[..3] == c).count();
        assert!(count(PALETTE[0]) > 500 && count(PALETTE[1]) > 500);
    }

    #[test]
    fn a_long_series_name_widens_the_image_to_fit() {
        let name = "scenediffuser-matched @ 100%";
        let chart = Chart {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![Series {
                name: name.into(),
                points: vec![(0.0, 0.0), (1.0, 1.0)],
            }],
            lines: false,
            y_range: None,
            log_x: false,
        };
        let img = chart.render().unwrap();
        let text_end = LEFT + PLOT_WIDTH + LEGEND_TEXT + text_width(name, 2) as i64;
        assert!(text_end > LEFT + PLOT_WIDTH + MIN_LEGEND);
        assert!(img.width() as i64 > text_end);
        let ink_right_of_plot = (0..img.height())
            .flat_map(|y| (text_end as u32 - 8..text_end as u32).map(move |x| (x, y)))
            .any(|(x, y)| img.pixel(x, y)[..3] == INK);
        assert!(ink_right_of_plot, "the name's last glyph is drawn");
    }

    #[test]
    fn a_log_axis_puts_each_decade_the_same_width_apart() {
        let chart = Chart {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![Series {
                name: "a".into(),
                points: vec![(1.0, 0.0), (10.0, 0.5), (100.0, 1.0), (0.0, 0.5)],
            }],
            lines: false,
            y_range: Some((0.0, 1.0)),
            log_x: true,
        };
        let img = chart.render().unwrap();
        let (mid_x, mid_y) = (
            LEFT + PLOT_WIDTH / 2,
            TOP + (HEIGHT as i64 - TOP - BOTTOM) / 2,
        );
        assert_eq!(img.pixel(mid_x as u32, mid_y as u32)[..3], PALETTE[0]);
        let blue = img.pixels().iter().filter(|p| p[..3] == PALETTE[0]).count();
        assert_eq!(
            blue,
            3 * 9 * 9 + 14 * 14,
            "three markers and the legend swatch; x = 0 left out"
        );
        assert_eq!(log_ticks(0.3, 2.0), vec![2.0, 5.0, 10.0, 20.0, 50.0, 100.0]);
    }
}

//! Horizontal grouped bar charts for the reports whose rows are categories rather than points on
//! an axis (the refinement stages, the object poses): one band per row, one bar per measure in
//! it with its value written after it, and the value axis along the bottom.

use crate::error::{ExperimentError, Result};
use crate::plot::{label, ticks, GRID, INK, PALETTE};
use std::path::Path;
use viz::{draw_text, text_width, Image, GLYPH_HEIGHT};

/// One measure: a value per row of the chart (`NaN`: not measured, no bar).
#[derive(Debug, Clone, PartialEq)]
pub struct Measure {
    pub name: String,
    pub values: Vec<f64>,
}

/// A bar chart.
#[derive(Debug, Clone, PartialEq)]
pub struct BarChart {
    pub title: String,
    /// The value axis's label.
    pub value_label: String,
    /// The rows' names, top to bottom.
    pub rows: Vec<String>,
    pub measures: Vec<Measure>,
    /// The value axis's range; bars are clipped to it.
    pub range: (f64, f64),
}

const TEXT: u32 = 2;
const BAR: i64 = 18;
const BAND_GAP: i64 = 16;
const PLOT_WIDTH: i64 = 480;
/// Room right of the plot for the value written after a full-length bar.
const VALUE_ROOM: i64 = 80;
const TOP: i64 = 96;
const BOTTOM: i64 = 72;
const MARGIN: i64 = 16;

impl BarChart {
    /// Renders the chart; every measure must have one value per row.
    pub fn render(&self) -> Result<Image> {
        if let Some(m) = self
            .measures
            .iter()
            .find(|m| m.values.len() != self.rows.len())
        {
            return Err(ExperimentError::Input(format!(
                "bar chart '{}': measure '{}' has {} values for {} rows",
                self.title,
                m.name,
                m.values.len(),
                self.rows.len()
            )));
        }
        let (lo, hi) = self.range;
        if !(lo.is_finite() && hi.is_finite() && hi > lo) {
            return Err(ExperimentError::Input(format!(
                "bar chart '{}': value range {lo} to {hi} is empty",
                self.title
            )));
        }
        let left = MARGIN
            + 12
            + self
                .rows
                .iter()
                .map(|r| text_width(r, TEXT) as i64)
                .max()
                .unwrap_or(0);
        let band = self.measures.len().max(1) as i64 * BAR + BAND_GAP;
        let plot_height = self.rows.len() as i64 * band;
        let legend_width: i64 = self
            .measures
            .iter()
            .map(|m| 14 + 8 + text_width(&m.name, TEXT) as i64 + 24)
            .sum();
        let title_width = text_width(&self.title, 3) as i64;
        let width = (left + PLOT_WIDTH + VALUE_ROOM)
            .max(left + legend_width + MARGIN)
            .max(MARGIN + title_width + MARGIN);
        let height = TOP + plot_height + BOTTOM;
        let mut img = Image::new(width as u32, height as u32, [255, 255, 255])?;
        let sx = |v: f64| left as f64 + (v.clamp(lo, hi) - lo) / (hi - lo) * PLOT_WIDTH as f64;
        for t in ticks(lo, hi) {
            let x = sx(t) as i64;
            img.fill_rect(x, TOP, 1, plot_height as u32, GRID);
            let s = label(t);
            draw_text(
                &mut img,
                x - text_width(&s, TEXT) as i64 / 2,
                TOP + plot_height + 8,
                &s,
                TEXT,
                INK,
            );
        }
        img.fill_rect(left - 1, TOP, 2, plot_height as u32, INK);
        img.fill_rect(left - 1, TOP + plot_height, PLOT_WIDTH as u32 + 2, 2, INK);
        draw_text(&mut img, MARGIN, 10, &self.title, 3, INK);
        draw_text(
            &mut img,
            left + (PLOT_WIDTH - text_width(&self.value_label, TEXT) as i64) / 2,
            height - 30,
            &self.value_label,
            TEXT,
            INK,
        );
        let mut lx = left;
        for (k, m) in self.measures.iter().enumerate() {
            img.fill_rect(lx, 52, 14, 14, PALETTE[k % PALETTE.len()]);
            draw_text(&mut img, lx + 22, 52, &m.name, TEXT, INK);
            lx += 14 + 8 + text_width(&m.name, TEXT) as i64 + 24;
        }
        let text_height = (GLYPH_HEIGHT * TEXT) as i64;
        for (r, name) in self.rows.iter().enumerate() {
            let top = TOP + BAND_GAP / 2 + r as i64 * band;
            let bars = self.measures.len() as i64 * BAR;
            draw_text(
                &mut img,
                left - 12 - text_width(name, TEXT) as i64,
                top + (bars - text_height) / 2,
                name,
                TEXT,
                INK,
            );
            for (k, m) in self.measures.iter().enumerate() {
                let v = m.values[r];
                if !v.is_finite() {
                    continue;
                }
                let y = top + k as i64 * BAR;
                let end = sx(v) as i64;
                img.fill_rect(
                    left + 1,
                    y + 1,
                    (end - left - 1).max(0) as u32,
                    BAR as u32 - 2,
                    PALETTE[k % PALETTE.len()],
                );
                draw_text(
                    &mut img,
                    end + 6,
                    y + (BAR - text_height) / 2,
                    &format!("{v:.1}"),
                    TEXT,
                    INK,
                );
            }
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

    fn chart(values: Vec<f64>) -> BarChart {
        BarChart {
            title: "t".into(),
            value_label: "%".into(),
            rows: vec!["half".into(), "none".into()],
            measures: vec![Measure {
                name: "a".into(),
                values,
            }],
            range: (0.0, 100.0),
        }
    }

    /// The first bar's pixels in the measure's colour along its centre line.
    fn bar_length(img: &Image) -> usize {
        let y = (TOP + BAND_GAP / 2 + BAR / 2) as u32;
        (0..img.width())
            .filter(|&x| img.pixel(x, y)[..3] == PALETTE[0])
            .count()
    }

    #[test]
    fn a_bar_is_as_long_as_its_share_of_the_range() {
        let img = chart(vec![50.0, f64::NAN]).render().unwrap();
        let half = bar_length(&img) as i64;
        assert!((half - PLOT_WIDTH / 2).abs() <= 2, "{half}");
        let full = chart(vec![150.0, 0.0]).render().unwrap();
        assert!(
            (bar_length(&full) as i64 - PLOT_WIDTH).abs() <= 2,
            "clipped to the range"
        );
        let blue = |img: &Image| img.pixels().iter().filter(|p| p[..3] == PALETTE[0]).count();
        assert_eq!(
            blue(&img),
            14 * 14 + half as usize * (BAR as usize - 2),
            "the legend swatch and one bar: the unmeasured row has none"
        );
    }

    #[test]
    fn a_long_row_name_moves_the_plot_right_and_is_drawn() {
        let short = chart(vec![50.0, 10.0]).render().unwrap();
        let mut long = chart(vec![50.0, 10.0]);
        long.rows[0] = "scenediffuser-matched lambda=0 + polish 800".into();
        let img = long.render().unwrap();
        assert!(img.width() > short.width());
        let left = MARGIN + 12 + text_width(&long.rows[0], TEXT) as i64;
        let first_blue = (0..img.width())
            .find(|&x| img.pixel(x, (TOP + BAND_GAP / 2 + BAR / 2) as u32)[..3] == PALETTE[0]);
        assert_eq!(first_blue, Some(left as u32 + 1));
        let ink_left = (0..img.height())
            .flat_map(|y| (MARGIN as u32..MARGIN as u32 + 12).map(move |x| (x, y)))
            .filter(|&(_, y)| y > TOP as u32)
            .any(|(x, y)| img.pixel(x, y)[..3] == INK);
        assert!(ink_left, "the row name starts at the left margin");
    }

    #[test]
    fn a_measure_without_a_value_per_row_is_refused() {
        let err = chart(vec![1.0]).render().unwrap_err().to_string();
        assert!(err.contains("'a' has 1 values for 2 rows"), "{err}");
        let mut empty = chart(vec![1.0, 2.0]);
        empty.range = (5.0, 5.0);
        assert!(empty.render().is_err());
    }
}

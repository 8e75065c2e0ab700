//! Contact sheets: equally sized tiles on a grid, each with a one-line label beneath it.

use crate::colour::{Rgb, BACKGROUND, TEXT_COLOUR};
use crate::error::{Result, VizError};
use crate::font::{draw_text, text_width, GLYPH_HEIGHT, GLYPH_WIDTH};
use crate::image::Image;

/// One picture of a sheet and its caption.
#[derive(Debug, Clone, PartialEq)]
pub struct Tile {
    pub image: Image,
    pub label: String,
}

/// Layout of a sheet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SheetOptions {
    /// Tiles per row (≥ 1).
    pub columns: usize,
    /// Pixels between tiles and around the sheet.
    pub gap: u32,
    /// Font scale of the labels (1 = 5×7 pixel glyphs).
    pub label_scale: u32,
    /// Sheet background.
    pub background: Rgb,
}

impl Default for SheetOptions {
    fn default() -> Self {
        SheetOptions {
            columns: 4,
            gap: 8,
            label_scale: 2,
            background: BACKGROUND,
        }
    }
}

/// Lays `tiles` (all of one size) out row by row, `columns` per row, each with its label below it
/// (labels wider than the tile are cut to fit).
pub fn contact_sheet(tiles: &[Tile], options: &SheetOptions) -> Result<Image> {
    let first = tiles
        .first()
        .ok_or_else(|| VizError::invalid("a contact sheet needs at least one tile"))?;
    if options.columns == 0 {
        return Err(VizError::invalid(
            "a contact sheet needs at least one column",
        ));
    }
    let (tw, th) = (first.image.width(), first.image.height());
    if let Some((i, t)) = tiles
        .iter()
        .enumerate()
        .find(|(_, t)| (t.image.width(), t.image.height()) != (tw, th))
    {
        return Err(VizError::invalid(format!(
            "tile {i} is {}x{}, tile 0 is {tw}x{th}",
            t.image.width(),
            t.image.height()
        )));
    }
    let scale = options.label_scale.max(1);
    let label_h = GLYPH_HEIGHT * scale + 2 * options.gap.max(2);
    let columns = options.columns.min(tiles.len()) as u32;
    let rows = tiles.len().div_ceil(columns as usize) as u32;
    let g = options.gap;
    let width = columns * tw + (columns + 1) * g;
    let height = rows * (th + label_h) + g;
    let mut sheet = Image::new(width, height, options.background)?;
    let max_chars = ((tw + scale) / ((GLYPH_WIDTH + 1) * scale)) as usize;
    for (i, tile) in tiles.iter().enumerate() {
        let (c, r) = (i as u32 % columns, i as u32 / columns);
        let x = g + c * (tw + g);
        let y = g + r * (th + label_h);
        sheet.blit(&tile.image, x as i64, y as i64);
        let label: String = tile.label.chars().take(max_chars).collect();
        let lx = x + (tw - text_width(&label, scale).min(tw)) / 2;
        let ly = y + th + (label_h - GLYPH_HEIGHT * scale) / 2 - g / 2;
        draw_text(&mut sheet, lx as i64, ly as i64, &label, scale, TEXT_COLOUR);
    }
    Ok(sheet)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tile(colour: Rgb, label: &str) -> Tile {
        Tile {
            image: Image::new(30, 20, colour).expect("size"),
            label: label.into(),
        }
    }

    #[test]
    fn tiles_land_on_the_grid_in_order() {
        let colours: Vec<Rgb> = (0..5).map(|i| [10 * i as u8, 100, 200]).collect();
        let tiles: Vec<Tile> = colours.iter().map(|&c| tile(c, "ok")).collect();
        let opts = SheetOptions {
            columns: 3,
            gap: 4,
            label_scale: 1,
            ..SheetOptions::default()
        };
        let sheet = contact_sheet(&tiles, &opts).expect("sheet");
        let label_h = 7 + 8;
        assert_eq!(sheet.width(), 3 * 30 + 4 * 4);
        assert_eq!(sheet.height(), 2 * (20 + label_h) + 4);
        for (i, c) in colours.iter().enumerate() {
            let (col, row) = (i as u32 % 3, i as u32 / 3);
            let p = sheet.pixel(4 + col * 34 + 15, 4 + row * (20 + label_h) + 10);
            assert_eq!(&p[..3], c, "tile {i}");
        }
        // the sixth slot is empty
        let p = sheet.pixel(4 + 2 * 34 + 15, 4 + (20 + label_h) + 10);
        assert_eq!(&p[..3], &BACKGROUND);
        // labels are drawn in the text colour
        assert!(sheet.pixels().iter().any(|p| p[..3] == TEXT_COLOUR));
    }

    #[test]
    fn mismatched_or_missing_tiles_are_refused() {
        let opts = SheetOptions::default();
        assert!(contact_sheet(&[], &opts).is_err());
        let mut odd = tile([0; 3], "a");
        odd.image = Image::new(31, 20, [0; 3]).expect("size");
        let err = contact_sheet(&[tile([0; 3], "b"), odd], &opts).expect_err("sizes differ");
        assert!(err.to_string().contains("tile 1 is 31x20"), "{err}");
    }
}

//! Colours: 8-bit sRGB triples, the palette the pictures share, and Lambert shading of a base colour.

/// An 8-bit sRGB colour `[r, g, b]`.
pub type Rgb = [u8; 3];

/// The object's colour (a warm orange, far from the hand's and the background's hues).
pub const OBJECT_COLOUR: Rgb = [230, 150, 60];
/// The hand's colour (a cool blue-grey).
pub const HAND_COLOUR: Rgb = [120, 150, 205];
/// The light background.
pub const BACKGROUND: Rgb = [246, 247, 249];
/// Dark grey for text.
pub const TEXT_COLOUR: Rgb = [40, 44, 52];

/// `base · intensity`, rounded and clamped to `0..=255` per channel (`intensity` in `[0, 1]`).
pub fn shade(base: Rgb, intensity: f64) -> Rgb {
    base.map(|c| (c as f64 * intensity).round().clamp(0.0, 255.0) as u8)
}

/// Lambert shading with ambient light: `ambient + (1 - ambient) · |n · l|` for unit `n`, `l`.
/// Two-sided (the absolute value), so meshes with inconsistent orientation still shade sensibly.
pub fn lambert(normal_dot_light: f64, ambient: f64) -> f64 {
    ambient + (1.0 - ambient) * normal_dot_light.abs().min(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lambert_spans_ambient_to_one_and_is_two_sided() {
        assert_eq!(lambert(0.0, 0.3), 0.3);
        assert_eq!(lambert(1.0, 0.3), 1.0);
        assert_eq!(lambert(-1.0, 0.3), 1.0);
        assert!((lambert(0.5, 0.2) - 0.6).abs() < 1e-12);
    }

    #[test]
    fn shading_scales_every_channel_by_the_same_factor() {
        assert_eq!(shade([200, 100, 50], 0.5), [100, 50, 25]);
        assert_eq!(shade([200, 100, 50], 1.0), [200, 100, 50]);
        assert_eq!(shade([200, 100, 50], 0.0), [0, 0, 0]);
    }
}

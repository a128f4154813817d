//! Labelled probe strips: equirect images of `l_A(n)` stacked top to bottom, each under a
//! bar naming it (model, relative RMSE), so a reader can tell them apart without the README.
//! Text is drawn with `plotters` ([`super::chart::font`]).
#![forbid(unsafe_code)]

use plotters::prelude::*;

use crate::frame::DisplayImage;

/// Height of each label bar, pixels.
pub const LABEL_HEIGHT: u32 = 22;

/// Stacks `strips` (all of one width) under their labels.
pub fn compose(strips: &[(String, DisplayImage)]) -> Result<DisplayImage, String> {
    super::chart::font()?;
    let width = strips.first().map_or(0, |(_, s)| s.width);
    if strips.iter().any(|(_, s)| s.width != width) {
        return Err("probe strips must share one width".into());
    }
    let height: u32 = strips.iter().map(|(_, s)| s.height + LABEL_HEIGHT).sum();
    let mut rgb = vec![0u8; 3 * width as usize * height as usize];
    let mut y0 = 0usize;
    for (_, strip) in strips {
        y0 += LABEL_HEIGHT as usize;
        let row = 3 * width as usize;
        rgb[y0 * row..(y0 + strip.height as usize) * row].copy_from_slice(&strip.rgb);
        y0 += strip.height as usize;
    }
    {
        let area = BitMapBackend::with_buffer(&mut rgb, (width, height)).into_drawing_area();
        let mut y = 0i32;
        for (label, strip) in strips {
            area.draw(&Rectangle::new(
                [(0, y), (width as i32, y + LABEL_HEIGHT as i32)],
                WHITE.filled(),
            ))
            .map_err(|e| e.to_string())?;
            area.draw(&Text::new(label.clone(), (4, y + 3), ("sans-serif", 15)))
                .map_err(|e| e.to_string())?;
            y += (LABEL_HEIGHT + strip.height) as i32;
        }
        area.present().map_err(|e| e.to_string())?;
    }
    Ok(DisplayImage { width, height, rgb })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_keep_their_pixels_under_white_label_bars() {
        let strip = |v: u8| DisplayImage {
            width: 64,
            height: 8,
            rgb: vec![v; 64 * 8 * 3],
        };
        let out = compose(&[("a".into(), strip(10)), ("b".into(), strip(200))]).unwrap();
        assert_eq!((out.width, out.height), (64, 2 * (8 + LABEL_HEIGHT)));
        let px = |x: u32, y: u32| out.rgb[3 * (y * out.width + x) as usize];
        // The strips' pixels are untouched; the bars are white but for the text.
        assert_eq!(px(10, LABEL_HEIGHT + 3), 10);
        assert_eq!(px(10, 2 * LABEL_HEIGHT + 8 + 3), 200);
        assert_eq!(px(63, 1), 255);
        // Some pixel of the first bar is darker: the label was drawn.
        let bar = &out.rgb[..3 * 64 * LABEL_HEIGHT as usize];
        assert!(bar.iter().any(|&v| v < 128));
        assert!(compose(&[
            ("a".into(), strip(1)),
            (
                "b".into(),
                DisplayImage {
                    width: 32,
                    ..strip(1)
                }
            )
        ])
        .is_err());
    }
}

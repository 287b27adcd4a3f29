//! PNG copies of the report's SVG figures, rendered in-process with resvg.
//!
//! The figures' text is set in `sans-serif`; a machine without system fonts would render it
//! blank, so the DejaVu Sans font (free licence, `xtask/assets/DejaVuSans-LICENSE.txt`) is
//! compiled in and used for every generic family.

use std::path::Path;

use resvg::{tiny_skia, usvg};

use super::store;

const FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
/// Pixels per SVG unit: plotters sizes its SVGs in pixels at 96 dpi; 2x gives print-quality PNGs.
const SCALE: f32 = 2.0;

/// Renders `svg` to `png` (written atomically).
pub(crate) fn svg_to_png(svg: &Path, png: &Path) -> Result<(), String> {
    let data = std::fs::read(svg).map_err(|e| format!("{}: {e}", svg.display()))?;
    let mut opt = usvg::Options::default();
    {
        let db = opt.fontdb_mut();
        db.load_font_data(FONT.to_vec());
        db.set_sans_serif_family("DejaVu Sans");
        db.set_serif_family("DejaVu Sans");
    }
    opt.font_family = "DejaVu Sans".into();
    let tree = usvg::Tree::from_data(&data, &opt).map_err(|e| format!("{}: {e}", svg.display()))?;
    let size = tree
        .size()
        .to_int_size()
        .scale_by(SCALE)
        .ok_or("figure too large")?;
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height())
        .ok_or_else(|| format!("{}: empty figure", svg.display()))?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        tiny_skia::Transform::from_scale(SCALE, SCALE),
        &mut pixmap.as_mut(),
    );
    let bytes = pixmap
        .encode_png()
        .map_err(|e| format!("{}: {e}", png.display()))?;
    store::write_atomic(png, &bytes).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A figure with a black square and a text label: the PNG has the SVG's size times SCALE,
    /// and the label is drawn (dark pixels exist outside the square), i.e. the embedded font
    /// is used even where the machine has none.
    #[test]
    fn renders_shapes_and_text() {
        let dir = tempfile::tempdir().unwrap();
        let svg = dir.path().join("f.svg");
        std::fs::write(
            &svg,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="200" height="100">
<rect x="0" y="0" width="40" height="40" fill="black"/>
<text x="60" y="70" font-family="sans-serif" font-size="30" fill="black">a/r_p</text></svg>"#,
        )
        .unwrap();
        let png = dir.path().join("f.png");
        svg_to_png(&svg, &png).unwrap();
        let img = tiny_skia::Pixmap::load_png(&png).unwrap();
        assert_eq!((img.width(), img.height()), (400, 200));
        let dark_outside_square = img
            .pixels()
            .iter()
            .enumerate()
            .filter(|(i, p)| {
                let (x, y) = (i % 400, i / 400);
                (x >= 100 || y >= 100) && p.red() < 128
            })
            .count();
        assert!(
            dark_outside_square > 100,
            "text not rendered: {dark_outside_square}"
        );
    }
}

//! The SVG backend the figures are drawn on: plotters' own `SVGBackend` (plotters-svg 0.3.7)
//! with the same document, byte for byte, written without a `String` per attribute.
//!
//! plotters-svg formats every attribute of every element into its own `String` (seven for a
//! grid line) and then copies it, escaping, character by character: 0.5 of the 0.6 ms a
//! run's three-panel figure takes (the drawing itself, through a backend that writes
//! nothing, is 0.1 ms). Here numbers and colours are formatted straight into the document
//! and only text (labels, font families) is escaped. The test `svg_matches_plotters_svg`
//! (in figure.rs) draws the same figures on both backends and compares the documents.
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{BackendColor, BackendCoord, BackendStyle, BackendTextStyle};
use plotters_backend::{DrawingBackend, DrawingErrorKind, FontStyle, FontTransform};
use std::fmt::Write as _;

/// An SVG document drawn into a `String` (what `SVGBackend::with_string` writes).
pub(super) struct SvgWriter<'a> {
    out: &'a mut String,
    size: (u32, u32),
    /// The elements opened and not yet closed (only `svg`: every other element is closed
    /// where it is written).
    open: Vec<&'static str>,
}

impl<'a> SvgWriter<'a> {
    pub(super) fn new(out: &'a mut String, size: (u32, u32)) -> Self {
        let (w, h) = size;
        // Writing to a String cannot fail (here and below).
        let _ = writeln!(
            out,
            r#"<svg width="{w}" height="{h}" viewBox="0 0 {w} {h}" xmlns="http://www.w3.org/2000/svg">"#
        );
        Self {
            out,
            size,
            open: vec!["svg"],
        }
    }

    /// ` opacity="α"` of a colour, as plotters writes it (`f64`'s `Display`).
    fn opacity(&mut self, color: BackendColor) {
        let _ = write!(self.out, r#" opacity="{}""#, color.alpha);
    }

    /// ` name="#RRGGBB"`.
    fn color(&mut self, name: &str, color: BackendColor) {
        let (r, g, b) = color.rgb;
        let _ = write!(self.out, r##" {name}="#{r:02X}{g:02X}{b:02X}""##);
    }

    /// ` fill="#RRGGBB" stroke="none"` for a filled shape, ` fill="none" stroke="#RRGGBB"`
    /// for an outline.
    fn fill_or_stroke(&mut self, color: BackendColor, fill: bool) {
        if fill {
            self.color("fill", color);
            self.out.push_str(r#" stroke="none""#);
        } else {
            self.out.push_str(r#" fill="none""#);
            self.color("stroke", color);
        }
    }

    /// ` name="value"` for a number or keyword that needs no escaping.
    fn attr(&mut self, name: &str, value: impl std::fmt::Display) {
        let _ = write!(self.out, r#" {name}="{value}""#);
    }

    /// ` name="value"` with `value` escaped as plotters escapes it.
    fn text_attr(&mut self, name: &str, value: &str) {
        let _ = write!(self.out, r#" {name}=""#);
        self.escaped(value);
        self.out.push('"');
    }

    fn escaped(&mut self, value: &str) {
        for c in value.chars() {
            match c {
                '<' => self.out.push_str("&lt;"),
                '>' => self.out.push_str("&gt;"),
                '&' => self.out.push_str("&amp;"),
                '"' => self.out.push_str("&quot;"),
                '\'' => self.out.push_str("&apos;"),
                other => self.out.push(other),
            }
        }
    }

    /// ` points="x,y x,y "` (a space after every point, as plotters writes it).
    fn points(&mut self, path: impl IntoIterator<Item = BackendCoord>) {
        self.out.push_str(r#" points=""#);
        for (x, y) in path {
            let _ = write!(self.out, "{x},{y} ");
        }
        self.out.push('"');
    }

    fn close_all(&mut self) {
        while let Some(tag) = self.open.pop() {
            let _ = writeln!(self.out, "</{tag}>");
        }
    }
}

impl DrawingBackend for SvgWriter<'_> {
    type ErrorType = std::io::Error;

    fn get_size(&self) -> (u32, u32) {
        self.size
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        Ok(())
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.close_all();
        Ok(())
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        if color.alpha == 0.0 {
            return Ok(());
        }
        self.out.push_str("<rect");
        self.attr("x", point.0);
        self.attr("y", point.1);
        self.out.push_str(r#" width="1" height="1" stroke="none""#);
        self.opacity(color);
        self.color("fill", color);
        self.out.push_str("/>\n");
        Ok(())
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        self.out.push_str("<line");
        self.opacity(color);
        self.color("stroke", color);
        self.attr("stroke-width", style.stroke_width());
        self.attr("x1", from.0);
        self.attr("y1", from.1);
        self.attr("x2", to.0);
        self.attr("y2", to.1);
        self.out.push_str("/>\n");
        Ok(())
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        self.out.push_str("<rect");
        self.attr("x", upper_left.0);
        self.attr("y", upper_left.1);
        self.attr("width", bottom_right.0 - upper_left.0);
        self.attr("height", bottom_right.1 - upper_left.1);
        self.opacity(color);
        self.fill_or_stroke(color, fill);
        self.out.push_str("/>\n");
        Ok(())
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        self.out.push_str(r#"<polyline fill="none""#);
        self.opacity(color);
        self.color("stroke", color);
        self.attr("stroke-width", style.stroke_width());
        self.points(path);
        self.out.push_str("/>\n");
        Ok(())
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        self.out.push_str("<polygon");
        self.opacity(color);
        self.color("fill", color);
        self.points(path);
        self.out.push_str("/>\n");
        Ok(())
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        self.out.push_str("<circle");
        self.attr("cx", center.0);
        self.attr("cy", center.1);
        self.attr("r", radius);
        self.opacity(color);
        self.fill_or_stroke(color, fill);
        self.attr("stroke-width", style.stroke_width());
        self.out.push_str("/>\n");
        Ok(())
    }

    fn draw_text<T: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &T,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let (x0, y0) = pos;
        let anchor = style.anchor();
        self.out.push_str("<text");
        self.attr("x", x0);
        self.attr("y", y0);
        self.attr(
            "dy",
            match anchor.v_pos {
                VPos::Top => "0.76em",
                VPos::Center => "0.5ex",
                VPos::Bottom => "-0.5ex",
            },
        );
        self.attr(
            "text-anchor",
            match anchor.h_pos {
                HPos::Left => "start",
                HPos::Right => "end",
                HPos::Center => "middle",
            },
        );
        self.text_attr("font-family", style.family().as_str());
        self.attr("font-size", style.size() / 1.24);
        self.opacity(color);
        self.color("fill", color);
        match style.style() {
            FontStyle::Normal => {}
            FontStyle::Bold => self.out.push_str(r#" font-weight="bold""#),
            other => self.text_attr("font-style", other.as_str()),
        }
        let angle = match style.transform() {
            FontTransform::Rotate90 => Some(90),
            FontTransform::Rotate180 => Some(180),
            FontTransform::Rotate270 => Some(270),
            _ => None,
        };
        if let Some(a) = angle {
            let _ = write!(self.out, r#" transform="rotate({a}, {x0}, {y0})""#);
        }
        self.out.push_str(">\n");
        self.escaped(text);
        self.out.push_str("\n</text>\n");
        Ok(())
    }
}

impl Drop for SvgWriter<'_> {
    /// As plotters' backend: a document not presented is closed when the backend goes.
    fn drop(&mut self) {
        self.close_all();
    }
}

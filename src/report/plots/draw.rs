//! Drawing a figure: one layout, a frame layer and a data layer per panel, composited into
//! the PNG and clipped in the SVG.

use super::*;

/// Where a figure's parts go: computed once, the same for the frame and the data layers.
struct Layout {
    title: Title,
    key_width: i32,
    y_label_width: u32,
}

/// The width of `text` at `size` [px].
fn measure<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, text: &str, size: u32) -> u32 {
    root.estimate_text_size(text, &TextStyle::from(("sans-serif", size).into_font()))
        .map_or(text.chars().count() as u32 * size / 2, |(w, _)| w)
}

/// A figure's title as drawn: the largest of 36, 32 and 28 px that fits on one line, else
/// wrapped at 28 px.
pub(super) struct Title {
    size: u32,
    lines: Vec<String>,
}

impl Title {
    pub(super) fn new<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, title: &str) -> Self {
        let room = WIDTH - 48;
        let (size, lines) = [36, 32, 28]
            .iter()
            .find(|&&s| measure(root, title, s) <= room)
            .map(|&s| (s, vec![title.to_string()]))
            .unwrap_or_else(|| (28, wrap(title, room, |t| measure(root, t, 28))));
        Title { size, lines }
    }

    /// The height it takes above the plot [px].
    pub(super) fn height(&self) -> i32 {
        16 + self.line_height() * self.lines.len() as i32 + 8
    }

    fn line_height(&self) -> i32 {
        self.size as i32 * 5 / 4
    }

    /// Draws it, centred at the top of `root`.
    pub(super) fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), String> {
        let style = ("sans-serif", self.size)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Top));
        for (k, line) in self.lines.iter().enumerate() {
            root.draw(&Text::new(
                line.clone(),
                (WIDTH as i32 / 2, 16 + self.line_height() * k as i32),
                style.clone(),
            ))
            .map_err(|e| e.to_string())?;
        }
        Ok(())
    }
}

/// Writes `pixels` (RGB, `width` × `height`) as the PNG `path`, atomically.
pub(super) fn write_png(
    path: &Path,
    width: u32,
    height: u32,
    pixels: &[u8],
) -> Result<(), WriteError> {
    use image::ImageEncoder;
    if pixels.len() != (width * height * 3) as usize {
        return Err(WriteError {
            path: path.to_path_buf(),
            source: std::io::Error::other("the pixel buffer is not width × height × 3"),
        });
    }
    write_atomic_with(path, |buf| {
        image::codecs::png::PngEncoder::new(std::io::Cursor::new(buf))
            .write_image(pixels, width, height, image::ExtendedColorType::Rgb8)
            .map_err(std::io::Error::other)
    })
}

thread_local! {
    /// The canvases of this thread's last figure (its pixels, and a panel's data layer; a heat
    /// map's pixels), for
    /// its next one: a tall figure's are several MB each, which fresh pages would make the
    /// kernel clear before the white fill.
    static CANVASES: std::cell::RefCell<[Vec<u8>; 2]> = const { std::cell::RefCell::new([Vec::new(), Vec::new()]) };
}

/// A white canvas of `size` bytes, from this thread's last figure when there was one.
pub(super) fn white_canvas(slot: usize, size: usize) -> Vec<u8> {
    let mut canvas = CANVASES
        .try_with(|c| std::mem::take(&mut c.borrow_mut()[slot]))
        .unwrap_or_default();
    canvas.clear();
    canvas.resize(size, 255);
    canvas
}

/// Keeps `canvas` for this thread's next figure.
pub(super) fn keep_canvas(slot: usize, canvas: Vec<u8>) {
    let _ = CANVASES.try_with(|c| c.borrow_mut()[slot] = canvas);
}

fn layout<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, fig: &Figure) -> Layout {
    let measure = |text: &str, size: u32| measure(root, text, size);
    let title = Title::new(root, &fig.title);
    let mut widest_key = 0u32;
    for p in &fig.panels {
        for (label, _, _) in legend_rows(p) {
            widest_key = widest_key.max(measure(label, KEY_FONT));
        }
        for (_, label, _) in references(p) {
            widest_key = widest_key.max(measure(&label, KEY_FONT));
        }
    }
    // At most a third of the width: longer labels are cut, the data keep their room.
    let key_width = if widest_key == 0 {
        0
    } else {
        (widest_key as i32 + SWATCH + 36).min(WIDTH as i32 / 3)
    };
    let widest_tick = fig
        .panels
        .iter()
        .flat_map(|p| y_axis(p).1.labels)
        .map(|l| l.chars().count())
        .max()
        .unwrap_or(1);
    Layout {
        title,
        key_width,
        y_label_width: widest_tick as u32 * 15 + 70,
    }
}

/// Which layer [`render`] draws.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Layer {
    /// Axes, grid, titles, legend, reference labels.
    Frame,
    /// The series and reference lines of one panel.
    Data(usize),
}

/// Draws `fig` as `dir/<stem>.png` and `dir/<stem>.svg` (atomically) and returns what it drew.
pub fn draw(dir: &Path, stem: &str, fig: &Figure) -> Result<FigureInfo, WriteError> {
    register_font();
    let n = fig.panels.len().max(1) as u32;
    let h = if n == 1 {
        HEIGHT
    } else {
        PANEL_HEIGHT * n + 140
    };
    let (png, svg) = (format!("{stem}.png"), format!("{stem}.svg"));
    let fail = |file: &str, e: String| WriteError {
        path: dir.join(file),
        source: std::io::Error::other(e),
    };
    let size = (WIDTH * h * 3) as usize;
    let mut pixels = white_canvas(0, size);
    let drawn = {
        let root = BitMapBackend::with_buffer(&mut pixels, (WIDTH, h)).into_drawing_area();
        let drawn = render(&root, fig, Layer::Frame).map_err(|e| fail(&png, e))?;
        root.present().map_err(|e| fail(&png, e.to_string()))?;
        drawn
    };
    let mut layer = white_canvas(1, size);
    for (i, panel) in drawn.panels.iter().enumerate() {
        // Only the panel's plot is composited, so only it must start white: what the panels
        // before drew elsewhere is never read (a full fill per panel was most of a tall
        // figure's memory traffic).
        if i > 0 {
            whiten(&mut layer, WIDTH, panel.plot);
        }
        {
            let root = BitMapBackend::with_buffer(&mut layer, (WIDTH, h)).into_drawing_area();
            render(&root, fig, Layer::Data(i)).map_err(|e| fail(&png, e))?;
            root.present().map_err(|e| fail(&png, e.to_string()))?;
        }
        composite(&mut pixels, &layer, WIDTH, panel.plot);
    }
    keep_canvas(1, layer);
    write_png(&dir.join(&png), WIDTH, h, &pixels)?;
    keep_canvas(0, pixels);
    let mut frame = String::new();
    {
        let root = SVGBackend::with_string(&mut frame, (WIDTH, h)).into_drawing_area();
        render(&root, fig, Layer::Frame).map_err(|e| fail(&svg, e))?;
        root.present().map_err(|e| fail(&svg, e.to_string()))?;
    }
    let mut clipped = String::new();
    for (i, panel) in drawn.panels.iter().enumerate() {
        let mut text = String::new();
        {
            let root = SVGBackend::with_string(&mut text, (WIDTH, h)).into_drawing_area();
            render(&root, fig, Layer::Data(i)).map_err(|e| fail(&svg, e))?;
            root.present().map_err(|e| fail(&svg, e.to_string()))?;
        }
        let [x0, y0, x1, y1] = panel.plot;
        let _ = write!(
            clipped,
            "<clipPath id=\"plot{i}\"><rect x=\"{x0}\" y=\"{y0}\" width=\"{}\" height=\"{}\"/></clipPath><g clip-path=\"url(#plot{i})\">{}</g>\n",
            x1 - x0,
            y1 - y0,
            svg_body(&text)
        );
    }
    let svg_text = match frame.rfind("</svg>") {
        Some(end) => format!("{}{clipped}{}", &frame[..end], &frame[end..]),
        None => frame,
    };
    write_atomic(&dir.join(&svg), svg_text.as_bytes())?;
    Ok(FigureInfo {
        png,
        svg,
        title: fig.title.clone(),
        size: (WIDTH, h),
        axes: drawn.axes,
        panels: drawn.panels,
    })
}

/// The elements of an SVG document, without its `<svg>` element.
fn svg_body(text: &str) -> &str {
    let open = text
        .find("<svg")
        .and_then(|s| text[s..].find('>').map(|e| s + e + 1))
        .unwrap_or(0);
    let close = text.rfind("</svg>").unwrap_or(text.len());
    &text[open.min(close)..close]
}

/// Copies the drawn (non-white) pixels of `layer` inside `rect` onto `pixels`: the data layer
/// is white where nothing was drawn, and no series is white.
/// The byte ranges of `rect`'s rows (clipped to an RGB image of `len` bytes, `width` wide).
fn rect_rows(
    len: usize,
    width: u32,
    rect: PixelRect,
) -> impl Iterator<Item = std::ops::Range<usize>> {
    let w = width as i32;
    let h = (len / 3) as i32 / w;
    let [x0, y0, x1, y1] = rect;
    let x0 = x0.clamp(0, w);
    let x1 = x1.clamp(x0, w);
    (y0.max(0)..y1.min(h)).map(move |y| ((y * w + x0) * 3) as usize..((y * w + x1) * 3) as usize)
}

/// Sets the pixels of `rect` (clipped to the image) white.
fn whiten(pixels: &mut [u8], width: u32, rect: PixelRect) {
    for row in rect_rows(pixels.len(), width, rect) {
        pixels[row].fill(255);
    }
}

fn composite(pixels: &mut [u8], layer: &[u8], width: u32, rect: PixelRect) {
    for row in rect_rows(pixels.len(), width, rect) {
        for (p, l) in pixels[row.clone()]
            .chunks_exact_mut(3)
            .zip(layer[row].chunks_exact(3))
        {
            if l != [255, 255, 255] {
                p.copy_from_slice(l);
            }
        }
    }
}

/// Writes `figures.json`: every figure's files, tick labels and layout.
pub fn write_manifest(dir: &Path, figures: &[FigureInfo]) -> Result<(), WriteError> {
    let text = serde_json::to_string_pretty(figures).expect("serializes") + "\n";
    write_atomic(&dir.join("figures.json"), text.as_bytes())
}

/// What one layer of a figure drew.
struct Drawn {
    axes: Vec<AxisLabels>,
    panels: Vec<PanelLayout>,
}

fn render<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure,
    layer: Layer,
) -> Result<Drawn, String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let frame = layer == Layer::Frame;
    if frame {
        root.fill(&WHITE).map_err(err)?;
    }
    let plan = layout(root, fig);
    if frame {
        plan.title.draw(root)?;
    }
    let (_, body) = root.split_vertically(plan.title.height());
    let body = body.margin(0, 0, 0, 24);
    let (charts, _) = body.split_horizontally(WIDTH as i32 - 24 - plan.key_width);
    let xr = x_range(fig);
    let x_ticks = x_ticks(fig, xr);
    let areas = charts.split_evenly((fig.panels.len().max(1), 1));
    let mut drawn = Drawn {
        axes: Vec::new(),
        panels: Vec::new(),
    };
    let last = fig.panels.len().saturating_sub(1);
    for (i, (panel, area)) in fig.panels.iter().zip(&areas).enumerate() {
        let (yr, y_ticks) = y_axis(panel);
        let bottom = i == last;
        let y_title = y_ticks.title(&panel.y_label);
        let x = Axis {
            lo: xr.0,
            hi: xr.1,
            log: false,
            ticks: x_ticks.clone(),
        };
        let y = Axis {
            lo: yr.0,
            hi: yr.1,
            log: panel.log_y,
            ticks: y_ticks.clone(),
        };
        let x_title = if bottom { fig.x_label.as_str() } else { "" };
        let part = match layer {
            Layer::Frame => Part::Frame,
            Layer::Data(k) if k == i => Part::Data,
            Layer::Data(_) => Part::Nothing,
        };
        let context = PanelContext {
            x_title,
            y_title: &y_title,
            bottom,
            y_label_width: plan.y_label_width,
            key_width: plan.key_width,
            part,
        };
        drawn
            .panels
            .push(draw_panel(root, area, panel, x, y, &context)?);
        if bottom {
            drawn.axes.push(AxisLabels {
                panel: i,
                axis: "x",
                title: fig.x_label.clone(),
                labels: x_ticks.labels.clone(),
            });
        }
        drawn.axes.push(AxisLabels {
            panel: i,
            axis: "y",
            title: y_title,
            labels: y_ticks.labels,
        });
    }
    Ok(drawn)
}

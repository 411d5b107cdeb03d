//! A small, dependency-free SVG line plot for the CLI's figures (the thesis' 3.3.3 and
//! 4.3.4, the network comparison, the grasp).
//!
//! It draws only what is data: a point whose value is not finite is a gap in its curve,
//! never a value on the frame, and a caller that leaves points out says why with a shaded,
//! labelled [`Band`]. Every curve carries its own symbol, placed at points staggered between
//! curves, so curves that lie on one another stay visible, and a curve equal to an earlier
//! one says so in the legend. The legend sits outside the frame and covers no data.
//!
//! The elements carry classes that the tests read back: `frame` (the axes), `curve` (one
//! polyline per unbroken run of a series, `data-series` its index), `symbol` (`data-at`
//! its centre) and `mark` (points drawn on a curve), `band`, and `legend` (one entry per series, band and mark).

use std::fmt::Write;

/// The symbol a series or a mark is drawn with.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Shape {
    Circle,
    Square,
    Triangle,
    Diamond,
    Cross,
    TriangleDown,
    TriangleLeft,
    TriangleRight,
}

/// Symbols for series, in the order the legend lists them: no circle and no cross, the
/// shapes of [`Marks`] (slack postures).
pub const SHAPES: [Shape; 6] = [
    Shape::Square,
    Shape::Triangle,
    Shape::Diamond,
    Shape::TriangleDown,
    Shape::TriangleLeft,
    Shape::TriangleRight,
];

/// Points of a series singled out for a reason stated once in the legend (e.g. postures in
/// which Toe1's tendon is slack). Marks with the same label share one legend entry.
pub struct Marks {
    pub label: String,
    pub shape: Shape,
    pub points: Vec<(f64, f64)>,
}

pub struct Series {
    pub label: String,
    pub color: &'static str,
    pub dashed: bool,
    /// A line through the points (else a symbol at each point only: measured data).
    pub line: bool,
    pub shape: Shape,
    /// `(x, y)`; a non-finite `y` breaks the curve there.
    pub points: Vec<(f64, f64)>,
    pub marks: Vec<Marks>,
}

/// A shaded range of x where the caller left data out, with the reason.
pub struct Band {
    pub x0: f64,
    pub x1: f64,
    pub label: String,
}

pub struct Plot {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// Where to mark the x axis (empty: round numbers over the data's range).
    pub x_ticks: Vec<f64>,
    /// Names for the marks of `x_ticks`, in order (empty: their numbers).
    pub x_tick_labels: Vec<String>,
    pub series: Vec<Series>,
    pub bands: Vec<Band>,
}

/// MATLAB's default line colours, as in the thesis figures.
pub const COLORS: [&str; 6] = [
    "#0072BD", "#D95319", "#EDB120", "#7E2F8E", "#77AC30", "#4DBEEE",
];

fn nice_step(span: f64) -> f64 {
    let raw = span / 6.0;
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let nice = if f < 1.5 {
        1.0
    } else if f < 3.0 {
        2.0
    } else if f < 7.0 {
        5.0
    } else {
        10.0
    };
    nice * mag
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// An SVG path of `shape` centred on `(x, y)`, `r` its half-size.
fn shape_path(shape: Shape, x: f64, y: f64, r: f64) -> String {
    match shape {
        Shape::Circle => format!(
            "M{:.2},{y:.2}a{r},{r} 0 1,0 {},0a{r},{r} 0 1,0 {},0",
            x - r,
            2.0 * r,
            -2.0 * r
        ),
        Shape::Square => format!(
            "M{:.2},{:.2}h{}v{}h{}z",
            x - r,
            y - r,
            2.0 * r,
            2.0 * r,
            -2.0 * r
        ),
        Shape::Triangle => format!(
            "M{x:.2},{:.2}L{:.2},{:.2}L{:.2},{:.2}z",
            y - r,
            x + r,
            y + r,
            x - r,
            y + r
        ),
        Shape::TriangleDown => format!(
            "M{x:.2},{:.2}L{:.2},{:.2}L{:.2},{:.2}z",
            y + r,
            x + r,
            y - r,
            x - r,
            y - r
        ),
        Shape::TriangleLeft => format!(
            "M{:.2},{y:.2}L{:.2},{:.2}L{:.2},{:.2}z",
            x - r,
            x + r,
            y - r,
            x + r,
            y + r
        ),
        Shape::TriangleRight => format!(
            "M{:.2},{y:.2}L{:.2},{:.2}L{:.2},{:.2}z",
            x + r,
            x - r,
            y - r,
            x - r,
            y + r
        ),
        Shape::Diamond => format!(
            "M{x:.2},{:.2}L{:.2},{y:.2}L{x:.2},{:.2}L{:.2},{y:.2}z",
            y - r,
            x + r,
            y + r,
            x - r
        ),
        Shape::Cross => format!(
            "M{:.2},{:.2}l{},{}m0,{}l{},{}",
            x - r,
            y - r,
            2.0 * r,
            2.0 * r,
            -2.0 * r,
            -2.0 * r,
            2.0 * r
        ),
    }
}

/// The index of an earlier line drawn exactly under line `j`, if any: same abscissae,
/// ordinates equal to 1e-9 of the larger magnitude, gaps in the same places.
fn coincides_with(series: &[Series], j: usize) -> Option<usize> {
    let b = &series[j];
    (0..j).find(|&i| {
        let a = &series[i];
        // Symbols alone (measured points) are all drawn: only a line can hide a line.
        a.line
            && b.line
            && a.points.len() == b.points.len()
            && a.points.iter().zip(&b.points).all(|(p, q)| {
                p.0 == q.0
                    && (p.1 == q.1
                        || (p.1.is_nan() && q.1.is_nan())
                        || (p.1 - q.1).abs() <= 1e-9 * p.1.abs().max(q.1.abs()))
            })
    })
}

impl Plot {
    pub fn render(&self) -> String {
        let labels: Vec<String> = (0..self.series.len())
            .map(|j| match coincides_with(&self.series, j) {
                Some(i) => format!(
                    "{} (on top of {})",
                    self.series[j].label, self.series[i].label
                ),
                None => self.series[j].label.clone(),
            })
            .collect();
        let mut mark_keys: Vec<(&str, Shape)> = Vec::new();
        for m in self.series.iter().flat_map(|s| &s.marks) {
            if !m.points.is_empty() && !mark_keys.iter().any(|k| k.0 == m.label) {
                mark_keys.push((&m.label, m.shape));
            }
        }
        mark_keys.sort_by(|a, b| a.0.cmp(b.0));
        let longest = labels
            .iter()
            .map(String::as_str)
            .chain(self.bands.iter().map(|b| b.label.as_str()))
            .chain(mark_keys.iter().map(|k| k.0))
            .map(|l| l.chars().count())
            .max()
            .unwrap_or(10) as f64;
        let entries = labels.len() + self.bands.len() + mark_keys.len();
        let (ml, mr, mt, mb) = (80.0, 70.0 + 7.5 * longest.max(16.0), 50.0, 60.0);
        let w = 570.0 + mr;
        let h = (500.0f64).max(mt + 40.0 + 22.0 * entries as f64);
        let pw = w - ml - mr;
        let ph = h - mt - mb;

        let finite = || {
            self.series
                .iter()
                .flat_map(|s| {
                    s.points
                        .iter()
                        .chain(s.marks.iter().flat_map(|m| &m.points))
                })
                .filter(|p| p.0.is_finite() && p.1.is_finite())
        };
        let (mut x0, mut x1) = finite().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
        for t in self
            .x_ticks
            .iter()
            .chain(self.bands.iter().flat_map(|b| [&b.x0, &b.x1]))
        {
            x0 = x0.min(*t);
            x1 = x1.max(*t);
        }
        if !(x1 > x0) {
            (x0, x1) = (x0.min(0.0), x0.max(0.0) + 1.0);
        }
        let xpad = 0.02 * (x1 - x0);
        let (x0, x1) = (x0 - xpad, x1 + xpad);
        let (ymin, ymax) = finite().fold((0.0f64, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        });
        let ymax = if ymax > ymin { ymax } else { ymin + 1.0 };
        // A margin, so that no curve runs along the frame and no mark is cut by it.
        let pad = 0.04 * (ymax - ymin);
        let step = nice_step(ymax - ymin + 2.0 * pad);
        let y0 = ((ymin - pad) / step).floor() * step;
        let y1 = ((ymax + pad) / step).ceil() * step;
        let sx = |x: f64| ml + (x - x0) / (x1 - x0) * pw;
        let sy = |y: f64| mt + ph - (y - y0) / (y1 - y0) * ph;

        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="13">"#
        );
        let _ = writeln!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
        let _ = writeln!(
            s,
            r#"<text x="{}" y="28" text-anchor="middle" font-size="16">{}</text>"#,
            ml + pw / 2.0,
            escape(&self.title)
        );
        for b in &self.bands {
            let _ = writeln!(
                s,
                r##"<rect class="band" x="{:.2}" y="{mt}" width="{:.2}" height="{ph}" fill="#c8c8c8" fill-opacity="0.6"/>"##,
                sx(b.x0),
                sx(b.x1) - sx(b.x0)
            );
        }
        // Grid and ticks.
        let mut y = y0;
        while y <= y1 + step * 1e-9 {
            let py = sy(y);
            let _ = writeln!(
                s,
                r##"<line x1="{ml}" x2="{}" y1="{py:.2}" y2="{py:.2}" stroke="#e0e0e0"/>"##,
                ml + pw
            );
            let _ = writeln!(
                s,
                r#"<text x="{}" y="{:.2}" text-anchor="end">{}</text>"#,
                ml - 6.0,
                py + 4.0,
                fmt_tick(y)
            );
            y += step;
        }
        // No ticks given: round ones over the data's range.
        let auto = |a: f64, b: f64| {
            let step = nice_step(b - a);
            let first = (a / step).ceil() as i64;
            let last = (b / step).floor() as i64;
            (first..=last)
                .map(|k| k as f64 * step)
                .collect::<Vec<f64>>()
        };
        let x_ticks = if self.x_ticks.is_empty() {
            auto(x0, x1)
        } else {
            self.x_ticks.clone()
        };
        for (k, &t) in x_ticks.iter().enumerate() {
            let px = sx(t);
            let label = self
                .x_tick_labels
                .get(k)
                .map_or_else(|| fmt_tick(t), |l| escape(l));
            let _ = writeln!(
                s,
                r##"<line x1="{px:.2}" x2="{px:.2}" y1="{mt}" y2="{}" stroke="#e0e0e0"/>"##,
                mt + ph
            );
            let _ = writeln!(
                s,
                r#"<text x="{px:.2}" y="{}" text-anchor="middle">{label}</text>"#,
                mt + ph + 18.0,
            );
        }
        let _ = writeln!(
            s,
            r#"<rect class="frame" x="{ml}" y="{mt}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#
        );
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
            ml + pw / 2.0,
            h - 15.0,
            escape(&self.x_label)
        );
        let _ = writeln!(
            s,
            r#"<text x="20" y="{}" text-anchor="middle" transform="rotate(-90 20 {})">{}</text>"#,
            mt + ph / 2.0,
            mt + ph / 2.0,
            escape(&self.y_label)
        );

        let n = self.series.len().max(1);
        let (lx, mut ly) = (ml + pw + 15.0, mt + 20.0);
        for (i, ser) in self.series.iter().enumerate() {
            let dash = if ser.dashed {
                r#" stroke-dasharray="6 4""#
            } else {
                ""
            };
            for run in ser.points.split(|p| !p.1.is_finite()).filter(|_| ser.line) {
                if run.is_empty() {
                    continue;
                }
                let pts: Vec<String> = run
                    .iter()
                    .map(|&(x, y)| format!("{:.2},{:.2}", sx(x), sy(y)))
                    .collect();
                let _ = writeln!(
                    s,
                    r#"<polyline class="curve" data-series="{i}" fill="none" stroke="{}" stroke-width="2"{dash} points="{}"/>"#,
                    ser.color,
                    pts.join(" ")
                );
            }
            // Symbols every `stride` points, each series starting at its own offset so
            // that curves drawn on top of one another still show every symbol.
            // (A short series, or measured points: every point.)
            let stride = if ser.line && ser.points.len() > 12 {
                (ser.points.len() / 10).max(n)
            } else {
                1
            };
            for &(x, y) in ser
                .points
                .iter()
                .skip(if stride > 1 { i * stride / n } else { 0 })
                .step_by(stride)
                .filter(|p| p.1.is_finite())
            {
                let (px, py) = (sx(x), sy(y));
                let _ = writeln!(
                    s,
                    r#"<path class="symbol" data-series="{i}" data-at="{px:.2},{py:.2}" d="{}" fill="white" stroke="{}" stroke-width="1.5"/>"#,
                    shape_path(ser.shape, px, py, 3.5),
                    ser.color
                );
            }
            for m in &ser.marks {
                for &(x, y) in m.points.iter().filter(|p| p.1.is_finite()) {
                    let _ = writeln!(
                        s,
                        r#"<path class="mark" data-series="{i}" d="{}" fill="none" stroke="{}" stroke-width="1.5"/>"#,
                        shape_path(m.shape, sx(x), sy(y), 6.0),
                        ser.color
                    );
                }
            }
            if ser.line {
                let _ = writeln!(
                    s,
                    r#"<line x1="{lx}" x2="{}" y1="{ly}" y2="{ly}" stroke="{}" stroke-width="2"{dash}/>"#,
                    lx + 28.0,
                    ser.color
                );
            }
            let _ = writeln!(
                s,
                r#"<path d="{}" fill="white" stroke="{}" stroke-width="1.5"/>"#,
                shape_path(ser.shape, lx + 14.0, ly, 3.5),
                ser.color
            );
            let _ = writeln!(
                s,
                r#"<text class="legend" data-series="{i}" x="{}" y="{}">{}</text>"#,
                lx + 34.0,
                ly + 4.0,
                escape(&labels[i])
            );
            ly += 22.0;
        }
        for (label, shape) in &mark_keys {
            let _ = writeln!(
                s,
                r#"<path d="{}" fill="none" stroke="black" stroke-width="1.5"/>"#,
                shape_path(*shape, lx + 14.0, ly, 6.0)
            );
            let _ = writeln!(
                s,
                r#"<text class="legend" data-mark="" x="{}" y="{}">{}</text>"#,
                lx + 34.0,
                ly + 4.0,
                escape(label)
            );
            ly += 22.0;
        }
        for b in &self.bands {
            let _ = writeln!(
                s,
                r##"<rect x="{lx}" y="{}" width="28" height="12" fill="#c8c8c8" fill-opacity="0.6"/>"##,
                ly - 6.0
            );
            let _ = writeln!(
                s,
                r#"<text class="legend" data-band="" x="{}" y="{}">{}</text>"#,
                lx + 34.0,
                ly + 4.0,
                escape(&b.label)
            );
            ly += 22.0;
        }
        s.push_str("</svg>\n");
        s
    }
}

fn fmt_tick(v: f64) -> String {
    let r = (v * 1e6).round() / 1e6;
    if r == r.trunc() {
        format!("{}", r as i64)
    } else {
        format!("{r}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(label: &str, points: Vec<(f64, f64)>) -> Series {
        Series {
            label: label.into(),
            color: COLORS[0],
            dashed: false,
            line: true,
            shape: Shape::Square,
            points,
            marks: Vec::new(),
        }
    }

    #[test]
    fn a_gap_breaks_the_curve_and_is_not_drawn() {
        let p = Plot {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            x_ticks: vec![0.0, 4.0],
            x_tick_labels: Vec::new(),
            series: vec![series(
                "a",
                vec![
                    (0.0, 1.0),
                    (1.0, 2.0),
                    (2.0, f64::NAN),
                    (3.0, 2.0),
                    (4.0, 1.0),
                ],
            )],
            bands: vec![Band {
                x0: 1.5,
                x1: 2.5,
                label: "left out".into(),
            }],
        }
        .render();
        assert_eq!(p.matches(r#"class="curve""#).count(), 2);
        assert!(!p.contains("NaN"));
        assert_eq!(p.matches(r#"class="band""#).count(), 1);
        assert!(p.contains(">left out<"));
    }

    #[test]
    fn an_equal_curve_says_so_and_a_different_one_does_not() {
        let a = vec![(0.0, 1.0), (1.0, 2.0)];
        let b = vec![(0.0, 1.0), (1.0, 2.0 + 1e-12)];
        let c = vec![(0.0, 1.0), (1.0, 2.1)];
        let p = Plot {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            x_ticks: vec![],
            x_tick_labels: Vec::new(),
            series: vec![series("a", a), series("b", b), series("c", c)],
            bands: vec![],
        }
        .render();
        assert!(p.contains(">b (on top of a)<"));
        assert!(p.contains(">c<"));
    }
}

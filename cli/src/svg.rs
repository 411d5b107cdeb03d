//! A small, dependency-free SVG line plot: enough for the thesis figures (3.3.3, 4.3.4).

use std::fmt::Write;

pub struct Series {
    pub label: String,
    pub color: &'static str,
    pub dashed: bool,
    pub points: Vec<(f64, f64)>,
    /// Points to ring (e.g. postures where a tendon is slack).
    pub markers: Vec<(f64, f64)>,
}

pub struct Plot {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub x_ticks: Vec<f64>,
    pub series: Vec<Series>,
    /// Upper end of the y axis; points above it are drawn on the top edge and counted
    /// in a note (the thesis PDM code has near-singular postures with huge forces).
    pub y_clip: Option<f64>,
}

/// MATLAB's default line colours, as in the thesis figures.
pub const COLORS: [&str; 4] = ["#0072BD", "#D95319", "#EDB120", "#7E2F8E"];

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

impl Plot {
    pub fn render(&self) -> String {
        let longest = self
            .series
            .iter()
            .map(|s| s.label.chars().count())
            .max()
            .unwrap_or(10) as f64;
        let (ml, mr, mt, mb) = (80.0, 70.0 + 7.5 * longest.max(16.0), 50.0, 60.0);
        let (w, h) = (570.0 + mr, 500.0);
        let pw = w - ml - mr;
        let ph = h - mt - mb;
        let xs = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.0));
        let ys = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1));
        let (mut x0, mut x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        for &t in &self.x_ticks {
            x0 = x0.min(t);
            x1 = x1.max(t);
        }
        let (ymin, ydata) = ys.fold((0.0f64, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        let ymax = match self.y_clip {
            Some(c) if c < ydata => c,
            _ => ydata,
        };
        let ymax = if ymax > ymin { ymax } else { ymin + 1.0 };
        let clipped: usize = self
            .series
            .iter()
            .map(|s| s.points.iter().filter(|p| p.1 > ymax).count())
            .sum();
        let step = nice_step(ymax - ymin);
        let y0 = (ymin / step).floor() * step;
        let y1 = (ymax / step).ceil() * step;
        let sx = |x: f64| ml + (x - x0) / (x1 - x0) * pw;
        let sy = |y: f64| mt + ph - (y.min(y1) - y0) / (y1 - y0) * ph;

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
        for &t in &self.x_ticks {
            let px = sx(t);
            let _ = writeln!(
                s,
                r##"<line x1="{px:.2}" x2="{px:.2}" y1="{mt}" y2="{}" stroke="#e0e0e0"/>"##,
                mt + ph
            );
            let _ = writeln!(
                s,
                r#"<text x="{px:.2}" y="{}" text-anchor="middle">{}</text>"#,
                mt + ph + 18.0,
                fmt_tick(t)
            );
        }
        let _ = writeln!(
            s,
            r#"<rect x="{ml}" y="{mt}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#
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
        if clipped > 0 {
            let (x, y) = (ml + pw + 15.0, mt + 30.0 + 22.0 * self.series.len() as f64);
            let _ = writeln!(
                s,
                r##"<text x="{x}" y="{y}" font-size="11" fill="#b00000">{clipped} points above the axis,</text>"##
            );
            let _ = writeln!(
                s,
                r##"<text x="{x}" y="{}" font-size="11" fill="#b00000">largest {:.1}</text>"##,
                y + 14.0,
                ydata
            );
        }
        // Curves and legend.
        for (i, ser) in self.series.iter().enumerate() {
            let pts: Vec<String> = ser
                .points
                .iter()
                .map(|&(x, y)| format!("{:.2},{:.2}", sx(x), sy(y)))
                .collect();
            let dash = if ser.dashed {
                r#" stroke-dasharray="6 4""#
            } else {
                ""
            };
            let _ = writeln!(
                s,
                r#"<polyline fill="none" stroke="{}" stroke-width="2"{dash} points="{}"/>"#,
                ser.color,
                pts.join(" ")
            );
            for &(x, y) in &ser.markers {
                let _ = writeln!(
                    s,
                    r#"<circle cx="{:.2}" cy="{:.2}" r="4" fill="none" stroke="{}"/>"#,
                    sx(x),
                    sy(y),
                    ser.color
                );
            }
            let ly = mt + 20.0 + 22.0 * i as f64;
            let lx = ml + pw + 15.0;
            let _ = writeln!(
                s,
                r#"<line x1="{lx}" x2="{}" y1="{ly}" y2="{ly}" stroke="{}" stroke-width="2"{dash}/>"#,
                lx + 28.0,
                ser.color
            );
            let _ = writeln!(
                s,
                r#"<text x="{}" y="{}">{}</text>"#,
                lx + 34.0,
                ly + 4.0,
                escape(&ser.label)
            );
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

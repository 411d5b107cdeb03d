//! Helpers shared by the cross-check tests: the outside tools they need ([`need`]),
//! deterministic random inputs, GNU Octave and Python as independent references, CSV
//! reading and tolerance checks.
//!
//! A test that needs an outside tool asks [`need`] first. Under `tests/run_all.sh`, which
//! installs every tool and sets `TENDON_REQUIRE_TOOLS=1`, a missing tool fails the test with
//! the install command; under a plain `cargo test` on a machine without it, the test says
//! on stderr that it is skipped and why, and passes.
#![allow(clippy::neg_cmp_op_on_partial_ord)] // `!(x > limit)` also refuses NaN, on purpose

use std::path::{Path, PathBuf};
use std::process::Command;

/// An outside program a test runs as its reference or its toolchain.
#[derive(Clone, Copy, Debug)]
pub enum Tool {
    /// GNU Octave (`octave-cli`), running the seed's appendix code.
    Octave,
    /// The project's Python venv (`.venv`, made by `tests/run_all.sh`) with these modules.
    Python(&'static [&'static str]),
    /// gcc, g++, cmake, pkg-config and valgrind: the C and C++ examples as a C user builds them.
    CToolchain,
    /// `qemu-system-arm`, `arm-none-eabi-gcc` with newlib, make and cmake, and the
    /// `thumbv7em-none-eabihf` and `thumbv6m-none-eabi` Rust targets: the Cortex-M firmware.
    Qemu,
    /// The FMU's other platforms: cargo-zigbuild with zig (PyPI `cargo-zigbuild`,
    /// `ziglang`, in the venv) and the Rust targets to build them, and to run them the
    /// aarch64 and mingw-w64 C compilers, `qemu-aarch64` (qemu-user) and Wine.
    CrossFmu,
}

/// The Rust targets `cargo xtask fmu` builds the FMU's binaries for.
pub const FMU_TARGETS: [&str; 5] = [
    "x86_64-unknown-linux-gnu",
    "aarch64-unknown-linux-gnu",
    "x86_64-pc-windows-gnu",
    "x86_64-apple-darwin",
    "aarch64-apple-darwin",
];

impl Tool {
    fn present(self) -> bool {
        let runs = |program: &str, args: &[&str]| {
            Command::new(program)
                .args(args)
                .output()
                .is_ok_and(|o| o.status.success())
        };
        match self {
            Tool::Octave => runs("octave-cli", &["--version"]),
            Tool::Python(modules) => {
                let py = root().join(".venv").join("bin").join("python");
                let import = format!("import {}", modules.join(", "));
                py.exists() && runs(py.to_str().unwrap_or(""), &["-c", &import])
            }
            Tool::CToolchain => ["gcc", "g++", "cmake", "pkg-config", "valgrind"]
                .iter()
                .all(|p| runs(p, &["--version"])),
            Tool::Qemu => {
                // The Cortex-M4F and Cortex-M0 targets, QEMU, the Arm C toolchain, and make
                // and cmake (the C firmware is built both ways).
                let targets = Command::new("rustup")
                    .args(["target", "list", "--installed"])
                    .output()
                    .is_ok_and(|o| {
                        let installed = String::from_utf8_lossy(&o.stdout);
                        installed.contains("thumbv7em-none-eabihf")
                            && installed.contains("thumbv6m-none-eabi")
                    });
                targets
                    && ["qemu-system-arm", "arm-none-eabi-gcc", "make", "cmake"]
                        .iter()
                        .all(|p| runs(p, &["--version"]))
            }
            Tool::CrossFmu => {
                let installed = Command::new("rustup")
                    .args(["target", "list", "--installed"])
                    .output()
                    .map(|o| String::from_utf8_lossy(&o.stdout).into_owned())
                    .unwrap_or_default();
                FMU_TARGETS.iter().all(|t| installed.contains(t))
                    && root().join(".venv/bin/cargo-zigbuild").exists()
                    && ["aarch64-linux-gnu-gcc", "x86_64-w64-mingw32-gcc"]
                        .iter()
                        .all(|p| runs(p, &["--version"]))
                    && runs("qemu-aarch64", &["--version"])
                    && runs("wine", &["--version"])
            }
        }
    }

    fn install(self) -> String {
        match self {
            Tool::Octave => "apt-get install -y octave".into(),
            Tool::Python(modules) => format!(
                "python3 -m venv .venv && .venv/bin/pip install {}",
                modules.join(" ")
            ),
            Tool::CToolchain => "apt-get install -y gcc g++ cmake pkg-config valgrind".into(),
            Tool::Qemu => {
                "apt-get install -y qemu-system-arm gcc-arm-none-eabi libnewlib-arm-none-eabi make cmake; rustup target add thumbv7em-none-eabihf thumbv6m-none-eabi".into()
            }
            Tool::CrossFmu => format!(
                "apt-get install -y gcc-aarch64-linux-gnu libc6-dev-arm64-cross mingw-w64 qemu-user wine64; .venv/bin/python -m pip install cargo-zigbuild ziglang; rustup target add {}",
                FMU_TARGETS.join(" ")
            ),
        }
    }
}

/// Whether `test` can run: `true` when `tool` is here. Without it: under
/// `tests/run_all.sh` (`TENDON_REQUIRE_TOOLS=1`) the test fails, naming the install
/// command; otherwise it prints that it is skipped and why, and the caller returns.
pub fn need(tool: Tool, test: &str) -> bool {
    if tool.present() {
        return true;
    }
    let why = format!("{test} needs {tool:?}, which is not installed (`{}`; tests/run_all.sh installs everything)", tool.install());
    if std::env::var_os("TENDON_REQUIRE_TOOLS").is_some() {
        panic!("{why}");
    }
    // Straight to the stream, past the test harness's capture, so a passing run shows it.
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "skipped: {why}");
    false
}

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

/// Runs `cmd` to success and returns its standard output; a failure shows its status and
/// both outputs.
pub fn run(cmd: &mut Command) -> String {
    let o = cmd.output().unwrap_or_else(|e| panic!("{cmd:?}: {e}"));
    assert!(
        o.status.success(),
        "{cmd:?} failed ({}): {}{}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap_or_default()
}

/// A fresh scratch directory under `target/crosscheck/<name>`.
pub fn scratch(name: &str) -> PathBuf {
    let d = root().join("target").join("crosscheck").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// xorshift64*: deterministic pseudo-random numbers, no crate needed.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// A random muscle table `(toe1_angle_deg, torque)`: 2–14 rows, strictly increasing
/// angles that may or may not cover −30…60 (so end cubics get extrapolated), torques
/// that are non-monotone, sometimes flat (zero PCHIP slopes) and sometimes negative.
pub fn random_table(rng: &mut Rng) -> Vec<(f64, f64)> {
    let n = 2 + rng.below(13);
    let lo = rng.range(-45.0, -20.0);
    let hi = rng.range(45.0, 75.0);
    let mut angles: Vec<f64> = (0..n).map(|_| rng.range(lo, hi)).collect();
    angles.sort_by(|a, b| a.partial_cmp(b).unwrap());
    angles.dedup();
    for i in 1..angles.len() {
        if angles[i] - angles[i - 1] < 0.5 {
            angles[i] = angles[i - 1] + 0.5;
        }
    }
    let mut out = Vec::new();
    let mut prev = rng.range(10.0, 120.0);
    for (i, &a) in angles.iter().enumerate() {
        let t = match rng.below(6) {
            0 if i > 0 => prev,         // flat segment
            1 => rng.range(-20.0, 5.0), // dips below zero
            _ => rng.range(5.0, 150.0),
        };
        out.push((a, t));
        prev = t;
    }
    out
}

/// Writes a table in the `--muscle-csv` format.
pub fn write_table(path: &Path, rows: &[(f64, f64)]) {
    let mut s = String::from("toe1_angle_deg,torque\n");
    for (a, t) in rows {
        s.push_str(&format!("{a:?},{t:?}\n"));
    }
    std::fs::write(path, s).unwrap();
}

/// Runs `octave-cli` on a script of `tests/octave/` with arguments.
pub fn octave(script: &str, args: &[&str]) {
    let path = root().join("tests").join("octave").join(script);
    let out = Command::new("octave-cli")
        .arg("--no-gui")
        .arg("--quiet")
        .arg(&path)
        .args(args)
        .output();
    match out {
        Err(e) => panic!("cannot run octave-cli ({e}); install it with `apt-get install -y octave` (tests/run_all.sh does)"),
        Ok(o) if !o.status.success() => panic!(
            "octave-cli {} {:?} failed: {}\n{}",
            path.display(),
            args,
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        ),
        Ok(_) => {}
    }
}

/// A numeric CSV with one header line.
pub fn read_csv(path: &Path) -> (String, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines.next().unwrap_or_default().to_string();
    let rows = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            l.split(',')
                .map(|v| {
                    v.trim()
                        .parse::<f64>()
                        .unwrap_or_else(|_| panic!("{}: bad number {v:?}", path.display()))
                })
                .collect()
        })
        .collect();
    (header, rows)
}

/// Largest relative difference `|a − b| / max(|b|, floor)` over two equal-shaped tables,
/// with `floor = 1e-3 · max |b|` of each column (so an exact zero in the reference does
/// not make the ratio meaningless); returns (max ratio, row, column).
pub fn max_rel_diff(ours: &[Vec<f64>], reference: &[Vec<f64>]) -> (f64, usize, usize) {
    assert_eq!(ours.len(), reference.len(), "row count differs");
    let cols = reference.first().map_or(0, |r| r.len());
    let mut worst = (0.0, 0, 0);
    for c in 0..cols {
        let colmax = reference.iter().map(|r| r[c].abs()).fold(0.0, f64::max);
        let floor = (1e-3 * colmax).max(f64::MIN_POSITIVE);
        for (i, (a, b)) in ours.iter().zip(reference).enumerate() {
            assert_eq!(a.len(), b.len(), "row {i}: column count differs");
            let d = (a[c] - b[c]).abs() / b[c].abs().max(floor);
            if !(d <= worst.0) {
                worst = (d, i, c);
            }
        }
    }
    worst
}

/// The project's Python (a venv with numpy and scipy, made by `tests/run_all.sh`).
pub fn python(script: &str, args: &[&str]) {
    let py = root().join(".venv").join("bin").join("python");
    let path = root().join("tests").join("python").join(script);
    let out = Command::new(&py).arg(&path).args(args).output();
    match out {
        Err(e) => panic!("cannot run {} ({e}); create it with `python3 -m venv .venv && .venv/bin/pip install numpy scipy` (tests/run_all.sh does)", py.display()),
        Ok(o) if !o.status.success() => panic!("{} {:?} failed: {}", path.display(), args, String::from_utf8_lossy(&o.stderr)),
        Ok(_) => {}
    }
}

/// A random, well-posed tendon network as a model file: 3–5 anchors on a circle of
/// radius 5, 1–6 free nodes inside, each tied to three others by tendons (a few struts),
/// mostly pre-tensioned (slack length 70–97% of the distance, some initially slack at
/// 100–110%), stiffness 100–5000, random loads on the free nodes.
pub fn random_network_toml(rng: &mut Rng, struts: bool) -> String {
    random_network_toml_with(rng, struts, &NetworkShape::default())
}

/// Ranges for [`random_network_toml_with`].
pub struct NetworkShape {
    pub max_free: usize,
    pub stiffness: (f64, f64),
    pub load: f64,
    /// Slack length / initial distance of the initially slack elements.
    pub slack_ratio: (f64, f64),
}

impl Default for NetworkShape {
    fn default() -> Self {
        NetworkShape {
            max_free: 6,
            stiffness: (100.0, 5000.0),
            load: 150.0,
            slack_ratio: (1.0, 1.1),
        }
    }
}

/// As [`random_network_toml`], with the ranges of `shape`.
pub fn random_network_toml_with(rng: &mut Rng, struts: bool, shape: &NetworkShape) -> String {
    let anchors = 3 + rng.below(3);
    let free = 1 + rng.below(shape.max_free);
    let mut pts = Vec::new();
    for i in 0..anchors {
        let a = std::f64::consts::TAU * (i as f64 + rng.range(-0.2, 0.2)) / anchors as f64;
        pts.push((5.0 * a.cos(), 5.0 * a.sin(), true));
    }
    for _ in 0..free {
        let (r, a) = (rng.range(0.0, 3.0), rng.range(0.0, std::f64::consts::TAU));
        pts.push((r * a.cos(), r * a.sin(), false));
    }
    let mut s = String::new();
    for (i, (x, y, fixed)) in pts.iter().enumerate() {
        s += &format!("[[node]]\nid = \"n{i}\"\nx = {x:?}\ny = {y:?}\nfixed = {fixed}\n\n");
    }
    let mut pairs: Vec<(usize, usize)> = Vec::new();
    for f in anchors..anchors + free {
        let mut tries = 0;
        let mut made = 0;
        while made < 3 && tries < 100 {
            tries += 1;
            let o = rng.below(pts.len());
            let key = (f.min(o), f.max(o));
            if o == f || pairs.contains(&key) {
                continue;
            }
            pairs.push(key);
            made += 1;
        }
    }
    for (e, (a, b)) in pairs.iter().enumerate() {
        let d = ((pts[*a].0 - pts[*b].0).powi(2) + (pts[*a].1 - pts[*b].1).powi(2)).sqrt();
        let strut = struts && rng.below(6) == 0;
        let ratio = if !strut && rng.below(5) == 0 {
            rng.range(shape.slack_ratio.0, shape.slack_ratio.1)
        } else {
            rng.range(0.7, 0.97)
        };
        let kind = if strut { "strut" } else { "tendon" };
        let k = rng.range(shape.stiffness.0, shape.stiffness.1);
        s += &format!(
            "[[element]]\nid = \"e{e}\"\nfrom = \"n{a}\"\nto = \"n{b}\"\nkind = \"{kind}\"\nstiffness = {k:?}\nslack_length = {:?}\n\n",
            d * ratio
        );
    }
    for f in anchors..anchors + free {
        s += &format!(
            "[[load]]\nnode = \"n{f}\"\nfx = {:?}\nfy = {:?}\n\n",
            rng.range(-shape.load, shape.load),
            rng.range(-shape.load, shape.load)
        );
    }
    s
}

/// What an SVG figure of the `tendon` CLI draws, read back from its classed elements (the
/// plotter's contract, `cli/src/svg.rs`): its frame, each series' drawn points, its legend.
#[derive(Debug)]
pub struct Figure {
    /// `x, y, width, height` of the axes' frame.
    pub frame: [f64; 4],
    /// Per series index: the points of its curves, in drawing coordinates.
    pub curves: std::collections::BTreeMap<usize, Vec<(f64, f64)>>,
    /// Per series index: the number of unbroken curve pieces.
    pub pieces: std::collections::BTreeMap<usize, usize>,
    /// Per series index: the centres of its symbols.
    pub symbols: std::collections::BTreeMap<usize, Vec<(f64, f64)>>,
    /// Per series index: its legend text.
    pub legend: std::collections::BTreeMap<usize, String>,
    /// Legend texts that are no series (marks and shaded bands).
    pub keys: Vec<String>,
    /// The number of shaded bands.
    pub bands: usize,
    /// The leftmost x of a legend text.
    pub legend_x: f64,
    /// Every text in the figure.
    pub texts: Vec<String>,
}

fn attr<'a>(element: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let start = element.find(&key)? + key.len();
    Some(&element[start..start + element[start..].find('"')?])
}

/// Reads a figure, panicking (a failed test) on one the contract does not describe.
pub fn read_figure(svg: &str) -> Figure {
    let mut f = Figure {
        frame: [0.0; 4],
        curves: Default::default(),
        pieces: Default::default(),
        symbols: Default::default(),
        legend: Default::default(),
        keys: Vec::new(),
        bands: 0,
        legend_x: f64::INFINITY,
        texts: Vec::new(),
    };
    let num = |e: &str, n: &str| -> f64 { attr(e, n).unwrap().parse().unwrap() };
    for line in svg.lines() {
        let class = attr(line, "class");
        let series = || -> usize { attr(line, "data-series").unwrap().parse().unwrap() };
        if let Some(t) = line.find('>').and_then(|a| {
            line[a + 1..].find("</text>").map(|b| {
                line[a + 1..a + 1 + b]
                    .replace("&lt;", "<")
                    .replace("&gt;", ">")
                    .replace("&amp;", "&")
            })
        }) {
            if line.starts_with("<text") {
                f.texts.push(t.clone());
                if class == Some("legend") {
                    f.legend_x = f.legend_x.min(num(line, "x"));
                    match attr(line, "data-series") {
                        Some(_) => assert!(
                            f.legend.insert(series(), t).is_none(),
                            "two legend entries: {line}"
                        ),
                        None => f.keys.push(t),
                    }
                }
            }
        }
        match class {
            Some("frame") => {
                f.frame = [
                    num(line, "x"),
                    num(line, "y"),
                    num(line, "width"),
                    num(line, "height"),
                ]
            }
            Some("band") => f.bands += 1,
            Some("symbol") => {
                let (x, y) = attr(line, "data-at").unwrap().split_once(',').unwrap();
                let at = (x.parse().unwrap(), y.parse().unwrap());
                f.symbols.entry(series()).or_default().push(at);
            }
            Some("curve") => {
                let pts = attr(line, "points").unwrap().split(' ').map(|p| {
                    let (x, y) = p.split_once(',').unwrap();
                    (x.parse().unwrap(), y.parse().unwrap())
                });
                f.curves.entry(series()).or_default().extend(pts);
                *f.pieces.entry(series()).or_default() += 1;
            }
            _ => {}
        }
    }
    f
}

impl Figure {
    /// Asserts what every figure must hold: each series drawn has one legend entry (and
    /// each legend entry a series drawn), distinct legend texts, a legend outside the
    /// frame (so it covers no data), no curve point outside the frame, and every series
    /// with a symbol at a place no other series has one (so a curve drawn over another
    /// still shows).
    pub fn check(&self, what: &str) {
        self.check_layout(what);
        self.check_symbols(what);
    }

    /// [`Figure::check`] without the symbols' test: for a figure whose curves are meant to
    /// lie on its points (a fit on its measurements).
    pub fn check_layout(&self, what: &str) {
        let mut drawn: Vec<usize> = self
            .curves
            .keys()
            .chain(self.symbols.keys())
            .copied()
            .collect();
        drawn.sort_unstable();
        drawn.dedup();
        let listed: Vec<usize> = self.legend.keys().copied().collect();
        assert_eq!(
            drawn, listed,
            "{what}: series drawn vs listed in the legend"
        );
        let mut texts: Vec<&String> = self.legend.values().chain(&self.keys).collect();
        texts.sort();
        texts.dedup();
        assert_eq!(
            texts.len(),
            self.legend.len() + self.keys.len(),
            "{what}: legend texts repeat"
        );
        let [x, y, w, h] = self.frame;
        assert!(w > 0.0 && h > 0.0, "{what}: no frame");
        assert!(
            self.legend_x > x + w,
            "{what}: the legend is inside the frame"
        );
        for (s, pts) in &self.curves {
            for &(px, py) in pts {
                assert!(
                    px >= x - 0.01 && px <= x + w + 0.01 && py >= y - 0.01 && py <= y + h + 0.01,
                    "{what}: series {s} ({}) has a point ({px}, {py}) outside the frame {:?}",
                    self.legend[s],
                    self.frame
                );
            }
        }
        for (s, at) in &self.symbols {
            for &(px, py) in at {
                // A symbol or mark, 6 px at most, whole inside the frame.
                assert!(
                    px >= x + 6.0 && px <= x + w - 6.0 && py >= y + 6.0 && py <= y + h - 6.0,
                    "{what}: series {s} ({}) has a symbol at ({px}, {py}) on the frame {:?}",
                    self.legend[s],
                    self.frame
                );
            }
        }
        assert!(
            self.curves.keys().all(|s| self.symbols.contains_key(s)),
            "{what}: a symbol on every curve"
        );
    }

    /// Asserts that every series shows a symbol at a place no other series has one.
    fn check_symbols(&self, what: &str) {
        for (s, mine) in &self.symbols {
            let others: Vec<&(f64, f64)> = self
                .symbols
                .iter()
                .filter(|(o, _)| *o != s)
                .flat_map(|(_, v)| v)
                .collect();
            let near = |a: &(f64, f64), b: &&(f64, f64)| (a.0 - b.0).hypot(a.1 - b.1) < 4.0;
            assert!(
                mine.iter().any(|p| !others.iter().any(|o| near(p, o))),
                "{what}: every symbol of series {s} ({}) lies on another series' symbol",
                self.legend[s]
            );
        }
    }

    /// The number of curve points drawn, over all series.
    pub fn points(&self) -> usize {
        self.curves.values().map(Vec::len).sum()
    }
}

#!/usr/bin/env bash
# All tests, on a fresh machine: installs what they need, then builds and runs them.
#   - GNU Octave (Debian `octave`): the independent reference running the seed's appendix code
#   - a Python venv with numpy and scipy (the independent solver for `tendon solve`) and
#     opensim (PyPI; OpenSim 4.x itself, the reference for the Thelen 2003 muscle) and
#     fmpy (PyPI; the independent FMI importer and validator for the FMUs), matplotlib (the
#     figures) and dask.distributed (the population study's cluster)
#   - libclang (Debian `libclang-dev`): the `fmi` crate (rust-fmi), the Rust FMU importer
#     the FMU tests use, generates its bindings with it
#   - cmake, pkg-config, valgrind (Debian): the C/C++ examples are built the ways a C user
#     would and run under valgrind; cbindgen (crates.io): the committed header is checked
#   - qemu-system-arm, gcc-arm-none-eabi, libnewlib-arm-none-eabi (Debian): the Rust and C
#     firmware run under QEMU (mps2-an386, Cortex-M4F)
#   - the thumbv7em-none-eabihf and thumbv6m-none-eabi targets: the core and the C ABI
#     build for a Cortex-M4F and a Cortex-M0
#   - the FMU's platforms: cargo-zigbuild and ziglang (PyPI, in the venv) with the Rust
#     targets for x86-64 and aarch64 Linux (glibc 2.17), Windows and macOS; to run them,
#     gcc-aarch64-linux-gnu with qemu-user, and mingw-w64 with wine64 (Debian)
#   - rustfmt and clippy, and the Rust versions the manifests declare (rustup toolchains):
#     formatting, lints and the minimum versions are checked too
#   - cargo-mutants (crates.io): every mutant of a core line the last commit changed is
#     caught by a test (tests/mutants.sh)
set -euo pipefail
cd "$(dirname "$0")/.."

as_root() { if [ "$(id -u)" = 0 ]; then "$@"; else sudo "$@"; fi; }
if ! command -v octave-cli >/dev/null 2>&1; then
  echo "== installing octave (Debian package)"
  as_root apt-get update -qq
  DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq octave >/dev/null
fi
need=""
ls /usr/lib/llvm-*/lib/libclang.so* >/dev/null 2>&1 || need="$need libclang-dev"
command -v cmake >/dev/null 2>&1 || need="$need cmake"
command -v make >/dev/null 2>&1 || need="$need make"
command -v pkg-config >/dev/null 2>&1 || need="$need pkg-config"
command -v valgrind >/dev/null 2>&1 || need="$need valgrind"
command -v qemu-system-arm >/dev/null 2>&1 || need="$need qemu-system-arm"
command -v arm-none-eabi-gcc >/dev/null 2>&1 || need="$need gcc-arm-none-eabi"
[ -e /usr/lib/arm-none-eabi/newlib/librdimon.a ] || need="$need libnewlib-arm-none-eabi"
command -v aarch64-linux-gnu-gcc >/dev/null 2>&1 || need="$need gcc-aarch64-linux-gnu libc6-dev-arm64-cross"
command -v qemu-aarch64 >/dev/null 2>&1 || need="$need qemu-user"
command -v x86_64-w64-mingw32-gcc >/dev/null 2>&1 || need="$need mingw-w64"
command -v wine >/dev/null 2>&1 || need="$need wine64"
if [ -n "$need" ]; then
  echo "== installing Debian packages:$need"
  as_root apt-get update -qq
  DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq $need >/dev/null
fi
if ! command -v cbindgen >/dev/null 2>&1; then
  echo "== installing cbindgen (crates.io), for the C header check"
  cargo install --locked --quiet cbindgen
fi
if [ ! -x .venv/bin/python ] || ! .venv/bin/python -c 'import numpy, scipy, opensim, fmpy, matplotlib, distributed, ziglang' 2>/dev/null || [ ! -x .venv/bin/cargo-zigbuild ]; then
  echo "== python venv (numpy, scipy: energy-minimisation reference; opensim: Thelen 2003 reference)"
  python3 -m venv .venv || { as_root apt-get install -y -qq python3-venv >/dev/null && python3 -m venv .venv; }
  .venv/bin/python -m pip install -q --upgrade pip
  .venv/bin/python -m pip install -q numpy scipy opensim fmpy matplotlib "dask[distributed]" cargo-zigbuild ziglang
  .venv/bin/python -c 'import numpy, scipy, opensim, fmpy; print("opensim", opensim.GetVersion(), "fmpy", fmpy.__version__)'
fi
echo "== rust targets (Cortex-M; the FMU's platforms)"
rustup target add thumbv7em-none-eabihf thumbv6m-none-eabi
rustup target add x86_64-unknown-linux-gnu aarch64-unknown-linux-gnu x86_64-pc-windows-gnu x86_64-apple-darwin aarch64-apple-darwin

echo "== formatting (rustfmt) and lints (clippy, every warning an error)"
rustup component add rustfmt clippy
cargo fmt --all --check
(cd fuzz && cargo fmt --check)
(cd examples/firmware-cortex-m/rust && cargo fmt --check)
cargo clippy --workspace --all-targets --locked -- -D warnings
echo "== API documentation (rustdoc, missing docs and broken links are errors)"
RUSTDOCFLAGS="-D warnings" cargo doc --no-deps --locked -p tendon-core -p tendon-model -p tendon-builtin -p tendon-capi -p tendon-fit
echo "== the documented Rust versions: libraries and CLI (Cargo.toml), tools (xtask/Cargo.toml)"
msrv=$(sed -n 's/^rust-version = "\(.*\)"/\1/p' Cargo.toml)
tools=$(sed -n 's/^rust-version = "\(.*\)"/\1/p' xtask/Cargo.toml)
rustup toolchain install "$msrv" "$tools" --profile minimal
cargo +"$msrv" check --locked -p tendon-core -p tendon-model -p tendon-builtin -p tendon-capi -p tendon-fmu -p tendon-bench -p tendon-cli -p tendon-python -p tendon-fit
cargo +"$tools" check --locked --workspace --all-targets
echo "== build"
cargo build --workspace --all-targets --locked
echo "== FMUs (FMI 2.0 and 3.0 co-simulation; Linux x86-64 and aarch64, Windows, macOS)"
cargo xtask fmu --platforms all
echo "== C header up to date with cbindgen"
cargo xtask header --check
echo "== tests (unit, Octave cross-checks, CLI end-to-end); a missing outside tool fails here"
export TENDON_REQUIRE_TOOLS=1
cargo test --workspace --locked
echo "== mutation testing of the core lines the last commit changed (cargo-mutants, at most 48 mutants)"
command -v cargo-mutants >/dev/null 2>&1 || cargo install --locked --quiet cargo-mutants
bash tests/mutants.sh
echo "== Python example with the FMU (fmpy posture sweep), checked"
MPLBACKEND=Agg .venv/bin/python examples/python/posture_sweep.py --check
echo "== Python module (import tendon): installed with pip from ./python, its tests against the CLI"
cargo build --release --locked -p tendon-cli
.venv/bin/python -m pip install -q ./python
TENDON_BIN=target/release/tendon .venv/bin/python -m unittest discover -s python/tests
MPLBACKEND=Agg .venv/bin/python examples/python/slack_length_study.py --out target/slack_study.csv --plot target/slack_study.png --check
echo "== OpenSim closed loop through the FMU and through the module, checked against each other"
.venv/bin/python examples/python/opensim_pipeline.py --out target/opensim_pipeline.csv --check
echo "== population study on a dask.distributed LocalCluster, checked against a serial run"
.venv/bin/python examples/python/population_study.py --out target/population.csv --check
echo "== the fitting examples (hidden values recovered within their standard errors)"
.venv/bin/python examples/python/fit_examples.py --check
echo "== fuzz targets: the regression inputs, then 60 s each from the committed corpus (FUZZING.md)"
command -v cargo-fuzz >/dev/null 2>&1 || cargo install --locked --quiet cargo-fuzz
export RUSTC_BOOTSTRAP=1  # cargo fuzz's sanitizer flags on the stable toolchain
for t in model_file solver capi fmu calibration; do
  mkdir -p "target/fuzz-corpus/$t"
  cp -r "fuzz/seeds/$t/." "target/fuzz-corpus/$t/" 2>/dev/null || true
  if [ -d "fuzz/regressions/$t" ]; then
    (cd fuzz && cargo fuzz run -O "$t" "regressions/$t"/* -- -runs=1 >/dev/null)
  fi
  (cd fuzz && cargo fuzz run -O "$t" "../target/fuzz-corpus/$t" -- -max_total_time=60 -print_final_stats=1 2>&1 | grep -E "^(Done|stat::number_of_executed_units)|ERROR|panicked" )
done
unset RUSTC_BOOTSTRAP
echo "== f32 with the micromath feature"
cargo test --locked -p tendon-crosscheck --features micromath --test f32_vs_f64
echo "== the C ABI in single precision at both capacities (the small one is the firmware's), on the host"
cargo test --locked -p tendon-capi --no-default-features --features std,single
cargo test --locked -p tendon-capi --no-default-features --features std,single,small
echo "== embedded build of the core (no_std, no allocator)"
cargo xtask embedded

// The stimulation schedule both firmware examples and the host reference run (included
// with `include!`, so there is one definition): a 50 Hz stimulator's control period,
// amplitude ramping 0 → 6 mA over 0.3 s then held (300 µs, 40 Hz), the index MCP flexing
// and extending (0.3 rad · sin 6t), the middle MCP held at 0. The C firmware writes the
// same numbers in C.

/// 20 ms: a 50 Hz stimulator's control period.
pub const DT: f32 = 0.02;
pub const STEPS: usize = 25;

/// (amplitude mA, pulse width µs, frequency Hz, index MCP angle rad) for step `k`.
pub fn schedule(k: usize) -> (f32, f32, f32, f32) {
    let t = k as f32 * DT;
    let amplitude = if t < 0.3 { 20.0 * t } else { 6.0 };
    (amplitude, 300.0, 40.0, 0.3 * tendon_core::Real::sin(6.0 * t))
}

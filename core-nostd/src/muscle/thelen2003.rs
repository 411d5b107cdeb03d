//! The Thelen 2003 Hill-type muscle as OpenSim 4.6's `Thelen2003Muscle` computes it
//! (opensim-core `OpenSim/Actuators/Thelen2003Muscle.cpp`; defaults read from the
//! `opensim` 4.6 Python package, which the tests compare against):
//!
//! - active force–length `f_al(l̃) = exp(−(l̃ − 1)²/γ)`, `γ = KshapeActive = 0.45`;
//! - passive force–length `f_pe(l̃) = (exp(k_pe(l̃ − 1)/ε₀ᵐ) − 1)/(exp(k_pe) − 1)` for
//!   `l̃ > 1`, else 0; `k_pe = KshapePassive = 5`, `ε₀ᵐ = FmaxMuscleStrain = 0.6`;
//! - tendon force–strain with an exponential toe region: `k_toe = 3`, `F_toe = 0.33`,
//!   `ε_toe = 99ε₀e³/(166e³ − 67)`, `k_lin = 0.67/(ε₀ − ε_toe)`,
//!   `ε₀ = FmaxTendonStrain = 0.04`; `f_se = F_toe/(e^{k_toe} − 1)·(e^{k_toe ε/ε_toe} − 1)`
//!   in the toe, `k_lin(ε − ε_toe) + F_toe` beyond;
//! - fixed-width pennation `l_m sin φ = l_opt sin φ_opt`, φ at most `acos(0.1)`.
//!
//! Statics (isometric, fiber velocity 0, so `f_v = 1`): the tendon force equals the
//! fiber force along the tendon, `F_max f_se(l_t/l_s − 1) = F_max (a f_al + f_pe) cos φ`,
//! with `l_mt = l_t + l_m cos φ`. [`Thelen2003::equilibrium`] solves this for the fiber
//! length (safeguarded Newton), as OpenSim's `computeEquilibrium` does. The muscle–
//! tendon unit is then a nonlinear spring with force `F(l_mt)`, stiffness
//! `1/(1/k_t + 1/k_m)` and potential energy (tendon + passive + active work, the last via
//! `∫f_al = √(πγ)/2·erf((l̃ − 1)/√γ)`), which is what the network solver needs.

use crate::error::Error;
use crate::error::{finite, positive};
use crate::muscle::force_velocity::ForceVelocity;
use crate::real::Real;

/// Parameters of one Thelen 2003 muscle–tendon unit (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Thelen2003<T> {
    /// Maximum isometric force, N.
    pub max_isometric_force: T,
    /// Optimal fiber length (the network's length unit).
    pub optimal_fiber_length: T,
    /// Tendon slack length (same unit).
    pub tendon_slack_length: T,
    /// Pennation angle at the optimal fiber length, rad.
    pub pennation_angle_at_optimal: T,
    /// Tendon strain at the maximum isometric force (0.04).
    pub fmax_tendon_strain: T,
    /// Passive fiber strain at the maximum isometric force (0.6).
    pub fmax_muscle_strain: T,
    /// Width of the active force–length Gaussian (0.45).
    pub kshape_active: T,
    /// Exponential shape of the passive force–length curve (4).
    pub kshape_passive: T,
    /// Largest pennation angle the fiber may reach, rad (acos 0.1).
    pub maximum_pennation_angle: T,
    /// Force–velocity relation (`Af`, `Flen`, `fv_linear_extrap_threshold`).
    pub force_velocity: ForceVelocity<T>,
    /// `max_contraction_velocity`, in optimal fiber lengths per second (OpenSim: 10).
    pub max_contraction_velocity: T,
}

/// How many numbers [`Thelen2003::constants`] gives.
pub const THELEN_CONSTANTS: usize = 13;

impl<T: Copy> Thelen2003<T> {
    /// Every constant of the unit, in field order: what a checksum or fingerprint of the
    /// model hashes. Destructured without `..`, so a field added to the struct does not
    /// compile here until it is listed.
    pub fn constants(&self) -> [T; THELEN_CONSTANTS] {
        let Thelen2003 {
            max_isometric_force,
            optimal_fiber_length,
            tendon_slack_length,
            pennation_angle_at_optimal,
            fmax_tendon_strain,
            fmax_muscle_strain,
            kshape_active,
            kshape_passive,
            maximum_pennation_angle,
            force_velocity:
                ForceVelocity {
                    af,
                    flen,
                    linear_extrapolation_threshold,
                },
            max_contraction_velocity,
        } = *self;
        [
            max_isometric_force,
            optimal_fiber_length,
            tendon_slack_length,
            pennation_angle_at_optimal,
            fmax_tendon_strain,
            fmax_muscle_strain,
            kshape_active,
            kshape_passive,
            maximum_pennation_angle,
            af,
            flen,
            linear_extrapolation_threshold,
            max_contraction_velocity,
        ]
    }
}

/// The state of the fiber and tendon at an isometric equilibrium.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MuscleState<T> {
    /// Fiber length.
    pub fiber_length: T,
    /// Pennation angle, rad.
    pub pennation_angle: T,
    /// Tendon length.
    pub tendon_length: T,
    /// Tendon force = muscle–tendon force (N).
    pub force: T,
    /// `dF/dl_mt` (N/m), the series combination of tendon and fiber stiffness.
    pub stiffness: T,
    /// Potential energy of the unit at this length and activation (J, up to a constant).
    pub energy: T,
    /// Newton/bisection iterations of the fiber-length solve.
    pub iterations: usize,
}

/// How the fiber moves during the solve that uses this state. `repr(u8)`: an explicit tag
/// (see `network::Law`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(u8)]
pub enum FiberMotion<T> {
    /// Isometric (statics): fiber velocity 0, `f_v = 1`.
    Isometric,
    /// An implicit step of the fiber: its velocity at the end of the step is
    /// `(l_m − anchor_length)/step`, and the active force is scaled by `f_v` at that
    /// velocity. Backward Euler is the anchor at the previous length and the step `dt`;
    /// BDF2 is the same form with another anchor and step (`crate::muscle::fiber_step`).
    /// The anchor is where the fiber would be isometric, so `f_v = 1` there.
    Implicit {
        /// Fiber length at which the step's velocity is zero, m.
        anchor_length: T,
        /// The step's time scale, s: the velocity is the length past the anchor over it.
        step: T,
    },
    /// The fiber moving at a given velocity whatever its length: `f_v` is fixed at that
    /// velocity, so the fiber acts as an elastic element with its active force scaled.
    /// The instant response to an input change between steps: the fiber keeps its
    /// velocity and activation, not its length (`Simulator::refresh`).
    Steady {
        /// Fiber velocity, m/s (lengthening positive).
        velocity: T,
    },
}

impl<T: Copy> FiberMotion<T> {
    /// Becomes `new` writing only what `new` holds: the same variant's fields in place, or
    /// another variant built where it lies, so that the bytes a smaller variant leaves
    /// unused keep what they held (a whole value copied there would bring its copy's
    /// padding: `crate::layout`).
    pub(crate) fn assign(&mut self, new: Self) {
        match (self, new) {
            (
                FiberMotion::Implicit {
                    anchor_length,
                    step,
                },
                FiberMotion::Implicit {
                    anchor_length: a,
                    step: s,
                },
            ) => {
                *anchor_length = a;
                *step = s;
            }
            (FiberMotion::Steady { velocity }, FiberMotion::Steady { velocity: v }) => {
                *velocity = v;
            }
            (slot, FiberMotion::Isometric) => *slot = FiberMotion::Isometric,
            (slot, FiberMotion::Steady { velocity }) => *slot = FiberMotion::Steady { velocity },
            (
                slot,
                FiberMotion::Implicit {
                    anchor_length,
                    step,
                },
            ) => {
                *slot = FiberMotion::Implicit {
                    anchor_length,
                    step,
                }
            }
        }
    }
}

/// Tendon curve of Thelen 2003 with its toe region, shared by muscle tendons and by
/// network tendons with `curve = "thelen2003"`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThelenTendon<T> {
    e_toe: T,
    k_lin: T,
    scale_toe: T,
}

const K_TOE: f64 = 3.0;
const F_TOE: f64 = 0.33;
/// `e^K_TOE` written out: the curve is built at every evaluation of a network tendon, and
/// this is the number `exp(3)` gives in both precisions (a test checks it against libm).
const EXP_K_TOE: f64 = 20.085_536_923_187_668;

impl<T: Real> ThelenTendon<T> {
    /// The curve for a tendon reaching the maximum isometric force at `fmax_tendon_strain`.
    pub fn new(fmax_tendon_strain: T) -> Self {
        let e0 = fmax_tendon_strain;
        let t1 = T::from_f64(EXP_K_TOE);
        let e_toe = T::from_f64(99.0) * e0 * t1 / (T::from_f64(166.0) * t1 - T::from_f64(67.0));
        let k_lin = T::from_f64(0.67) / (e0 - e_toe);
        ThelenTendon {
            e_toe,
            k_lin,
            scale_toe: T::from_f64(F_TOE) / (t1 - T::ONE),
        }
    }
    /// Normalised force `f_se` at strain `x`.
    pub fn force(&self, x: T) -> T {
        self.force_and_stiffness(x).0
    }
    /// `d f_se / d strain` beyond the toe region (the largest).
    pub fn linear_stiffness(&self) -> T {
        self.k_lin
    }
    /// `d f_se / d strain`.
    pub fn stiffness(&self, x: T) -> T {
        self.force_and_stiffness(x).1
    }
    /// [`Self::force`] and [`Self::stiffness`] at strain `x` from one exponential (the
    /// toe region's `e^{k x / ε_toe}` is common to both): the fiber's inner solve asks for
    /// both at every iterate.
    pub fn force_and_stiffness(&self, x: T) -> (T, T) {
        if x > self.e_toe {
            (
                self.k_lin * (x - self.e_toe) + T::from_f64(F_TOE),
                self.k_lin,
            )
        } else if x > T::ZERO {
            self.toe(self.toe_exp(x))
        } else {
            (T::ZERO, T::ZERO)
        }
    }
    /// The toe region's exponential `e^{k x / ε_toe}` at strain `x`.
    fn toe_exp(&self, x: T) -> T {
        (T::from_f64(K_TOE) * x / self.e_toe).exp()
    }
    /// The toe region's force and stiffness from its exponential `e` at the strain.
    fn toe(&self, e: T) -> (T, T) {
        (
            self.scale_toe * (e - T::ONE),
            self.scale_toe * (T::from_f64(K_TOE) / self.e_toe) * e,
        )
    }
    /// `∫₀ˣ f_se dε` (normalised energy; multiply by `F_max·l_s`).
    pub fn energy(&self, x: T) -> T {
        self.state(x).2
    }
    /// [`Self::force`], [`Self::stiffness`] and [`Self::energy`] at strain `x`; in the toe
    /// region from one exponential, common to the three.
    pub fn state(&self, x: T) -> (T, T, T) {
        let k = T::from_f64(K_TOE);
        // The toe's energy at `e`, given its exponential `e^{k e / ε_toe}`.
        let toe = |e: T, exp: T| self.scale_toe * (self.e_toe / k * (exp - T::ONE) - e);
        if x > self.e_toe {
            let d = x - self.e_toe;
            let (f, stiffness) = self.force_and_stiffness(x);
            let at_toe = toe(self.e_toe, self.toe_exp(self.e_toe));
            (
                f,
                stiffness,
                at_toe + T::from_f64(0.5) * self.k_lin * d * d + T::from_f64(F_TOE) * d,
            )
        } else if x > T::ZERO {
            let e = self.toe_exp(x);
            let (f, stiffness) = self.toe(e);
            (f, stiffness, toe(x, e))
        } else {
            (T::ZERO, T::ZERO, T::ZERO)
        }
    }
}

impl<T: Real> Thelen2003<T> {
    /// A muscle with OpenSim 4.6's defaults for everything but its four geometric and
    /// force parameters.
    pub fn new(
        max_isometric_force: T,
        optimal_fiber_length: T,
        tendon_slack_length: T,
        pennation_angle_at_optimal: T,
    ) -> Result<Self, Error> {
        let m = Thelen2003 {
            max_isometric_force,
            optimal_fiber_length,
            tendon_slack_length,
            pennation_angle_at_optimal,
            fmax_tendon_strain: T::from_f64(0.04),
            fmax_muscle_strain: T::from_f64(0.6),
            kshape_active: T::from_f64(0.45),
            kshape_passive: T::from_f64(5.0),
            maximum_pennation_angle: T::from_f64(0.1).acos(),
            force_velocity: ForceVelocity::default(),
            max_contraction_velocity: T::from_f64(10.0),
        };
        m.validate()?;
        Ok(m)
    }

    /// Refuses non-finite or non-positive lengths and forces and a pennation outside its range.
    pub fn validate(&self) -> Result<(), Error> {
        let must_be_positive = [
            ("max_isometric_force", self.max_isometric_force),
            ("optimal_fiber_length", self.optimal_fiber_length),
            ("tendon_slack_length", self.tendon_slack_length),
            ("FmaxTendonStrain", self.fmax_tendon_strain),
            ("FmaxMuscleStrain", self.fmax_muscle_strain),
            ("KshapeActive", self.kshape_active),
            ("KshapePassive", self.kshape_passive),
            ("max_contraction_velocity", self.max_contraction_velocity),
        ];
        for (field, v) in must_be_positive {
            positive(field, v)?;
        }
        self.force_velocity.validate()?;
        let p = finite(
            "pennation_angle_at_optimal",
            self.pennation_angle_at_optimal,
        )?;
        if p < T::ZERO || !(p < self.maximum_pennation_angle) {
            return Err(Error::OutOfRange {
                field: "pennation_angle_at_optimal",
                value: p.to_f64(),
                min: 0.0,
                max: self.maximum_pennation_angle.to_f64(),
            });
        }
        Ok(())
    }

    /// Active force–length multiplier at normalised fiber length `l`.
    pub fn active_force_length(&self, l: T) -> T {
        let x = l - T::ONE;
        (-(x * x) / self.kshape_active).exp()
    }
    /// The active force–length multiplier and its slope at `l`, from one exponential.
    fn active_force_length_and_slope(&self, l: T) -> (T, T) {
        let x = l - T::ONE;
        let f = (-(x * x) / self.kshape_active).exp();
        (f, -T::from_f64(2.0) * x / self.kshape_active * f)
    }
    /// Passive force–length multiplier.
    pub fn passive_force_length(&self, l: T) -> T {
        self.passive_force_length_and_slope(l).0
    }
    /// The passive force–length multiplier and its slope at `l`: two exponentials (the
    /// curve's and its normalising constant's), where the two separately took four.
    fn passive_force_length_and_slope(&self, l: T) -> (T, T) {
        if l > T::ONE {
            let e = (self.kshape_passive * (l - T::ONE) / self.fmax_muscle_strain).exp();
            let norm = self.kshape_passive.exp() - T::ONE;
            (
                (e - T::ONE) / norm,
                self.kshape_passive / self.fmax_muscle_strain * e / norm,
            )
        } else {
            (T::ZERO, T::ZERO)
        }
    }
    fn passive_energy(&self, l: T) -> T {
        if l > T::ONE {
            let k = self.kshape_passive;
            let e0 = self.fmax_muscle_strain;
            (e0 / k * ((k * (l - T::ONE) / e0).exp() - T::ONE) - (l - T::ONE)) / (k.exp() - T::ONE)
        } else {
            T::ZERO
        }
    }
    /// `∫₀ˡ f_al`: zero at zero length, so a unit that goes slack loses its energy
    /// continuously.
    fn active_energy(&self, l: T) -> T {
        let g = self.kshape_active;
        let r = g.sqrt();
        (T::PI * g).sqrt() / T::from_f64(2.0) * (((l - T::ONE) / r).erf() - (-T::ONE / r).erf())
    }

    /// Fiber force along the fiber `F_m = F_max (a f_al f_v + f_pe)` at fiber length
    /// `lm`, its derivative `dF_m/dl_m`, and `∫F_m dl_m` (the fiber's share of the
    /// element's energy: its derivative along the element is the element force, see
    /// [`Self::equilibrium`]). With motion, `f_v` is evaluated at the backward-Euler
    /// velocity; the extra work `∫ F_max a f_al (f_v − 1) dl_m` from the previous length
    /// has no closed form and is integrated by 5-point Gauss–Legendre quadrature (it
    /// only serves the line search, whose merit must decrease along descent directions).
    fn fiber_force(&self, lm: T, a: T, motion: FiberMotion<T>) -> (T, T) {
        let fmax = self.max_isometric_force;
        let lopt = self.optimal_fiber_length;
        let ln = lm / lopt;
        let (fal, dfal) = self.active_force_length_and_slope(ln);
        let passive = self.passive_force_length_and_slope(ln);
        match motion {
            FiberMotion::Isometric => (
                fmax * (a * fal + passive.0),
                fmax / lopt * (a * dfal + passive.1),
            ),
            FiberMotion::Implicit {
                anchor_length: l0,
                step: dt,
            } => {
                let scale = dt * self.max_contraction_velocity * lopt;
                let (f_v, df_v) = self.force_velocity.evaluate(a, (lm - l0) / scale);
                (
                    fmax * (a * fal * f_v + passive.0),
                    fmax / lopt * (a * dfal * f_v + passive.1) + fmax * a * fal * df_v / scale,
                )
            }
            FiberMotion::Steady { velocity } => {
                let f_v = self.steady_multiplier(a, velocity);
                (
                    fmax * (a * fal * f_v + passive.0),
                    fmax / lopt * (a * dfal * f_v + passive.1),
                )
            }
        }
    }

    /// `f_v` at `velocity` (m/s), normalised by `v_max l_opt` (Thelen 2003, eq. 6).
    fn steady_multiplier(&self, a: T, velocity: T) -> T {
        let v = velocity / (self.max_contraction_velocity * self.optimal_fiber_length);
        self.force_velocity.multiplier(a, v)
    }

    /// `∫F_m dl_m` up to a constant, the fiber's share of the element energy.
    fn fiber_energy(&self, lm: T, a: T, motion: FiberMotion<T>) -> T {
        let fmax = self.max_isometric_force;
        let lopt = self.optimal_fiber_length;
        let ln = lm / lopt;
        let base = fmax * lopt * (self.passive_energy(ln) + a * self.active_energy(ln));
        match motion {
            FiberMotion::Isometric => base,
            // f_v constant: the active work is f_v times the isometric one.
            FiberMotion::Steady { velocity } => {
                let f_v = self.steady_multiplier(a, velocity);
                fmax * lopt * (self.passive_energy(ln) + a * f_v * self.active_energy(ln))
            }
            FiberMotion::Implicit {
                anchor_length: l0,
                step: dt,
            } => {
                let scale = dt * self.max_contraction_velocity * lopt;
                let (vj0, vj1) = self.force_velocity.joints(a);
                let lengthening = lm > l0;
                let join = l0 + scale * if lengthening { vj1 } else { vj0 };
                let c = if lengthening {
                    join.min(lm)
                } else {
                    join.max(lm)
                };
                let g = |l: T| {
                    self.active_force_length(l / lopt)
                        * (self.force_velocity.multiplier(a, (l - l0) / scale) - T::ONE)
                };
                // 5-point Gauss–Legendre on [p0, p1] (Abramowitz & Stegun 25.4.30), the
                // symmetric nodes paired. Written out rather than looped over tables: the
                // constants then fold to `T` at compile time, where a loop over `f64`
                // tables converted each on every call (software `f64` on the Cortex-M4F).
                let gauss = |p0: T, p1: T| {
                    let (mid, half) = (T::from_f64(0.5) * (p0 + p1), T::from_f64(0.5) * (p1 - p0));
                    let (x1, x2) = (
                        half * T::from_f64(0.538_469_310_105_683_1),
                        half * T::from_f64(0.906_179_845_938_664),
                    );
                    let piece = T::from_f64(0.568_888_888_888_888_9) * g(mid)
                        + T::from_f64(0.478_628_670_499_366_5) * (g(mid - x1) + g(mid + x1))
                        + T::from_f64(0.236_926_885_056_189_1) * (g(mid - x2) + g(mid + x2));
                    half * piece
                };
                let mut extra = T::ZERO;
                if c != l0 {
                    let span = ((c - l0) / scale).abs();
                    let d = self.force_velocity.pole_distance(a, lengthening);
                    let levels = halvings(span / d, 20);
                    let mut outer = T::ONE;
                    for j in 0..=levels {
                        let inner = if j == levels {
                            T::ZERO
                        } else {
                            outer * T::from_f64(0.5)
                        };
                        extra += gauss(l0 + (c - l0) * inner, l0 + (c - l0) * outer);
                        outer = inner;
                    }
                }
                if c != lm {
                    // The linear extension: fal varies on the scale of l_opt; pieces of at
                    // most l_opt/4 keep the quadrature exact to rounding.
                    let n = ceiling((lm - c).abs() / (T::from_f64(0.25) * lopt), 16);
                    for i in 0..n {
                        let (t0, t1) = (
                            T::from_usize(i) / T::from_usize(n),
                            T::from_usize(i + 1) / T::from_usize(n),
                        );
                        extra += gauss(c + (lm - c) * t0, c + (lm - c) * t1);
                    }
                }
                base + fmax * a * extra
            }
        }
    }

    /// The fibers alone, as a network element whose length `x` is the fiber length
    /// projected on the line of action (`l_m cos φ`, so `l_m = √(x² + h²)`): force
    /// `F_max (a f_al + f_pe) cos φ`, its stiffness `d/dx` and the work-conjugate energy.
    pub fn fibers(&self, x: T, a: T) -> Result<MuscleState<T>, Error> {
        self.fibers_moving(x, a, FiberMotion::Isometric)
    }

    /// [`Self::fibers`] with the fiber moving as `motion` says.
    pub(crate) fn fibers_moving(
        &self,
        x: T,
        a: T,
        motion: FiberMotion<T>,
    ) -> Result<MuscleState<T>, Error> {
        if !x.is_finite() || !(x > T::ZERO) {
            return Err(Error::OutOfRange {
                field: "fiber length along the tendon",
                value: x.to_f64(),
                min: f64::MIN_POSITIVE,
                max: f64::MAX,
            });
        }
        if !a.is_finite() || a < T::ZERO || a > T::ONE {
            return Err(Error::OutOfRange {
                field: "activation",
                value: a.to_f64(),
                min: 0.0,
                max: 1.0,
            });
        }
        check_motion(motion)?;
        let h = self.width();
        let lm = (x * x + h * h).sqrt();
        let cos_phi = x / lm;
        let (fm, dfm) = self.fiber_force(lm, a, motion);
        let energy = self.fiber_energy(lm, a, motion);
        let dfm_along = dfm * cos_phi + fm * h * h / (lm * lm * lm * cos_phi);
        Ok(MuscleState {
            fiber_length: lm,
            pennation_angle: (h / lm).asin(),
            tendon_length: T::ZERO,
            force: fm * cos_phi,
            stiffness: dfm_along * cos_phi,
            energy,
            iterations: 0,
        })
    }
    /// The tendon curve.
    pub fn tendon(&self) -> ThelenTendon<T> {
        ThelenTendon::new(self.fmax_tendon_strain)
    }
    /// Normalised tendon force at strain `x`.
    pub fn tendon_force_length(&self, x: T) -> T {
        self.tendon().force(x)
    }

    /// Fixed-width pennation: the muscle's width `h = l_opt sin φ_opt`.
    fn width(&self) -> T {
        self.optimal_fiber_length * self.pennation_angle_at_optimal.sin()
    }

    /// Isometric equilibrium at muscle–tendon length `l_mt` and activation `a`.
    /// `Err` when no fiber length balances the tendon (the unit is shorter than its
    /// tendon slack length, or the root leaves the pennation limit).
    pub fn equilibrium(&self, l_mt: T, a: T) -> Result<MuscleState<T>, Error> {
        self.equilibrium_moving(l_mt, a, FiberMotion::Isometric)
    }

    /// [`Self::equilibrium`] with the fiber moving as `motion` says: the fiber length at
    /// which the tendon balances `F_max (a f_al f_v + f_pe) cos φ`. The energy is
    /// `U_tendon(l_t) + ∫F_m dl_m`; its derivative in `l_mt` is the tendon force because
    /// `dl_t + dl_m/cos φ = dl_mt` and `F_t = F_m cos φ` at the balance.
    pub fn equilibrium_moving(
        &self,
        l_mt: T,
        a: T,
        motion: FiberMotion<T>,
    ) -> Result<MuscleState<T>, Error> {
        check_motion(motion)?;
        if !l_mt.is_finite() || !(l_mt > T::ZERO) {
            return Err(Error::OutOfRange {
                field: "muscle-tendon length",
                value: l_mt.to_f64(),
                min: f64::MIN_POSITIVE,
                max: f64::MAX,
            });
        }
        if !a.is_finite() || a < T::ZERO || a > T::ONE {
            return Err(Error::OutOfRange {
                field: "activation",
                value: a.to_f64(),
                min: 0.0,
                max: 1.0,
            });
        }
        let tendon = self.tendon();
        let fmax = self.max_isometric_force;
        let lopt = self.optimal_fiber_length;
        let lts = self.tendon_slack_length;
        let h = self.width();
        // Fiber length range: from the pennation limit (or a tiny length) to the length
        // at which the tendon is exactly slack.
        let lm_min = if h > T::ZERO {
            h / self.maximum_pennation_angle.sin()
        } else {
            lopt * T::from_f64(1e-3)
        };
        let along = l_mt - lts;
        // The shortest unit with a fiber length at all: the tendon just slack and the fiber
        // at the pennation limit, lm_min·cos φ_max = √(lm_min² − h²) along the tendon.
        let shortest = lts + (lm_min * lm_min - h * h).max(T::ZERO).sqrt();
        if !(along > T::ZERO) {
            return Err(Error::OutOfRange {
                field: "muscle-tendon length (tendon slack: no equilibrium)",
                value: l_mt.to_f64(),
                min: shortest.to_f64(),
                max: f64::MAX,
            });
        }
        let lm_max = (along * along + h * h).sqrt();
        let eval = |lm: T| {
            let sin_phi = h / lm;
            let cos_phi = (T::ONE - sin_phi * sin_phi).sqrt();
            let lt = l_mt - lm * cos_phi;
            let x = lt / lts - T::ONE;
            let (fm, dfm) = self.fiber_force(lm, a, motion);
            let (f_se, k_se) = tendon.force_and_stiffness(x);
            let ft = fmax * f_se;
            let g = ft - fm * cos_phi;
            // dg/dlm: dlt/dlm = −1/cosφ; d(fm cosφ)/dlm = fm' cosφ + fm h²/(lm³ cosφ).
            let kt = fmax / lts * k_se;
            let dfm_along = dfm * cos_phi + fm * h * h / (lm * lm * lm * cos_phi);
            let dg = -kt / cos_phi - dfm_along;
            (g, dg, cos_phi, lt, x, ft, kt, dfm_along)
        };
        if lm_max <= lm_min {
            return Err(Error::OutOfRange {
                field: "muscle-tendon length (below the pennation limit)",
                value: l_mt.to_f64(),
                min: shortest.to_f64(),
                max: f64::MAX,
            });
        }
        let (glo, ..) = eval(lm_min);
        if !(glo > T::ZERO) {
            return Err(Error::OutOfRange {
                field: "muscle-tendon length (fiber would pass the pennation limit)",
                value: l_mt.to_f64(),
                min: (lts + lm_min).to_f64(),
                max: f64::MAX,
            });
        }
        let (ghi, ..) = eval(lm_max);
        if ghi > T::ZERO {
            // Only with motion: even with the tendon just slack the fibers push (their
            // active force extrapolated below zero: shortening faster than they can).
            // The unit then carries nothing: the tendon is slack and the fiber sits where
            // its own force vanishes (between here and its previous length, where
            // f_v = 1 makes it non-negative), found by bisection. Its energy is then
            // constant in l_mt, as the zero force says.
            let (mut lo, mut hi) = (
                lm_max,
                match motion {
                    FiberMotion::Implicit { anchor_length, .. } => anchor_length.max(lm_max),
                    FiberMotion::Isometric | FiberMotion::Steady { .. } => lm_max,
                },
            );
            // Safeguarded Newton (bisection whenever Newton leaves the bracket), to a
            // bracket of a few ulps: ~10 force evaluations where plain bisection took 80.
            let mut lm = T::from_f64(0.5) * (lo + hi);
            let mut iterations = 0;
            for it in 0..80 {
                iterations = it + 1;
                let (f, df) = self.fiber_force(lm, a, motion);
                if f < T::ZERO {
                    lo = lm;
                } else {
                    hi = lm;
                }
                if f == T::ZERO || !(hi - lo > T::from_f64(4.0) * T::EPSILON * hi) {
                    break;
                }
                let settled;
                (lm, settled) = safeguarded_step(lm, lm - f / df, lo, hi, df > T::ZERO);
                if settled {
                    break;
                }
            }
            let cos_phi = (T::ONE - (h / lm) * (h / lm)).sqrt();
            return Ok(MuscleState {
                fiber_length: lm,
                pennation_angle: (h / lm).asin(),
                tendon_length: (l_mt - lm * cos_phi).min(lts),
                force: T::ZERO,
                stiffness: T::ZERO,
                energy: self.fiber_energy(lm, a, motion),
                iterations,
            });
        }
        // Safeguarded Newton on [lo, hi] with g(lo) > 0 ≥ g(hi), from the optimal length
        // (or, moving, from the previous fiber length).
        let (mut lo, mut hi) = (lm_min, lm_max);
        let start = match motion {
            FiberMotion::Isometric | FiberMotion::Steady { .. } => lopt,
            FiberMotion::Implicit { anchor_length, .. } => anchor_length,
        };
        let mut lm = start.max(lo).min(hi);
        let tol = fmax * T::EPSILON * T::from_f64(64.0);
        let mut iterations = 0;
        let mut last_g = T::MAX_FINITE;
        for it in 0..200 {
            iterations = it + 1;
            let (g, dg, ..) = eval(lm);
            if g.abs() <= tol {
                break;
            }
            if g > T::ZERO {
                lo = lm;
            } else {
                hi = lm;
            }
            // Newton unless the last step failed to cut |g| tenfold: far out on the exponential
            // tendon curve (a fuzzed state with |g| ~ 1e160) Newton creeps by a fixed
            // 1/k_toe per step (|g| × 1/e) and would need hundreds; bisection halves the bracket.
            let newton = lm - g / dg;
            let halved = g.abs() <= T::from_f64(0.1) * last_g;
            last_g = g.abs();
            // A Newton step below roundoff: the root is resolved as far as the force's own
            // rounding allows (steep curves, e.g. force–velocity at extreme velocities, can
            // keep |g| above `tol` there; iterating on would only repeat the same point up
            // to the iteration cap).
            let settled;
            (lm, settled) = safeguarded_step(lm, newton, lo, hi, halved && dg < T::ZERO);
            if settled {
                break;
            }
            if hi - lo <= T::EPSILON * lm {
                break;
            }
        }
        let (_, _, cos_phi, lt, x, ft, kt, dfm_along) = eval(lm);
        // Series springs along the tendon: k_m along the tendon = d(F_m cosφ)/d(l_m cosφ).
        let km = dfm_along * cos_phi;
        let stiffness = if kt > T::ZERO && km != T::ZERO {
            T::ONE / (T::ONE / kt + T::ONE / km)
        } else {
            T::ZERO
        };
        let energy = fmax * lts * tendon.energy(x) + self.fiber_energy(lm, a, motion);
        Ok(MuscleState {
            fiber_length: lm,
            pennation_angle: (h / lm).asin(),
            tendon_length: lt,
            force: ft,
            stiffness,
            energy,
            iterations,
        })
    }
}

/// `⌈log₂ ratio⌉` (0 for a ratio up to 1 or NaN), at most `max`: how many times `ratio`
/// halves to 1 or less, counted by exact halvings (`log2` works in `f64`, software on the
/// Cortex-M4F).
fn halvings<T: Real>(mut ratio: T, max: usize) -> usize {
    let mut n = 0;
    while ratio > T::ONE && n < max {
        ratio *= T::from_f64(0.5);
        n += 1;
    }
    n
}

/// `⌈x⌉` clamped to `1…max` (1 for NaN), counted in `T` rather than through `f64` and
/// `ceil`.
fn ceiling<T: Real>(x: T, max: usize) -> usize {
    let mut n = 1;
    while T::from_usize(n) < x && n < max {
        n += 1;
    }
    n
}

/// One step of a safeguarded Newton iteration on the bracket `(lo, hi)`: the Newton point
/// if `usable` and inside the bracket, else the bisection point; and whether the Newton
/// step was below roundoff (the root resolved as far as the arithmetic allows).
fn safeguarded_step<T: Real>(lm: T, newton: T, lo: T, hi: T, usable: bool) -> (T, bool) {
    if usable && newton > lo && newton < hi {
        (
            newton,
            (newton - lm).abs() <= T::from_f64(4.0) * T::EPSILON * lm,
        )
    } else {
        (T::from_f64(0.5) * (lo + hi), false)
    }
}

fn check_motion<T: Real>(motion: FiberMotion<T>) -> Result<(), Error> {
    if let FiberMotion::Steady { velocity } = motion {
        if !velocity.is_finite() {
            return Err(Error::NotFinite {
                field: "fiber velocity (m/s)",
                index: None,
                value: velocity.to_f64(),
            });
        }
    }
    if let FiberMotion::Implicit {
        anchor_length,
        step: dt,
    } = motion
    {
        if !dt.is_finite() || !(dt > T::ZERO) {
            return Err(Error::OutOfRange {
                field: "fiber step (s)",
                value: dt.to_f64(),
                min: f64::MIN_POSITIVE,
                max: f64::MAX,
            });
        }
        if !anchor_length.is_finite() || !(anchor_length > T::ZERO) {
            return Err(Error::OutOfRange {
                field: "fiber anchor length",
                value: anchor_length.to_f64(),
                min: f64::MIN_POSITIVE,
                max: f64::MAX,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{ceiling, halvings, FiberMotion, Thelen2003, ThelenTendon, EXP_K_TOE, K_TOE};

    /// The written-out `e^K_TOE` is the number libm's `exp` gives, in both precisions, so
    /// the curve is the one computed with the exponential.
    #[test]
    fn the_toe_constant_is_libms_exponential() {
        assert_eq!(EXP_K_TOE, libm::exp(K_TOE));
        assert_eq!(EXP_K_TOE as f32, libm::expf(K_TOE as f32));
    }

    /// The tendon curve against Thelen 2003's closed form (eq. 4, with OpenSim's toe
    /// constants: ε_toe = 99ε₀e³/(166e³ − 67), f_toe = 0.33, k_lin = 0.67/(ε₀ − ε_toe)),
    /// written here from the paper, not from the code: force, stiffness by central
    /// differences of that closed form, and energy by Simpson's rule over it — below zero,
    /// in the toe region and on the linear part.
    #[test]
    fn the_tendon_curve_is_thelens_closed_form() {
        let e0 = 0.04;
        let e3 = 3.0f64.exp();
        let e_toe = 99.0 * e0 * e3 / (166.0 * e3 - 67.0);
        let k_lin = 0.67 / (e0 - e_toe);
        let f = |x: f64| {
            if x > e_toe {
                k_lin * (x - e_toe) + 0.33
            } else if x > 0.0 {
                0.33 / (e3 - 1.0) * ((3.0 * x / e_toe).exp() - 1.0)
            } else {
                0.0
            }
        };
        let curve = ThelenTendon::new(e0);
        for x in [-0.01, 0.0, 0.003, 0.01, 0.6 * e_toe, 0.05, 0.08] {
            let (force, stiffness, energy) = curve.state(x);
            assert!((force - f(x)).abs() <= 1e-14, "{x}: {force} vs {}", f(x));
            assert_eq!((force, stiffness), curve.force_and_stiffness(x));
            assert_eq!(
                (force, stiffness, energy),
                (curve.force(x), curve.stiffness(x), curve.energy(x))
            );
            let d = 1e-7;
            let slope = if x > 0.0 {
                (f(x + d) - f(x - d)) / (2.0 * d)
            } else {
                0.0
            };
            assert!(
                (stiffness - slope).abs() <= 1e-6 * k_lin,
                "{x}: {stiffness} vs {slope}"
            );
            let n = 2000;
            let h = x.max(0.0) / n as f64;
            let simpson = (0..n)
                .map(|i| {
                    let a = i as f64 * h;
                    h / 6.0 * (f(a) + 4.0 * f(a + h / 2.0) + f(a + h))
                })
                .sum::<f64>();
            assert!(
                (energy - simpson).abs() <= 1e-12,
                "{x}: {energy} vs {simpson}"
            );
        }
    }

    /// The fiber's force–length curves against their closed forms (Thelen 2003 eqs. 2–3:
    /// `f_al = e^{−(l−1)²/γ}`, `f_pe = (e^{k_pe(l−1)/ε₀} − 1)/(e^{k_pe} − 1)` above the
    /// optimal length), their slopes against central differences of those forms.
    #[test]
    fn the_force_length_curves_and_slopes_are_thelens() {
        let m = Thelen2003::new(300.0, 0.08, 0.25, 0.1).unwrap();
        let (gamma, k, e0) = (0.45, 5.0, 0.6);
        let fal = |l: f64| (-(l - 1.0) * (l - 1.0) / gamma).exp();
        let fpe = |l: f64| {
            if l > 1.0 {
                ((k * (l - 1.0) / e0).exp() - 1.0) / (k.exp() - 1.0)
            } else {
                0.0
            }
        };
        let d = 1e-7;
        for l in [0.4, 0.9, 1.0, 1.05, 1.3, 1.6] {
            let (a, da) = m.active_force_length_and_slope(l);
            let (p, dp) = m.passive_force_length_and_slope(l);
            assert!(
                (a - fal(l)).abs() <= 1e-15 && a == m.active_force_length(l),
                "{l}"
            );
            assert!(
                (p - fpe(l)).abs() <= 1e-14 && p == m.passive_force_length(l),
                "{l}"
            );
            let slope = |g: &dyn Fn(f64) -> f64| (g(l + d) - g(l - d)) / (2.0 * d);
            assert!((da - slope(&fal)).abs() <= 1e-7, "{l}: {da}");
            if l != 1.0 {
                assert!(
                    (dp - slope(&fpe)).abs() <= 1e-6 * dp.abs().max(1.0),
                    "{l}: {dp}"
                );
            } else {
                assert_eq!(dp, 0.0);
            }
        }
    }

    /// A steady motion scales the active force by `f_v` at its velocity, whatever the
    /// length: at velocity 0 it is the isometric fiber; otherwise the force is the passive
    /// force plus `f_v` times the active one (both from the isometric fiber), its stiffness
    /// the central difference of that force, and its energy's central difference the force
    /// again (the line search's merit). A non-finite velocity is refused by name.
    #[test]
    fn a_steady_motion_freezes_the_force_velocity_factor() {
        let m = Thelen2003::new(300.0, 0.08, 0.25, 0.1).unwrap();
        let steady = |x: f64, a: f64, velocity: f64| {
            m.fibers_moving(x, a, FiberMotion::Steady { velocity })
                .unwrap()
        };
        for x in [0.06, 0.08, 0.095] {
            let iso = m.fibers(x, 0.6).unwrap();
            let still = steady(x, 0.6, 0.0);
            assert_eq!((still.force, still.stiffness), (iso.force, iso.stiffness));
            for v in [-0.3, -0.05, 0.02, 0.2] {
                let f_v = m
                    .force_velocity
                    .multiplier(0.6, v / (m.max_contraction_velocity * 0.08));
                let passive = m.fibers(x, 0.0).unwrap().force;
                let expected = passive + f_v * (iso.force - passive);
                let s = steady(x, 0.6, v);
                assert!(
                    (s.force - expected).abs() <= 1e-9 * 300.0,
                    "{x} {v}: {} vs {expected}",
                    s.force
                );
                let d = 1e-6;
                let (hi, lo) = (steady(x + d, 0.6, v), steady(x - d, 0.6, v));
                let stiffness = (hi.force - lo.force) / (2.0 * d);
                assert!(
                    (s.stiffness - stiffness).abs() <= 1e-4 * stiffness.abs().max(300.0),
                    "{x} {v}: {} vs {stiffness}",
                    s.stiffness
                );
                let force = (hi.energy - lo.energy) / (2.0 * d);
                assert!(
                    (s.force - force).abs() <= 1e-5 * 300.0,
                    "{x} {v}: {} vs {force}",
                    s.force
                );
            }
        }
        assert!(matches!(
            m.fibers_moving(0.08, 0.5, FiberMotion::Steady { velocity: f64::NAN }),
            Err(crate::Error::NotFinite {
                field: "fiber velocity (m/s)",
                ..
            })
        ));
    }

    /// An implicit motion is refused by name unless its anchor and step are positive and
    /// finite; a valid one is accepted.
    #[test]
    fn an_implicit_motion_needs_a_positive_anchor_and_step() {
        let m = Thelen2003::new(300.0, 0.08, 0.25, 0.1).unwrap();
        let at = |anchor_length: f64, step: f64| {
            m.fibers_moving(
                0.08,
                0.5,
                FiberMotion::Implicit {
                    anchor_length,
                    step,
                },
            )
        };
        assert!(at(0.08, 0.01).is_ok());
        for (anchor, step, field) in [
            (0.0, 0.01, "fiber anchor length"),
            (-0.1, 0.01, "fiber anchor length"),
            (f64::NAN, 0.01, "fiber anchor length"),
            (f64::INFINITY, 0.01, "fiber anchor length"),
            (0.08, 0.0, "fiber step (s)"),
            (0.08, -1.0, "fiber step (s)"),
            (0.08, f64::NAN, "fiber step (s)"),
            (0.08, f64::INFINITY, "fiber step (s)"),
        ] {
            match at(anchor, step) {
                Err(crate::Error::OutOfRange { field: f, .. }) => {
                    assert_eq!(f, field, "{anchor} {step}")
                }
                other => panic!("{anchor} {step}: {other:?}"),
            }
        }
    }
    use crate::Error;

    /// The quadrature's piece counts against their closed forms, ⌈log₂ r⌉ and ⌈x⌉, at and
    /// around powers of two and integers, at their caps, and for NaN.
    #[test]
    fn the_piece_counts_are_their_ceilings_within_their_caps() {
        for (r, n) in [
            (0.5, 0),
            (1.0, 0),
            (1.0 + 1e-15, 1),
            (2.0, 1),
            (2.0 + 4e-15, 2),
            (3.0, 2),
            (1024.0, 10),
            (1025.0, 11),
            (1e6, 20),
            (1e300, 20),
            (f64::NAN, 0),
        ] {
            assert_eq!(halvings(r, 20), n, "halvings({r})");
            if f64::from(r as f32) == r {
                assert_eq!(halvings(r as f32, 20), n, "halvings({r}) in f32");
            }
        }
        for (x, n) in [
            (0.0, 1),
            (0.5, 1),
            (1.0, 1),
            (1.0 + 1e-15, 2),
            (2.5, 3),
            (15.0, 15),
            (15.5, 16),
            (16.0, 16),
            (1e9, 16),
            (f64::NAN, 1),
        ] {
            assert_eq!(ceiling(x, 16), n, "ceiling({x})");
        }
    }

    /// With motion, the fiber energy is the work of the fiber force: `E(l_m) − E(l₀) =
    /// ∫_{l₀}^{l_m} F_m dl` (what makes it a merit function for the line search), checked
    /// against composite Simpson with 40 000 panels of the force itself (each panel ~1e-6
    /// of l_opt, so its error, also across the force–velocity curve's kinks, is far below
    /// the tolerance): slow and fast shortening and lengthening, past the rational
    /// branch's end into its linear extension, at low and full activation.
    #[test]
    fn the_moving_fiber_energy_is_the_work_of_the_fiber_force() -> Result<(), Error> {
        let m = Thelen2003::new(300.0, 0.08, 0.22, 0.0)?;
        let simpson = |a: f64, motion: FiberMotion<f64>, l0: f64, lm: f64| {
            let panels = 40_000;
            let h = (lm - l0) / f64::from(panels);
            let f = |l: f64| m.fiber_force(l, a, motion).0;
            let mut sum = f(l0) + f(lm);
            for i in 1..panels {
                let w = if i % 2 == 1 { 4.0 } else { 2.0 };
                sum += w * f(l0 + h * f64::from(i));
            }
            sum * h / 3.0
        };
        // (activation, dt, previous length, new length): the velocity (lm − l0)/dt runs
        // from 0.2 to 50 l_opt/s (V_max is 10), shortening and lengthening.
        let cases = [
            (1.0, 0.02, 0.08, 0.0797),
            (1.0, 0.02, 0.08, 0.0803),
            (0.3, 0.001, 0.08, 0.079),
            (0.3, 0.001, 0.08, 0.081),
            (1.0, 0.001, 0.09, 0.086),
            (1.0, 0.001, 0.07, 0.074),
            (0.05, 0.0005, 0.085, 0.083),
            (0.6, 0.02, 0.06, 0.1),
            (0.6, 0.02, 0.1, 0.05),
            // A whole optimal length in one step: most of it on the linear extension.
            (1.0, 0.02, 0.05, 0.13),
            (1.0, 0.02, 0.13, 0.05),
        ];
        for (a, dt, l0, lm) in cases {
            let motion = FiberMotion::Implicit {
                anchor_length: l0,
                step: dt,
            };
            let work = m.fiber_energy(lm, a, motion) - m.fiber_energy(l0, a, motion);
            let want = simpson(a, motion, l0, lm);
            assert!(
                (work - want).abs() <= 1e-8 * 300.0 * (lm - l0).abs(),
                "a {a}, dt {dt}, {l0} → {lm}: {work} vs Simpson {want}"
            );
        }
        Ok(())
    }

    /// The pennation at optimal fiber length lies in [0, the maximum pennation angle):
    /// 0 is a parallel-fibred muscle, the maximum (acos 0.1, where the fixed-width model's
    /// fiber length would grow without bound) is refused, and so is any angle past it.
    #[test]
    fn the_pennation_lies_from_zero_up_to_but_not_at_the_maximum() {
        let at = |p: f64| Thelen2003::new(300.0, 0.08, 0.22, p);
        let max = 0.1f64.acos();
        assert!(at(0.0).is_ok());
        assert!(at(max - 1e-9).is_ok());
        for p in [max, max + 0.1, -1e-9] {
            match at(p) {
                Err(Error::OutOfRange {
                    field,
                    min,
                    max: limit,
                    ..
                }) => {
                    assert_eq!(
                        (field, min, limit),
                        ("pennation_angle_at_optimal", 0.0, max)
                    )
                }
                other => panic!("{p}: {other:?}"),
            }
        }
        assert!(matches!(
            at(f64::NAN),
            Err(Error::NotFinite {
                field: "pennation_angle_at_optimal",
                ..
            })
        ));
        // Every length and force is positive: 0 is refused, the smallest positive is not.
        assert!(matches!(
            Thelen2003::new(0.0, 0.08, 0.22, 0.0),
            Err(Error::OutOfRange {
                field: "max_isometric_force",
                ..
            })
        ));
        assert!(Thelen2003::new(1e-300, 0.08, 0.22, 0.0).is_ok());
    }
}

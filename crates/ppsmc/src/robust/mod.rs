//! The hardened paper controller (`docs/funnel_control.md` §5): the paper's law with bounded
//! adaptation, a measurement plausibility gate and no wind-up, as a documented profile beside the
//! unchanged reproduction profile ([`crate::PaperConfig::default`]).
//!
//! | part | where | `docs/funnel_control.md` |
//! |---|---|---|
//! | `δ_γ ∈ ±Φ̄`, `b̂` in a box, gain `≤ G + c` | [`crate::observer::Hardening::bounds`], [`AsmdoBounds`] | §5.1–5.2 |
//! | the adaptation started at the bound, `b̂(0) = (G, 0, 0)` (option) | [`crate::observer::Hardening::start_at_bound`] | §5.2 |
//! | the bounds, computed from `M0`, `τ_max` and stated limits | [`PlantBounds::derive`] | §4 F0, §5.1–5.2 |
//! | plausibility gate, a rejected sample treated as lost | [`Gated`], [`GateParams`] | §5.3 |
//! | the observer across a gap (lost or rejected samples) | [`crate::observer::Hardening::restart_after_gap`] | §5.3 |
//! | conditional adaptation while saturated | [`crate::observer::Hardening::anti_windup`] | §5.4 |
//!
//! The order of one hardened step (§5.5): the gate (reject: hold `τ_{k−1}`, return); `M0(q_k)` and
//! the observer's output (gain clamped); the law (eq 42), `τ = sat(M0 q̈_cmd)`; the observer's
//! advance (`b̂` only if unsaturated at `k − 1` and `k` and `|s1| > ϑ`, then projected; `δ_γ`
//! projected; `γ` with the applied torque; after a gap `γ := q̇`, `ż := 0`).
//!
//! ```
//! use ppsmc::prelude::*;
//! use ppsmc::model::two_link::TwoLink;
//! use ppsmc::robust::{self, PlantBounds, Regime, RobustConfig, Sensor};
//!
//! // The paper's arm: what is stated about it (docs/funnel_control.md §4), at |q̇| ≤ 4 rad/s.
//! let plant = PlantBounds {
//!     v_max: [4.0; 2],
//!     inertia_ratio: [0.85, 1.15],
//!     inertia_rate_error: 0.0,
//!     lumped_torque: [35.0, 21.5],
//!     lumped_torque_rate: [46.7, 14.9],
//!     lumped_torque_slope: [4.2, 3.4],
//! };
//! let model = TwoLink::<f64>::paper();
//! let grid = (0..360).map(|k| [0.0, k as f64 * core::f64::consts::PI / 180.0]); // M0 depends on q2
//! let sensor = Sensor { resolution: [6e-6; 2], noise_std: [0.0; 2] };
//! let cfg = RobustConfig::derive(PaperConfig::default(), &model, grid, &plant,
//!                                &Regime::Operational { accel: [100.0; 2] }, &sensor)?;
//! let mut ctl = robust::paper(model, &cfg)?;
//! let (r, y) = (Reference::hold([1.0, 0.9]), JointState { q: [1.2, 0.8], dq: [0.0; 2] });
//! ctl.start(0.0, &r, &y)?;
//! let tau = ctl.update(0.0, &r, &y)?;
//! assert!(tau.iter().all(|t| t.abs() <= 50.0));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod bounds;
pub mod gate;

pub use crate::observer::AsmdoBounds;
pub use bounds::{DerivedBounds, PlantBounds, Regime};
pub use gate::{GateParams, Gated, GatedTelemetry};

use crate::controller::{Drive, PaperConfig, PaperController, Ppsmc};
use crate::error::ParamError;
use crate::math::{Real, Switching};
use crate::model::InertiaModel;
use crate::observer::{Asmdo, AsmdoParams, Hardening};
use crate::performance::ExponentialPpf;
use crate::reaching::FastTsmReachingLaw;
use crate::surface::NftsmSurface;

/// The position sensor the gate is set for: an encoder of resolution `Δ` with position noise `σ`
/// (velocity differenced from the positions, `n̄_q = Δ/2 + 3σ`, `n̄_v = 2 n̄_q / Ts`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sensor<T, const N: usize> {
    /// `Δ_i ≥ 0` (rad per count).
    pub resolution: [T; N],
    /// `σ_i ≥ 0` (rad).
    pub noise_std: [T; N],
}

/// The robust profile: the paper's parameters, the observer's hardening and the gate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobustConfig<T, const N: usize> {
    /// Every parameter of the paper's law (Table 2 and the reproduction profile by default).
    pub paper: PaperConfig<T, N>,
    /// The ASMDO's bounds, anti-windup and gap restart.
    pub hardening: Hardening<T, N>,
    /// The plausibility gate.
    pub gate: GateParams<T, N>,
}

impl<T: Real, const N: usize> RobustConfig<T, N> {
    /// The documented profile: `Φ̄` from the hard limits (§5.1), the `b̂` box of `regime` (§5.2),
    /// anti-windup (§5.4), the restart after a gap and the gate with `a_max` from the torque limit
    /// and the sensor's error bounds (§5.3), everything computed by [`PlantBounds::derive`] from
    /// `model` over `configurations`, `paper.drive` and `plant`. With a boundary-layer observer
    /// (`Switching::BoundaryLayer(η)`) the box is capped at `G ≤ 1.9 η/Ts − c`, inside the stability
    /// limit `Ts·gain/η < 2` of the discrete `δ_γ` integrator, where it contracts by 0.9 per sample
    /// (`docs/derivations.md` §2.2). A drive that applies a command `d` samples late is stated by
    /// setting `hardening.input_delay = d` on the result. The rest of `paper` (the
    /// observer's switching and `b̂(0)`, the funnel, the surface, the reaching law) is used as
    /// given. With a boundary-layer observer ([`crate::AsmdoParams::smoothed`]) set
    /// [`Hardening::start_at_bound`] too (`b̂_i(0) = (G_i, 0, 0)`): with the sign switching of
    /// Table 2 the gain `G + c` from the first sample makes `δ_γ` chatter by `Ts (G + c)`.
    pub fn derive<M, I>(
        paper: PaperConfig<T, N>,
        model: &M,
        configurations: I,
        plant: &PlantBounds<T, N>,
        regime: &Regime<T, N>,
        sensor: &Sensor<T, N>,
    ) -> Result<Self, ParamError>
    where
        M: InertiaModel<T, N>,
        I: IntoIterator<Item = [T; N]>,
    {
        let (hardening, gate) = harden(&paper.observer, &paper.drive, model, configurations, plant, regime, sensor)?;
        Ok(Self { paper, hardening, gate })
    }
}

/// The observer's hardening and the gate of the robust profile ([`RobustConfig::derive`]) for the
/// observer parameters `observer` on `drive`: the bounds of [`PlantBounds::derive`] over
/// `configurations`, the gain capped at `1.9 η/Ts − c` for a boundary-layer observer, anti-windup
/// and the restart after a gap on, `start_at_bound` off and no input delay (set them on the
/// result). The one derivation behind both the Rust profile and the scenario kind
/// `ppsmc_hardened`, whose parts come from a file.
///
/// ```
/// use ppsmc::prelude::*;
/// use ppsmc::model::two_link::TwoLink;
/// use ppsmc::robust::{self, PlantBounds, Regime, Sensor};
///
/// let plant = PlantBounds {
///     v_max: [4.0; 2],
///     inertia_ratio: [0.85, 1.15],
///     inertia_rate_error: 0.0,
///     lumped_torque: [35.0, 21.5],
///     lumped_torque_rate: [46.7, 14.9],
///     lumped_torque_slope: [4.2, 3.4],
/// };
/// let grid = (0..360).map(|k| [0.0, k as f64 * core::f64::consts::PI / 180.0]);
/// let sensor = Sensor { resolution: [6e-6; 2], noise_std: [0.0; 2] };
/// let drive = PaperConfig::<f64, 2>::default().drive;
/// let p = AsmdoParams::<f64>::smoothed();
/// let (h, gate) = robust::harden(&p, &drive, &TwoLink::<f64>::paper(), grid, &plant,
///                                &Regime::Operational { accel: [100.0; 2] }, &sensor)?;
/// // The gain is capped where the discrete boundary-layer integrator still contracts.
/// let ppsmc::math::Switching::BoundaryLayer(eta) = p.switching else { unreachable!() };
/// let cap = 1.9 * eta / drive.ts - p.c;
/// assert!(h.bounds.unwrap().phi_dot_max.iter().all(|g| *g <= cap * (1.0 + 1e-12)));
/// assert!(h.anti_windup && gate.accel_max.iter().all(|a| *a > 0.0));
/// # Ok::<(), ppsmc::ParamError>(())
/// ```
pub fn harden<T, const N: usize, M, I>(
    observer: &AsmdoParams<T>,
    drive: &Drive<T, N>,
    model: &M,
    configurations: I,
    plant: &PlantBounds<T, N>,
    regime: &Regime<T, N>,
    sensor: &Sensor<T, N>,
) -> Result<(Hardening<T, N>, GateParams<T, N>), ParamError>
where
    T: Real,
    M: InertiaModel<T, N>,
    I: IntoIterator<Item = [T; N]>,
{
    let d = plant.derive(model, configurations, drive, regime)?;
    let tiny = T::min_positive_value();
    // With a boundary layer η the discrete δ_γ integrator e_{k+1} = (1 − Ts·gain/η) e_k near 0
    // is stable for Ts·gain/η < 2 (docs/derivations.md §2.2): the gain G + c is capped where it
    // still contracts by 0.9 per sample, Ts·gain/η ≤ 1.9.
    let cap = match observer.switching {
        Switching::BoundaryLayer(eta) => T::c(1.9) * eta / drive.ts - observer.c,
        _ => T::infinity(),
    };
    let g = d.phi_dot_max.map(|v| v.min(cap).max(tiny));
    let bounds = AsmdoBounds::new(d.phi_max.map(|v| v.max(tiny)), g, plant.v_max)?;
    let gate = GateParams::differenced_encoder(
        d.accel_max.map(|v| v.max(tiny)),
        plant.v_max,
        sensor.resolution,
        sensor.noise_std,
        drive.ts,
    );
    gate.validate()?;
    let hardening = Hardening {
        bounds: Some(bounds),
        anti_windup: true,
        restart_after_gap: true,
        start_at_bound: false,
        input_delay: 0,
    };
    Ok((hardening, gate))
}

/// The hardened paper controller: the paper's law with the hardened ASMDO, behind the gate.
pub type RobustPaper<T, const N: usize, M> = Gated<PaperController<T, N, M>, T, N>;

/// Builds the hardened paper controller of `cfg` on the nominal model `model`.
pub fn paper<T: Real, const N: usize, M: InertiaModel<T, N>>(
    model: M,
    cfg: &RobustConfig<T, N>,
) -> Result<RobustPaper<T, N, M>, ParamError> {
    let p = &cfg.paper;
    let law = Ppsmc::new(
        model,
        Asmdo::hardened(p.observer, p.drive.ts, cfg.hardening)?,
        ExponentialPpf::new(p.ppf)?,
        NftsmSurface::new(p.surface)?,
        FastTsmReachingLaw::new(p.reaching)?,
        p.robust,
        p.drive,
    )?;
    Gated::new(law, cfg.gate)
}

//! The typed sections of a scenario file (the plant, timing, initial state, scoring and output);
//! the controller section is built part by part in [`super::build`]. Per-joint arrays are
//! `[T; N]` with `N` decided by the plant, so a wrong length is an error at that field.

use crate::plant::dual_motor::{Engagement, GearParams, Measurement};
use crate::plant::friction::StribeckFriction;
use crate::recorder::DEFAULT_BUDGET;
use crate::simulator::SimConfig;
use ppsmc::model::two_link::TwoLinkParams;
use ppsmc::performance::PpfParams;
use serde::{Deserialize, Serialize};

/// `[sim]`: timing of the run. `ts` is the controller period, given to every controller's drive
/// (the simulator then takes it from the controller).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimSection {
    /// Duration `T` (s).
    pub duration: f64,
    /// Controller period `Ts` (s).
    pub ts: f64,
    /// Plant integration step (s); `Ts` must be an integer multiple of it.
    pub plant_dt: f64,
    /// Divergence limit on `|q_i − q_d,i|` (rad).
    pub divergence_error: f64,
    /// Servo-on time before `t = 0` (s), not recorded.
    pub preroll: f64,
}

impl Default for SimSection {
    /// 20 s, `Ts` = 1 ms, RK4 at 0.1 ms, divergence at 10 rad, no preroll.
    fn default() -> Self {
        let c = SimConfig::default();
        Self {
            duration: c.duration,
            ts: 1e-3,
            plant_dt: c.plant_dt,
            divergence_error: c.divergence_error,
            preroll: 0.0,
        }
    }
}

impl SimSection {
    /// The simulator's timing (the period comes from the controller).
    pub fn config(&self) -> SimConfig {
        SimConfig {
            duration: self.duration,
            plant_dt: self.plant_dt,
            divergence_error: self.divergence_error,
            preroll: self.preroll,
        }
    }
}

/// Where the recorded trace goes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TraceMode {
    /// Kept in memory (the run's result holds it), within `budget`.
    #[default]
    Memory,
    /// Streamed to a CSV file row by row as the run goes (nothing kept in memory).
    Csv,
    /// Not recorded: scores only.
    None,
}

/// `[output]`: what a run records.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputSpec {
    /// `"memory"`, `"csv"` (streamed) or `"none"`.
    pub trace: TraceMode,
    /// Keep every `every`-th sample in the trace (decimation; scores use every sample).
    pub every: usize,
    /// Largest trace kept in memory (bytes); a run whose trace would be larger is refused
    /// before it starts.
    pub budget: u64,
    /// Record the true Φ against the controller's model (rigid plants; one extra plant
    /// evaluation per sample).
    pub phi: bool,
}

impl Default for OutputSpec {
    fn default() -> Self {
        Self { trace: TraceMode::Memory, every: 1, budget: DEFAULT_BUDGET, phi: true }
    }
}

/// `[score]`: what a run is judged against.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default, bound = "")]
pub struct ScoreSpec<const N: usize> {
    /// The funnel every controller's bound violations are counted against (default: the
    /// controller's own exponential funnel, else Table 2's).
    pub funnel: Option<PpfParams<f64, N>>,
    /// Dual-motor statistics (flank contact, preload) count samples from this time on (s).
    pub startup: f64,
}

impl<const N: usize> Default for ScoreSpec<N> {
    fn default() -> Self {
        Self { funnel: None, startup: 0.0 }
    }
}

/// `[initial]`: the initial state.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, bound = "")]
pub struct InitialSpec<const N: usize> {
    /// `q(0)` (rad); default: `q_d(0)` (the paper's arm: `(1.2, 0.8)`).
    #[serde(default, with = "opt_array")]
    pub q: Option<[f64; N]>,
    /// `q̇(0)` (rad/s), default 0.
    #[serde(default, with = "opt_array")]
    pub dq: Option<[f64; N]>,
}

/// A mass added to a link of the paper's arm at the link's centre of mass.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TwoLinkPayload {
    /// The link, 1 or 2 (default 2: the outer link).
    #[serde(default = "two")]
    pub link: usize,
    /// Mass (kg, ≥ 0).
    pub mass: f64,
}

fn two() -> usize {
    2
}

/// `[plant]` with `kind = "two_link_arm"`: the paper's arm (eq 48, Table 1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TwoLinkArmSpec {
    /// Link parameters (Table 1) and the p3/p4 convention.
    pub links: TwoLinkParams,
    /// Relative inertia error of the true arm, `IΔi = inertia_error · I0i`.
    pub inertia_error: f64,
    /// Stribeck friction per joint (eq 50).
    #[serde(with = "ppsmc::serde_arrays")]
    pub friction: [StribeckFriction; 2],
    /// Gravity in the arm's plane (`false`: a horizontal arm).
    pub gravity: bool,
    /// A payload on the true arm only.
    pub payload: Option<TwoLinkPayload>,
}

impl Default for TwoLinkArmSpec {
    fn default() -> Self {
        let p = crate::plant::two_link_arm::TwoLinkArmParams::default();
        Self { links: p.links, inertia_error: p.inertia_error, friction: p.friction, gravity: p.gravity, payload: None }
    }
}

/// A rigid payload at the tip frame of a serial chain (mass, centre of mass, inertia about it).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadSpec {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the tip frame (m).
    #[serde(default)]
    pub com: [f64; 3],
    /// Inertia about the centre of mass (kg·m²).
    #[serde(default)]
    pub inertia: [[f64; 3]; 3],
}

/// A payload change at a time (a pick-up, or a drop with no `mass`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadChange {
    /// When (s).
    pub time: f64,
    /// The payload from then on (`None`: removed).
    pub mass: Option<f64>,
    /// Its centre of mass (m).
    #[serde(default)]
    pub com: [f64; 3],
    /// Its inertia about the centre of mass (kg·m²).
    #[serde(default)]
    pub inertia: [[f64; 3]; 3],
}

/// Moving joints off the chain.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Branches {
    /// An error.
    #[default]
    Reject,
    /// Welded at joint position 0.
    LockAtZero,
}

/// `[plant]` with `kind = "urdf"`: a serial chain from a URDF file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, bound = "")]
pub struct UrdfPlantSpec<const N: usize> {
    /// The URDF file (relative to the scenario file's directory).
    pub urdf: String,
    /// Base link.
    pub base: String,
    /// Tip link.
    pub tip: String,
    /// Moving joints branching off the chain.
    #[serde(default)]
    pub branches: Branches,
    /// Smoothing velocity of URDF Coulomb friction (rad/s).
    #[serde(default = "smoothing")]
    pub coulomb_smoothing: f64,
    /// Keep the URDF's `<dynamics>` friction (default true).
    #[serde(default = "yes")]
    pub joint_friction: bool,
    /// Factor on every link's mass (the centre of mass kept; default 1).
    #[serde(default = "one")]
    pub mass_scale: f64,
    /// Factor on every link's rotational inertia about its centre of mass (default 1).
    #[serde(default = "one")]
    pub inertia_scale: f64,
    /// Rotor inertia per joint (kg·m²), added to the chain.
    #[serde(default, with = "opt_array")]
    pub armature: Option<[f64; N]>,
    /// Stribeck friction per joint on top of the URDF's.
    #[serde(default, with = "opt_array")]
    pub friction: Option<[StribeckFriction; N]>,
    /// Gravity vector (m/s²), default `[0, 0, -9.81]`.
    #[serde(default)]
    pub gravity: Option<[f64; 3]>,
    /// A payload at the tip from the start.
    #[serde(default)]
    pub payload: Option<PayloadSpec>,
    /// A payload change at a time.
    #[serde(default)]
    pub payload_change: Option<PayloadChange>,
    /// Refuse a reference outside the URDF's joint position and velocity limits, and end a run
    /// that leaves the position limits (default true).
    #[serde(default = "yes")]
    pub check_limits: bool,
}

fn one() -> f64 {
    1.0
}

fn smoothing() -> f64 {
    0.01
}

/// `true`: a serde default (`#[serde(default = "yes")]`).
pub(crate) fn yes() -> bool {
    true
}

/// `[plant.load]` with `kind = "inertia"`: one joint on a load inertia.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InertiaLoadSpec {
    /// Load inertia `J_L` (kg·m²).
    pub inertia: f64,
    /// Load friction.
    pub friction: StribeckFriction,
}

impl Default for InertiaLoadSpec {
    fn default() -> Self {
        Self { inertia: 1.0, friction: StribeckFriction::none() }
    }
}

/// The gear trains of `[plant]` with `kind = "dual_motor"` (the load is `[plant.load]`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, bound = "")]
pub struct GearsSpec<const N: usize> {
    /// Primary gear train per joint.
    #[serde(default = "gears", with = "ppsmc::serde_arrays")]
    pub primary: [GearParams; N],
    /// Auxiliary gear train per joint.
    #[serde(default = "gears", with = "ppsmc::serde_arrays")]
    pub auxiliary: [GearParams; N],
    /// What the encoders measure.
    #[serde(default)]
    pub measurement: Measurement,
    /// Which motors drive the load.
    #[serde(default)]
    pub engagement: Engagement,
}

fn gears<const N: usize>() -> [GearParams; N] {
    [GearParams::default(); N]
}

/// serde for `Option<[T; N]>` through [`ppsmc::serde_arrays`].
pub(crate) mod opt_array {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    #[derive(Serialize, Deserialize)]
    #[serde(transparent, bound(serialize = "T: Serialize", deserialize = "T: Deserialize<'de> + Default + Copy"))]
    struct W<T, const N: usize>(#[serde(with = "ppsmc::serde_arrays")] [T; N]);

    pub fn serialize<S: Serializer, T: Serialize + Copy, const N: usize>(
        x: &Option<[T; N]>,
        s: S,
    ) -> Result<S::Ok, S::Error> {
        x.map(W).serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>, T: Deserialize<'de> + Default + Copy, const N: usize>(
        d: D,
    ) -> Result<Option<[T; N]>, D::Error> {
        Ok(Option::<W<T, N>>::deserialize(d)?.map(|w| w.0))
    }
}

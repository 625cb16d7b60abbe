//! What the user states about the robot: the `[design]` section of a scenario file
//! (`docs/design.md` §1). Every key is optional; the defaults are conservative and printed with
//! the design.

use crate::scenario::{ScenarioError, Spec};
use serde::Deserialize;
use toml::Table;

/// The default scale range of masses, inertias and rotor inertias.
const SCALE: [f64; 2] = [0.8, 1.2];
/// The default payload centre-of-mass box (m, tip frame).
const PAYLOAD_COM: [[f64; 3]; 2] = [[0.0; 3], [0.0, 0.0, 0.1]];
/// The smallest default Coulomb friction, viscous friction and disturbance, as shares of the
/// torque limit (the viscous one per rad/s).
const COULOMB_SHARE: f64 = 0.01;
const VISCOUS_SHARE: f64 = 0.002;
const DISTURBANCE_SHARE: f64 = 0.02;
/// The file's friction and disturbance are taken this much larger by default.
const FILE_FACTOR: f64 = 1.5;
/// The default speed limit where none is known (rad/s).
pub(crate) const DEFAULT_SPEED: f64 = 4.0;

impl Sensors {
    /// The default sensors: a 20-bit encoder per turn, 2·10⁻⁵ rad noise, one sample of delay,
    /// one lost sample in a thousand.
    pub const DEFAULT: Self =
        Self { resolution: core::f64::consts::TAU / 1_048_576.0, noise: 2e-5, delay: 1, loss: 1e-3 };
}

/// RK4 steps per control period in the verification (unless `plant_dt` is stated).
pub const VERIFY_SUBSTEPS: f64 = 5.0;

/// A value per joint: one number for every joint, or a list of `N`.
#[derive(Deserialize, Clone, Debug, PartialEq)]
#[serde(untagged)]
enum PerJoint {
    All(f64),
    Each(Vec<f64>),
}

/// `[design]` as written.
#[derive(Deserialize, Clone, Debug, Default, PartialEq)]
#[serde(deny_unknown_fields)]
struct Raw {
    mass_scale: Option<[f64; 2]>,
    inertia_scale: Option<[f64; 2]>,
    armature_scale: Option<[f64; 2]>,
    payload_mass: Option<[f64; 2]>,
    payload_com: Option<[[f64; 3]; 2]>,
    coulomb: Option<PerJoint>,
    viscous: Option<PerJoint>,
    disturbance: Option<PerJoint>,
    lower: Option<PerJoint>,
    upper: Option<PerJoint>,
    velocity: Option<PerJoint>,
    sensors: Option<RawSensors>,
    roughness: Option<f64>,
    runs: Option<usize>,
    seed: Option<u64>,
    plant_dt: Option<f64>,
}

#[derive(Deserialize, Clone, Debug, Default, PartialEq)]
#[serde(deny_unknown_fields)]
struct RawSensors {
    resolution: Option<f64>,
    noise: Option<f64>,
    delay: Option<usize>,
    loss: Option<f64>,
}

/// The sensors and the drive's timing the design must tolerate (`[design.sensors]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sensors {
    /// Encoder resolution (rad per count; 0: none). Default: the file's `[faults]`, else 20 bits per turn.
    pub resolution: f64,
    /// Standard deviation of the position noise (rad). Default: the file's `[faults]`, else 2·10⁻⁵ rad.
    pub noise: f64,
    /// Samples between computing a torque and applying it. Default: the file's `[faults]`, else 1.
    pub delay: usize,
    /// Probability that a sample is lost. Default: the file's `[faults]`, else 10⁻³.
    pub loss: f64,
}

/// The family of robots the controller must cover, the sensors, the operating box and the
/// verification's size: `[design]` resolved against the file (`docs/design.md` §1).
#[derive(Clone, Debug, PartialEq)]
pub struct Statement<const N: usize> {
    /// Scale range of every link's mass (URDF chains; default `[0.8, 1.2]`).
    pub mass_scale: [f64; 2],
    /// Scale range of every link's rotational inertia (URDF chains), or of the two-link arm's
    /// inertia (its `1 + inertia_error`); default `[0.8, 1.2]`.
    pub inertia_scale: [f64; 2],
    /// Scale range of the file's rotor inertia per joint (default `[0.8, 1.2]`; none stays none).
    pub armature_scale: [f64; 2],
    /// Payload mass range at the tip (kg). Default `[0, 10 %` of the moving links' mass`]`;
    /// on the two-link arm, a mass on link 2 `[0, 1]` kg.
    pub payload_mass: [f64; 2],
    /// Payload centre-of-mass box in the tip frame (m); default `[0, 0, 0]`–`[0, 0, 0.1]`.
    pub payload_com: [[f64; 3]; 2],
    /// Largest Coulomb (and stiction) friction per joint (N·m). Default: 1.5 × the file's, and
    /// at least 1 % of the torque limit.
    pub coulomb: [f64; N],
    /// Largest viscous friction per joint (N·m·s/rad). Default: 1.5 × the file's, and at least
    /// 0.2 % of the torque limit per rad/s.
    pub viscous: [f64; N],
    /// Largest disturbance torque per joint (N·m); it may step from 0 to this. Default: 1.5 ×
    /// the file's largest, and at least 2 % of the torque limit.
    pub disturbance: [f64; N],
    /// Lower joint position limit (rad). Default: the URDF's (a continuous joint: −π); the
    /// two-link arm: −π.
    pub lower: [f64; N],
    /// Upper joint position limit (rad).
    pub upper: [f64; N],
    /// Joint speed limit (rad/s). Default: the URDF's `<limit velocity>`, else (or on the
    /// two-link arm) 4 rad/s.
    pub velocity: [f64; N],
    /// Sensors and timing.
    pub sensors: Sensors,
    /// Target rms change of the torque per sample (N·m); the observer bandwidth is chosen for
    /// half of it from the noise. Default 1.
    pub roughness: f64,
    /// Verification runs (default 200).
    pub runs: usize,
    /// Verification seed (default 1).
    pub seed: u64,
    /// Verification plant step (s; default `Ts/5`, 0.2 ms at 1 kHz: `docs/design.md` §5 gives
    /// its error against 0.1 ms).
    pub plant_dt: f64,
    /// The keys the user wrote (the rest are defaults).
    pub stated: Vec<String>,
}

fn per_joint<const N: usize>(v: &Option<PerJoint>, key: &str) -> Result<Option<[f64; N]>, ScenarioError> {
    match v {
        None => Ok(None),
        Some(PerJoint::All(x)) => Ok(Some([*x; N])),
        Some(PerJoint::Each(xs)) if xs.len() == N => Ok(Some(core::array::from_fn(|i| xs[i]))),
        Some(PerJoint::Each(xs)) => Err(ScenarioError::invalid(
            format!("design.{key}"),
            format!("expected one number or {N} (one per joint), found {}", xs.len()),
        )),
    }
}

fn range(v: Option<[f64; 2]>, default: [f64; 2], key: &str, lowest: f64) -> Result<[f64; 2], ScenarioError> {
    let r = v.unwrap_or(default);
    if !(r[0].is_finite() && r[1].is_finite() && r[0] >= lowest && r[0] <= r[1]) {
        return Err(ScenarioError::invalid(
            format!("design.{key}"),
            format!("{r:?}: expected [lo, hi], finite, {lowest} <= lo <= hi"),
        ));
    }
    Ok(r)
}

fn nonneg<const N: usize>(v: [f64; N], key: &str) -> Result<[f64; N], ScenarioError> {
    if let Some(i) = v.iter().position(|x| !(x.is_finite() && *x >= 0.0)) {
        return Err(ScenarioError::invalid(
            format!("design.{key}[{i}]"),
            format!("{}: expected a finite value >= 0", v[i]),
        ));
    }
    Ok(v)
}

/// What the file's plant says by default: friction, disturbance, limits, link mass.
pub(crate) struct FileDefaults<const N: usize> {
    pub coulomb: [f64; N],
    pub viscous: [f64; N],
    pub disturbance: [f64; N],
    pub lower: [f64; N],
    pub upper: [f64; N],
    pub velocity: [f64; N],
    pub payload_mass_max: f64,
}

impl<const N: usize> Statement<N> {
    /// The defaults for a robot of which nothing is stated but its torque limit and period: no
    /// friction or disturbance in a file, so 1 % / 0.2 % / 2 % of the torque limit; the box ±π,
    /// 4 rad/s; the default sensors; no payload.
    ///
    /// ```
    /// use ppsmc_sim::design::statement::Statement;
    /// let st = Statement::conservative([50.0, 20.0], 1e-3);
    /// assert_eq!(st.coulomb, [0.5, 0.2]);
    /// assert_eq!(st.disturbance, [1.0, 0.4]);
    /// assert_eq!(st.sensors.delay, 1);
    /// ```
    pub fn conservative(torque_limit: [f64; N], ts: f64) -> Self {
        let pi = core::f64::consts::PI;
        Self {
            mass_scale: SCALE,
            inertia_scale: SCALE,
            armature_scale: SCALE,
            payload_mass: [0.0, 0.0],
            payload_com: PAYLOAD_COM,
            coulomb: torque_limit.map(|t| COULOMB_SHARE * t),
            viscous: torque_limit.map(|t| VISCOUS_SHARE * t),
            disturbance: torque_limit.map(|t| DISTURBANCE_SHARE * t),
            lower: [-pi; N],
            upper: [pi; N],
            velocity: [DEFAULT_SPEED; N],
            sensors: Sensors::DEFAULT,
            roughness: 1.0,
            runs: 200,
            seed: 1,
            plant_dt: ts / VERIFY_SUBSTEPS,
            stated: Vec::new(),
        }
    }

    /// Resolves `[design]` (absent: every default) against the file.
    pub(crate) fn resolve(doc: &Table, spec: &Spec<N>, file: &FileDefaults<N>) -> Result<Self, ScenarioError> {
        let raw: Raw = match doc.get("design") {
            None => Raw::default(),
            Some(v) => {
                let text = toml::to_string(v).map_err(|e| ScenarioError::invalid("design", e.to_string()))?;
                toml::from_str(&text).map_err(|e| ScenarioError::invalid("design", e.message().to_string()))?
            }
        };
        let stated = match doc.get("design") {
            Some(toml::Value::Table(t)) => t.keys().cloned().collect(),
            _ => Vec::new(),
        };
        let tl = spec.torque_limit;
        let coulomb = match per_joint::<N>(&raw.coulomb, "coulomb")? {
            Some(v) => nonneg(v, "coulomb")?,
            None => core::array::from_fn(|i| (FILE_FACTOR * file.coulomb[i]).max(COULOMB_SHARE * tl[i])),
        };
        let viscous = match per_joint::<N>(&raw.viscous, "viscous")? {
            Some(v) => nonneg(v, "viscous")?,
            None => core::array::from_fn(|i| (FILE_FACTOR * file.viscous[i]).max(VISCOUS_SHARE * tl[i])),
        };
        let disturbance = match per_joint::<N>(&raw.disturbance, "disturbance")? {
            Some(v) => nonneg(v, "disturbance")?,
            None => core::array::from_fn(|i| (FILE_FACTOR * file.disturbance[i]).max(DISTURBANCE_SHARE * tl[i])),
        };
        let lower = per_joint::<N>(&raw.lower, "lower")?.unwrap_or(file.lower);
        let upper = per_joint::<N>(&raw.upper, "upper")?.unwrap_or(file.upper);
        for i in 0..N {
            if !(lower[i].is_finite() && upper[i].is_finite() && lower[i] < upper[i]) {
                return Err(ScenarioError::invalid(
                    format!("design.lower[{i}]"),
                    format!("[{}, {}]: expected finite limits with lower < upper", lower[i], upper[i]),
                ));
            }
        }
        let velocity = per_joint::<N>(&raw.velocity, "velocity")?.unwrap_or(file.velocity);
        if let Some(i) = velocity.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(ScenarioError::invalid(
                format!("design.velocity[{i}]"),
                format!("{}: expected a finite speed limit > 0 rad/s", velocity[i]),
            ));
        }
        let f = spec.faults;
        let rs = raw.sensors.clone().unwrap_or_default();
        let resolution = rs.resolution.unwrap_or(match f {
            Some(f) if f.counts_per_rev > 0.0 => core::f64::consts::TAU / f.counts_per_rev,
            Some(_) => 0.0,
            None => Sensors::DEFAULT.resolution,
        });
        let noise = rs.noise.unwrap_or(f.map_or(Sensors::DEFAULT.noise, |f| f.noise_q));
        let delay = rs.delay.unwrap_or(f.map_or(Sensors::DEFAULT.delay, |f| f.delay));
        let loss = rs.loss.unwrap_or(f.map_or(Sensors::DEFAULT.loss, |f| f.loss_probability));
        for (k, v, hi) in [("resolution", resolution, 0.1), ("noise", noise, 0.1), ("loss", loss, 0.5)] {
            if !(v.is_finite() && (0.0..=hi).contains(&v)) {
                return Err(ScenarioError::invalid(
                    format!("design.sensors.{k}"),
                    format!("{v}: expected 0 <= {k} <= {hi}"),
                ));
            }
        }
        if delay > crate::faults::MAX_DELAY {
            return Err(ScenarioError::invalid(
                "design.sensors.delay",
                format!("{delay}: expected at most {} samples", crate::faults::MAX_DELAY),
            ));
        }
        let roughness = raw.roughness.unwrap_or(1.0);
        if !(roughness.is_finite() && roughness > 0.0) {
            return Err(ScenarioError::invalid(
                "design.roughness",
                format!("{roughness}: expected a finite value > 0 N·m"),
            ));
        }
        let runs = raw.runs.unwrap_or(200);
        if !(1..=100_000).contains(&runs) {
            return Err(ScenarioError::invalid("design.runs", format!("{runs}: expected 1 to 100000 runs")));
        }
        let ts = spec.sim.ts;
        let plant_dt = raw.plant_dt.unwrap_or(ts / VERIFY_SUBSTEPS);
        let steps = ts / plant_dt;
        if !(plant_dt.is_finite() && plant_dt > 0.0 && plant_dt <= ts && (steps - steps.round()).abs() < 1e-6) {
            return Err(ScenarioError::invalid(
                "design.plant_dt",
                format!("{plant_dt}: expected a step > 0 that divides Ts = {ts} s"),
            ));
        }
        Ok(Self {
            mass_scale: range(raw.mass_scale, SCALE, "mass_scale", f64::MIN_POSITIVE)?,
            inertia_scale: range(raw.inertia_scale, SCALE, "inertia_scale", f64::MIN_POSITIVE)?,
            armature_scale: range(raw.armature_scale, SCALE, "armature_scale", 0.0)?,
            payload_mass: range(raw.payload_mass, [0.0, file.payload_mass_max], "payload_mass", 0.0)?,
            payload_com: {
                let c = raw.payload_com.unwrap_or(PAYLOAD_COM);
                if (0..3).any(|k| !(c[0][k].is_finite() && c[1][k].is_finite() && c[0][k] <= c[1][k])) {
                    return Err(ScenarioError::invalid(
                        "design.payload_com",
                        format!("{c:?}: expected [lo, hi] corners, lo <= hi"),
                    ));
                }
                c
            },
            coulomb,
            viscous,
            disturbance,
            lower,
            upper,
            velocity,
            sensors: Sensors { resolution, noise, delay, loss },
            roughness,
            runs,
            seed: raw.seed.unwrap_or(1),
            plant_dt,
            stated,
        })
    }

    /// The position measurement error the observer sees: noise plus half a count (rad).
    pub fn position_error(&self) -> f64 {
        self.sensors.noise + 0.5 * self.sensors.resolution
    }
}

//! From a document to a validated scenario of `N` joints: the plant, the initial state, the
//! signals, and the controller composed part by part.

use super::doc::{de, join, without};
use super::error::{Cause, ScenarioError};
use super::joints::{Arrays, Count, Counted, Models, same};
use super::kinds;
use super::parts::{
    ControllerSlot, DynAntiBacklash, DynController, DynModel, ModelSlot, PartContext, PartError, PartKind, Registry,
    Slot, VelocitySlot,
};
use super::spec::*;
use crate::faults::FaultConfig;
#[cfg(feature = "urdf")]
use crate::plant::friction::StribeckFriction;
use crate::signal::Signal;
use ppsmc::antibacklash::{Apdmab, ApdmabParams, Direction, FixedOffset};
use ppsmc::controller::{Controller, Drive, RobustTerm};
use ppsmc::error::ParamError;
use ppsmc::model::DiagonalInertia;
use ppsmc::model::reflected::ReflectedInertia;
use ppsmc::model::two_link::{TwoLink, TwoLinkParams};
use ppsmc::observer::AsmdoParams;
use ppsmc::performance::{ExponentialPpf, PpfParams};
use ppsmc::reaching::FastTsmParams;
use ppsmc::state::JointState;
use ppsmc::surface::NftsmParams;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
#[cfg(feature = "urdf")]
use std::path::Path;
use std::path::PathBuf;

use toml::{Table, Value};

/// The largest joint count a scenario can have (dual-motor joints: up to this many joints,
/// twice as many motors).
pub const MAX_JOINTS: usize = 7;

/// Where relative paths in a document are resolved, and the user parts it may name.
#[derive(Clone, Debug)]
pub(crate) struct Context {
    pub base_dir: PathBuf,
    pub registry: Registry,
}

/// A URDF speed limit of 0 or above this (rad/s) is taken for a placeholder: not checked, not
/// designed for.
#[cfg(feature = "urdf")]
pub(crate) const PLACEHOLDER_SPEED: f64 = 100.0;
/// A URDF effort at or above this (N·m) is taken for a placeholder.
#[cfg(feature = "urdf")]
pub(crate) const PLACEHOLDER_EFFORT: f64 = 1000.0;

/// A serial chain loaded from URDF, with what the scenario needs of the file.
#[derive(Clone, Debug)]
pub struct UrdfPlant<const N: usize> {
    /// The `[plant]` (or `[plant.load]`) section.
    pub spec: UrdfPlantSpec<N>,
    /// The file as resolved.
    pub path: PathBuf,
    /// The chain as loaded (URDF friction, no armature, no payload).
    #[cfg(feature = "urdf")]
    pub chain: ppsmc_dynamics::SerialChain<f64, N>,
    /// The moving joints' names, base to tip.
    pub joint_names: [String; N],
    /// The URDF `<limit effort>` per joint (0 where the file has none).
    pub efforts: [f64; N],
    /// The URDF `<limit velocity>` per joint (0 where the file has none).
    pub velocities: [f64; N],
}

/// A rigid plant (or the load of dual-motor joints).
#[derive(Clone, Debug)]
#[non_exhaustive]
pub enum Rigid<const N: usize> {
    /// The paper's arm (`N = 2`).
    TwoLinkArm(TwoLinkArmSpec),
    /// A serial chain from URDF.
    Urdf(Box<UrdfPlant<N>>),
    /// A load inertia (`N = 1`, dual-motor loads only).
    Inertia(InertiaLoadSpec),
}

/// The plant of a scenario.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub enum PlantN<const N: usize> {
    /// Joints driven directly.
    Rigid(Rigid<N>),
    /// Dual-motor joints on a rigid load.
    DualMotor {
        /// The load.
        load: Rigid<N>,
        /// The gear trains.
        gears: GearsSpec<N>,
    },
}

/// A validated scenario of `N` joints (typed; a [`super::Scenario`] holds one).
#[derive(Clone, Debug)]
pub struct Spec<const N: usize> {
    /// Name in summaries and file names.
    pub name: String,
    /// Free text.
    pub description: String,
    /// Timing.
    pub sim: SimSection,
    /// What is recorded.
    pub output: OutputSpec,
    /// What runs are scored against.
    pub score: ScoreSpec<N>,
    /// Torque limit per joint (both motors of a dual-motor joint).
    pub torque_limit: [f64; N],
    /// The plant.
    pub plant: PlantN<N>,
    /// Initial joint state.
    pub initial: JointState<f64, N>,
    /// Desired trajectory per joint.
    pub reference: [Signal; N],
    /// Disturbance torque per joint (N·m), times `disturbance_scale`.
    pub disturbance: [Signal; N],
    /// Factor on the disturbance torque per joint.
    pub disturbance_scale: [f64; N],
    /// Sensor and drive faults (`None`: ideal).
    pub faults: Option<FaultConfig>,
    /// The `[controller]` table as written.
    pub controller: Table,
    pub(crate) context: Context,
}

impl<const N: usize> Spec<N> {
    /// The drive every controller gets: `Ts` from `[sim]`, the torque limit.
    pub fn drive(&self) -> Drive<f64, N> {
        Drive { ts: self.sim.ts, torque_limit: self.torque_limit }
    }

    /// `true` for dual-motor joints.
    pub fn is_dual_motor(&self) -> bool {
        matches!(self.plant, PlantN::DualMotor { .. })
    }

    /// Coordinates the controller sees (`2N` for dual-motor joints).
    pub fn coordinates(&self) -> usize {
        if self.is_dual_motor() { 2 * N } else { N }
    }
}

pub(crate) fn param(path: &str, e: ParamError) -> ScenarioError {
    // A field of a per-joint table (`friction[1].stribeck_velocity`): the index follows the table.
    let field = match (e.joint, e.name.split_once('.')) {
        (Some(i), Some((table, rest))) if !table.contains('[') => join(path, &format!("{table}[{i}].{rest}")),
        _ => join(path, &e.path().to_string()),
    };
    ScenarioError::at(field, Cause::Param(e))
}

fn part_err(path: &str, e: PartError) -> ScenarioError {
    let field = match &e.field {
        Some(f) => join(path, f),
        None => path.to_string(),
    };
    ScenarioError::at(field, Cause::Part(e))
}

/// Deserialises the value at `path` of a table (absent: `None`).
pub(crate) fn field<T: DeserializeOwned>(t: &Table, key: &str, path: &str) -> Result<Option<T>, ScenarioError> {
    match t.get(key) {
        None => Ok(None),
        Some(v) => de_at(v.clone(), &join(path, key)).map(Some),
    }
}

/// Deserialises `v`, naming the field by `path` plus serde's path inside it.
pub(crate) fn de_at<T: DeserializeOwned>(v: Value, path: &str) -> Result<T, ScenarioError> {
    de(v).map_err(|e| ScenarioError::at(join(path, &e.path), Cause::Format(e.message)))
}

pub(crate) fn table_at<'a>(t: &'a Table, key: &str, path: &str) -> Result<Option<&'a Table>, ScenarioError> {
    match t.get(key) {
        None => Ok(None),
        Some(Value::Table(x)) => Ok(Some(x)),
        Some(other) => Err(ScenarioError::invalid(
            join(path, key),
            format!("invalid type: {}, expected a table", other.type_str()),
        )),
    }
}

pub(crate) fn kind_of(t: &Table, path: &str, default: &str) -> Result<String, ScenarioError> {
    match t.get("kind") {
        None => Ok(default.to_string()),
        Some(Value::String(s)) => Ok(s.clone()),
        Some(other) => Err(ScenarioError::invalid(
            join(path, "kind"),
            format!("invalid type: {}, expected a string", other.type_str()),
        )),
    }
}

fn unknown_kind(
    path: &str,
    what: &str,
    kind: &str,
    known: &[&str],
    registry: &Registry,
    pk: PartKind,
) -> ScenarioError {
    let names: Vec<String> = known.iter().map(|s| format!("`{s}`")).collect();
    let counts = registry.counts(pk, kind);
    if !counts.is_empty() {
        return ScenarioError::invalid(
            join(path, "kind"),
            format!("{what} `{kind}` is registered for {counts:?} joints only"),
        );
    }
    let registered = registry.names(pk);
    let tail = if registered.is_empty() {
        "or a part registered from Rust".to_string()
    } else {
        let r: Vec<String> = registered.iter().map(|s| format!("`{s}`")).collect();
        format!("or a registered {} (here: {})", pk.section(), r.join(", "))
    };
    ScenarioError::invalid(
        join(path, "kind"),
        format!("unknown {what} `{kind}`, expected one of {} {tail}", names.join(", ")),
    )
}

/// Serialises a parameter struct, overlays the keys the file gives and deserialises the result:
/// how presets and defaults that depend on the plant are applied. The file's own keys are
/// first deserialised alone, so a type error is reported where the file has it.
pub(crate) fn resolve<T: Serialize + DeserializeOwned>(base: &T, user: &Table, path: &str) -> Result<T, ScenarioError> {
    let Ok(Value::Table(mut b)) = Value::try_from(base) else {
        return Err(ScenarioError::invalid(path, "internal: parameters do not serialise to a table"));
    };
    // Alone first: unknown fields and types, at the file's path.
    for (k, v) in user {
        let mut probe = b.clone();
        probe.insert(k.clone(), v.clone());
        de_at::<T>(Value::Table(probe), path)?;
    }
    for (k, v) in user {
        b.insert(k.clone(), v.clone());
    }
    de_at(Value::Table(b), path)
}

pub(crate) fn paper_arm_plant<const N: usize>(p: &PlantN<N>) -> bool {
    N == 2 && matches!(p, PlantN::Rigid(Rigid::TwoLinkArm(_)))
}

/// Counts the joints of the plant table (before the typed parse).
pub(crate) fn joints_of(plant: &Table, ctx: &Context, path: &str) -> Result<usize, ScenarioError> {
    let kind = kind_of(plant, path, "two_link_arm")?;
    match kind.as_str() {
        "two_link_arm" => Ok(2),
        "inertia" if path.ends_with("load") => Ok(1),
        "urdf" => urdf_joints(plant, ctx, path),
        "dual_motor" if path == "plant" => {
            let load = table_at(plant, "load", path)?
                .ok_or_else(|| ScenarioError::invalid("plant.load", "dual-motor joints need a load: [plant.load]"))?;
            joints_of(load, ctx, "plant.load")
        }
        _ => Err(unknown_plant(path, &kind)),
    }
}

#[cfg(feature = "urdf")]
fn urdf_text(t: &Table, ctx: &Context, path: &str) -> Result<(PathBuf, String), ScenarioError> {
    let file: String = field(t, "urdf", path)?
        .ok_or_else(|| ScenarioError::invalid(join(path, "urdf"), "missing field `urdf` (the URDF file)"))?;
    let p = if Path::new(&file).is_absolute() { PathBuf::from(&file) } else { ctx.base_dir.join(&file) };
    // A regular file below the size limit only: never a FIFO or a device (`/dev/zero`).
    let text = crate::files::read_text(&p)
        .map_err(|e| ScenarioError::invalid(join(path, "urdf"), format!("cannot read URDF `{}`: {e}", p.display())))?;
    if file.ends_with(".xacro") || text.contains("<xacro:") {
        return Err(ScenarioError::invalid(
            join(path, "urdf"),
            format!(
                "`{}` is a xacro file, not URDF: expand it first (`xacro {file} > robot.urdf`) and name the .urdf",
                p.display()
            ),
        ));
    }
    Ok((p, text))
}

/// A URDF that does not give the chain, reported at the key that chose it: a base or tip that
/// is no link (with the file's links), a branch (with the key that welds it).
#[cfg(feature = "urdf")]
fn urdf_error(path: &str, text: &str, tip: &str, e: ppsmc_dynamics::urdf::UrdfError) -> ScenarioError {
    use ppsmc_dynamics::urdf::UrdfError;
    let links = || -> String {
        match urdf_rs::read_from_string(text) {
            Ok(r) => {
                let names: Vec<String> = r.links.iter().map(|l| format!("`{}`", l.name)).collect();
                format!("; the URDF's links: {}", names.join(", "))
            }
            Err(_) => String::new(),
        }
    };
    match &e {
        UrdfError::MissingLink { link, joint: None } => {
            let key = if link == tip { "tip" } else { "base" };
            ScenarioError::invalid(join(path, key), format!("link `{link}` does not exist{}", links()))
        }
        UrdfError::NotConnected { base, tip } => ScenarioError::invalid(
            join(path, "tip"),
            format!("tip link `{tip}` is not below base link `{base}`{}", links()),
        ),
        UrdfError::NonSerial { joint, link } => ScenarioError::invalid(
            join(path, "branches"),
            format!(
                "non-serial chain: moving joint `{joint}` branches off chain link `{link}`; \
                 write branches = \"lock_at_zero\" to weld such branches at position 0"
            ),
        ),
        _ => ScenarioError::at(join(path, "urdf"), Cause::Urdf(e)),
    }
}

#[cfg(feature = "urdf")]
fn urdf_options(t: &Table, path: &str) -> Result<(String, String, Branches, f64), ScenarioError> {
    let base: String = field(t, "base", path)?
        .ok_or_else(|| ScenarioError::invalid(join(path, "base"), "missing field `base` (the chain's base link)"))?;
    let tip: String = field(t, "tip", path)?
        .ok_or_else(|| ScenarioError::invalid(join(path, "tip"), "missing field `tip` (the chain's tip link)"))?;
    let br: Branches = field(t, "branches", path)?.unwrap_or_default();
    let sm: f64 = field(t, "coulomb_smoothing", path)?.unwrap_or(0.01);
    Ok((base, tip, br, sm))
}

#[cfg(feature = "urdf")]
fn chain_opts<'a>(base: &'a str, tip: &'a str, br: Branches, sm: f64) -> ppsmc_dynamics::urdf::ChainOptions<'a> {
    use ppsmc_dynamics::urdf::{BranchPolicy, ChainOptions};
    let mut o = ChainOptions::new(base, tip).branches(match br {
        Branches::Reject => BranchPolicy::Reject,
        Branches::LockAtZero => BranchPolicy::LockAtZero,
    });
    o.coulomb_smoothing = sm;
    o
}

#[cfg(feature = "urdf")]
fn urdf_joints(t: &Table, ctx: &Context, path: &str) -> Result<usize, ScenarioError> {
    use ppsmc_dynamics::urdf::{UrdfError, load_str};
    let (_, text) = urdf_text(t, ctx, path)?;
    let (base, tip, br, sm) = urdf_options(t, path)?;
    match load_str::<1>(&text, &chain_opts(&base, &tip, br, sm)) {
        Ok(_) => Ok(1),
        Err(UrdfError::JointCount { found, .. }) => Ok(found),
        Err(e) => Err(urdf_error(path, &text, &tip, e)),
    }
}

#[cfg(not(feature = "urdf"))]
fn urdf_joints(_t: &Table, _ctx: &Context, path: &str) -> Result<usize, ScenarioError> {
    Err(ScenarioError::invalid(join(path, "kind"), "URDF plants need ppsmc-sim's feature `urdf`"))
}

#[cfg(feature = "urdf")]
fn load_urdf<const N: usize>(t: &Table, ctx: &Context, path: &str) -> Result<UrdfPlant<N>, ScenarioError> {
    let spec: UrdfPlantSpec<N> = de_at(Value::Table(t.clone()), path)?;
    let (file, text) = urdf_text(t, ctx, path)?;
    let opts = chain_opts(&spec.base, &spec.tip, spec.branches, spec.coulomb_smoothing);
    let chain = ppsmc_dynamics::urdf::load_str::<N>(&text, &opts).map_err(|e| urdf_error(path, &text, &spec.tip, e))?;
    let robot = urdf_rs::read_from_string(&text)
        .map_err(|e| ScenarioError::invalid(join(path, "urdf"), format!("malformed URDF: {e}")))?;
    let efforts = core::array::from_fn(|i| {
        robot.joints.iter().find(|j| j.name == chain.joint_names[i]).map(|j| j.limit.effort).unwrap_or(0.0)
    });
    let velocities = core::array::from_fn(|i| {
        robot.joints.iter().find(|j| j.name == chain.joint_names[i]).map(|j| j.limit.velocity).unwrap_or(0.0)
    });
    let plant = UrdfPlant { spec, path: file, chain: chain.model, joint_names: chain.joint_names, efforts, velocities };
    // The true chain must build (armature, payload, friction, gravity).
    truth_chain(&plant, path)?;
    Ok(plant)
}

#[cfg(not(feature = "urdf"))]
fn load_urdf<const N: usize>(_t: &Table, _ctx: &Context, path: &str) -> Result<UrdfPlant<N>, ScenarioError> {
    Err(ScenarioError::invalid(join(path, "kind"), "URDF plants need ppsmc-sim's feature `urdf`"))
}

#[cfg(feature = "urdf")]
pub(crate) fn link_inertial(p: &PayloadSpec) -> ppsmc_dynamics::LinkInertial<f64> {
    ppsmc_dynamics::LinkInertial::new(p.mass, p.com, p.inertia)
}

/// The true chain of a URDF plant: armature, payload, gravity, with or without URDF friction.
#[cfg(feature = "urdf")]
pub(crate) fn truth_chain<const N: usize>(
    u: &UrdfPlant<N>,
    path: &str,
) -> Result<ppsmc_dynamics::SerialChain<f64, N>, ScenarioError> {
    let s = &u.spec;
    let mut c = if s.joint_friction { u.chain } else { u.chain.without_joint_terms() };
    if s.mass_scale != 1.0 || s.inertia_scale != 1.0 {
        c = c
            .scaled([s.mass_scale; N], [s.inertia_scale; N])
            .map_err(|e| param(&join(path, "mass_scale"), e.renamed("")))?;
    }
    if let Some(a) = s.armature {
        c = c.with_armature(a).map_err(|e| param(&join(path, "armature"), e.renamed("")))?;
    }
    if let Some(g) = s.gravity {
        c = c.with_gravity(g).map_err(|e| param(&join(path, "gravity"), e.renamed("")))?;
    }
    if let Some(p) = &s.payload {
        c = c.with_payload(Some(link_inertial(p))).map_err(|e| param(&join(path, "payload"), e))?;
    }
    Ok(c)
}

fn rigid<const N: usize>(t: &Table, ctx: &Context, path: &str, load: bool) -> Result<Rigid<N>, ScenarioError> {
    let kind = kind_of(t, path, "two_link_arm")?;
    let rest = without(t, &["kind"]);
    match kind.as_str() {
        "two_link_arm" => {
            let s: TwoLinkArmSpec = de_at(Value::Table(rest), path)?;
            check_two_link(&s, path)?;
            Ok(Rigid::TwoLinkArm(s))
        }
        "urdf" => Ok(Rigid::Urdf(Box::new(load_urdf::<N>(&rest, ctx, path)?))),
        "inertia" if load => {
            let s: InertiaLoadSpec = de_at(Value::Table(rest), path)?;
            ppsmc::check::positive("inertia", s.inertia).map_err(|e| param(path, e))?;
            s.friction.validate().map_err(|e| param(&join(path, "friction"), e))?;
            Ok(Rigid::Inertia(s))
        }
        _ => Err(unknown_plant(path, &kind)),
    }
}

fn unknown_plant(path: &str, kind: &str) -> ScenarioError {
    let all = if path == "plant" { kinds::plants() } else { kinds::loads() };
    let known: Vec<String> = kinds::names(&all).iter().map(|s| format!("`{s}`")).collect();
    ScenarioError::invalid(
        join(path, "kind"),
        format!("unknown plant kind `{kind}`, expected one of {}", known.join(", ")),
    )
}

fn check_two_link(s: &TwoLinkArmSpec, path: &str) -> Result<(), ScenarioError> {
    if let Some(p) = &s.payload {
        if !(p.link == 1 || p.link == 2) {
            return Err(ScenarioError::invalid(
                join(path, "payload.link"),
                format!("link {} of a 2-link arm: expected 1 or 2", p.link),
            ));
        }
        ppsmc::check::nonnegative("mass", p.mass).map_err(|e| param(&join(path, "payload"), e))?;
    }
    crate::plant::two_link_arm::TwoLinkArm::new(two_link_params(s), crate::plant::NoDisturbance)
        .map(|_| ())
        .map_err(|e| param(path, e))
}

/// The true arm's parameters: links plus the payload, the inertia error, friction, gravity.
pub(crate) fn two_link_params(s: &TwoLinkArmSpec) -> crate::plant::two_link_arm::TwoLinkArmParams {
    let mut links = s.links;
    if let Some(p) = &s.payload {
        match p.link {
            1 => links.m1 += p.mass,
            _ => links.m2 += p.mass,
        }
    }
    crate::plant::two_link_arm::TwoLinkArmParams {
        links,
        inertia_error: s.inertia_error,
        friction: s.friction,
        gravity: s.gravity,
    }
}

/// One wrapper for `[f64; N]` fields of the top level.
#[derive(Deserialize)]
#[serde(transparent, bound = "")]
struct Arr<const N: usize>(#[serde(with = "ppsmc::serde_arrays")] [f64; N]);

const TOP: [&str; 14] = [
    "name",
    "description",
    "torque_limit",
    "disturbance_scale",
    "sim",
    "plant",
    "initial",
    "reference",
    "disturbance",
    "faults",
    "controller",
    "score",
    "output",
    "design",
];

pub(crate) fn check_top(doc: &Table) -> Result<(), ScenarioError> {
    for k in doc.keys() {
        if !TOP.contains(&k.as_str()) {
            let known: Vec<String> = TOP.iter().map(|s| format!("`{s}`")).collect();
            return Err(ScenarioError::at(
                k.clone(),
                Cause::Format(format!("unknown field `{k}`, expected one of {}", known.join(", "))),
            ));
        }
    }
    Ok(())
}

fn signals<const N: usize>(doc: &Table, key: &str) -> Result<Option<[Signal; N]>, ScenarioError> {
    let Some(v) = doc.get(key) else { return Ok(None) };
    let list: Vec<Signal> = de_at(v.clone(), key)?;
    if list.len() != N {
        return Err(ScenarioError::invalid(
            key,
            format!("expected {N} tables [[{key}]] (one per joint: the plant has {N}), found {}", list.len()),
        ));
    }
    for (i, s) in list.iter().enumerate() {
        s.validate().map_err(|e| ScenarioError::at(format!("{key}[{i}].{}", e.field), Cause::Signal(e)))?;
    }
    Ok(Some(core::array::from_fn(|i| list[i].clone())))
}

/// Parses and validates a document for `N` joints (known from the plant).
pub(crate) fn parse_n<const N: usize>(doc: &Table, ctx: &Context) -> Result<Spec<N>, ScenarioError>
where
    Count<N>: Counted<N>,
{
    let name: String = field(doc, "name", "")?.unwrap_or_else(|| "scenario".into());
    let description: String = field(doc, "description", "")?.unwrap_or_default();
    let sim: SimSection = field(doc, "sim", "")?.unwrap_or_default();
    let output: OutputSpec = field(doc, "output", "")?.unwrap_or_default();
    if output.every == 0 {
        return Err(ScenarioError::invalid("output.every", "keep every k-th sample: expected an integer >= 1"));
    }
    let score: ScoreSpec<N> = field(doc, "score", "")?.unwrap_or_default();
    if let Some(f) = &score.funnel {
        ExponentialPpf::new(*f).map_err(|e| param("score.funnel", e))?;
    }
    let empty = Table::new();
    let plant_t = table_at(doc, "plant", "")?.unwrap_or(&empty);
    let plant = match kind_of(plant_t, "plant", "two_link_arm")?.as_str() {
        "dual_motor" => {
            let load_t = table_at(plant_t, "load", "plant")?
                .ok_or_else(|| ScenarioError::invalid("plant.load", "dual-motor joints need a load: [plant.load]"))?;
            let load = rigid::<N>(load_t, ctx, "plant.load", true)?;
            let gears: GearsSpec<N> = de_at(Value::Table(without(plant_t, &["kind", "load"])), "plant")?;
            for (side, g) in [("primary", &gears.primary), ("auxiliary", &gears.auxiliary)] {
                for (i, gp) in g.iter().enumerate() {
                    gp.validate().map_err(|e| param(&format!("plant.{side}[{i}]"), e))?;
                }
            }
            PlantN::DualMotor { load, gears }
        }
        _ => PlantN::Rigid(rigid::<N>(plant_t, ctx, "plant", false)?),
    };
    let paper = paper_arm_plant(&plant);
    let load = match &plant {
        PlantN::Rigid(r) | PlantN::DualMotor { load: r, .. } => r,
    };
    let torque_limit: [f64; N] = match doc.get("torque_limit") {
        Some(v) => de_at::<Arr<N>>(v.clone(), "torque_limit")?.0,
        None => match load {
            Rigid::Urdf(u) => {
                if let Some(i) = u.efforts.iter().position(|&e| !(e > 0.0 && e.is_finite())) {
                    return Err(ScenarioError::invalid(
                        "torque_limit",
                        format!(
                            "missing: the URDF gives no effort limit for joint `{}` (index {i}); write torque_limit = [..] ({N} values)",
                            u.joint_names[i]
                        ),
                    ));
                }
                u.efforts
            }
            _ => [50.0; N],
        },
    };
    let disturbance_scale: [f64; N] =
        field::<PerJoint<N>>(doc, "disturbance_scale", "")?.map(|p| p.get()).unwrap_or([1.0; N]);
    if let Some(i) = disturbance_scale.iter().position(|v| !v.is_finite()) {
        return Err(ScenarioError::invalid(
            "disturbance_scale",
            format!("must be finite, got {}", disturbance_scale[i]),
        ));
    }
    let initial: Option<InitialSpec<N>> = field(doc, "initial", "")?;
    let reference = signals::<N>(doc, "reference")?;
    let disturbance = signals::<N>(doc, "disturbance")?;
    let faults: Option<FaultConfig> = field(doc, "faults", "")?;
    if let Some(f) = &faults {
        f.validate_for(N).map_err(|e| param("faults", e))?;
    }
    let controller = table_at(doc, "controller", "")?.cloned().unwrap_or_default();
    // Defaults: the paper's Section 4.1 on its arm; elsewhere hold the initial pose, no disturbance.
    let (reference, disturbance, q0) = if paper {
        let internal = || ScenarioError::invalid("plant", "internal: the paper's arm has 2 joints");
        let r = same::<Arrays<Signal>, 2, N>(paper_signals().0).ok_or_else(internal)?;
        let d = same::<Arrays<Signal>, 2, N>(paper_signals().1).ok_or_else(internal)?;
        let q = same::<Arrays<f64>, 2, N>([1.2, 0.8]).ok_or_else(internal)?;
        (reference.unwrap_or(r), disturbance.unwrap_or(d), q)
    } else {
        let q_init = initial.and_then(|i| i.q);
        let r = reference.unwrap_or_else(|| q_init.unwrap_or([0.0; N]).map(Signal::constant));
        let q0 = core::array::from_fn(|i| r[i].eval(0.0).0);
        (r, disturbance.unwrap_or_else(|| core::array::from_fn(|_| Signal::default())), q0)
    };
    let initial =
        JointState { q: initial.and_then(|i| i.q).unwrap_or(q0), dq: initial.and_then(|i| i.dq).unwrap_or([0.0; N]) };
    for (which, v) in [("q", &initial.q), ("dq", &initial.dq)] {
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(ScenarioError::invalid(
                format!("initial.{which}[{i}]"),
                format!("must be finite, got {}", v[i]),
            ));
        }
    }
    let spec = Spec {
        name,
        description,
        sim,
        output,
        score,
        torque_limit,
        plant,
        initial,
        reference,
        disturbance,
        disturbance_scale,
        faults,
        controller,
        context: ctx.clone(),
    };
    check_timing(&spec)?;
    if spec.is_dual_motor() && spec.initial.dq != [0.0; N] {
        return Err(ScenarioError::invalid(
            "initial.dq",
            "dual-motor joints start at rest (every pinion on its flank)",
        ));
    }
    Ok(spec)
}

/// The paper's Section 4.1 signals: printed references, eq 49.
pub(crate) fn paper_signals() -> ([Signal; 2], [Signal; 2]) {
    use core::f64::consts::PI;
    (
        [
            Signal::default().plus_sin(1.0, 1.0).plus_cos(1.0, 2.0),
            Signal::default().plus_sin(1.0, 2.0).plus_cos(1.0, 1.0),
        ],
        [
            Signal::default().plus_sin(1.0, 0.2 * PI).plus_sin(0.15, 2.0 * PI).plus_pulse(1.0, 1.2, 10.0),
            Signal::default().plus_sin(1.5, 0.25 * PI).plus_pulse(1.0, 1.2, 4.0),
        ],
    )
}

fn check_timing<const N: usize>(s: &Spec<N>) -> Result<(), ScenarioError> {
    let drive = s.drive();
    drive.validate().map_err(|e| match e.name {
        "ts" => param("sim", e),
        _ => param("", e),
    })?;
    s.sim.config().schedule(s.sim.ts).map_err(|e| {
        let field = match &e {
            crate::simulator::SimError::Config { field, .. } => format!("sim.{field}"),
            crate::simulator::SimError::ControllerPeriod { .. } => "sim.ts".to_string(),
            _ => "sim.plant_dt".to_string(),
        };
        ScenarioError::at(field, Cause::Sim(e))
    })?;
    Ok(())
}

/// Which motors a dual-motor controller side drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Side {
    Primary,
    Auxiliary,
}

/// What building a controller needs besides its table.
pub(crate) struct Ctl<'a, const N: usize> {
    pub spec: &'a Spec<N>,
    pub side: Option<Side>,
}

/// A controller built from its table.
pub(crate) struct BuiltController<const N: usize> {
    pub controller: DynController<N>,
    /// Its nominal model (Φ is recorded against it).
    pub model: DynModel<N>,
    /// Its own exponential funnel, if it has one (the default scoring funnel).
    pub funnel: Option<PpfParams<f64, N>>,
}

pub(crate) fn ctx_of<const N: usize>(spec: &Spec<N>) -> PartContext<N> {
    PartContext { ts: spec.sim.ts, torque_limit: spec.torque_limit }
}

/// `mass_scale = 0.85` or `[..]` per joint.
#[derive(Deserialize, Clone, Copy)]
#[serde(untagged, bound = "")]
enum PerJoint<const N: usize> {
    All(f64),
    Each(#[serde(with = "ppsmc::serde_arrays")] [f64; N]),
}

impl<const N: usize> PerJoint<N> {
    fn get(&self) -> [f64; N] {
        match *self {
            PerJoint::All(v) => [v; N],
            PerJoint::Each(v) => v,
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, bound = "")]
struct ModelSpec<const N: usize> {
    #[serde(default, rename = "kind")]
    _kind: Option<String>,
    links: Option<TwoLinkParams>,
    urdf: Option<String>,
    base: Option<String>,
    tip: Option<String>,
    #[serde(default)]
    #[cfg_attr(not(feature = "urdf"), allow(dead_code))]
    branches: Branches,
    #[serde(default, with = "opt_array")]
    inertia: Option<[f64; N]>,
    mass_scale: Option<PerJoint<N>>,
    inertia_scale: Option<PerJoint<N>>,
    payload: Option<toml::Value>,
    #[serde(default, with = "opt_array")]
    armature: Option<[f64; N]>,
    #[serde(default)]
    joint_terms: bool,
    reflected: Option<ReflectedSpec<N>>,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields, bound = "")]
struct ReflectedSpec<const N: usize> {
    #[serde(default = "half")]
    share: f64,
    #[serde(default, with = "opt_array")]
    motor_inertia: Option<[f64; N]>,
}

fn half() -> f64 {
    0.5
}

/// `[controller.model]`: what the controller knows, apart from the truth (the kinds of
/// [`kinds::models`], which share their keys, or a registered model).
pub(crate) fn model_of<const N: usize>(t: Option<&Table>, path: &str, cx: &Ctl<N>) -> Result<DynModel<N>, ScenarioError>
where
    Count<N>: Counted<N>,
{
    let empty = Table::new();
    let t = t.unwrap_or(&empty);
    let kind = kind_of(t, path, "plant")?;
    let spec = cx.spec;
    let builtin = kinds::names(&kinds::models::<N>());
    if !builtin.contains(&kind.as_str()) {
        let rest = Value::Table(without(t, &["kind"]));
        return match spec.context.registry.build::<ModelSlot, N>(&kind, &rest, (), &ctx_of(spec)) {
            Some(r) => r.map_err(|e| part_err(path, e)),
            None => Err(unknown_kind(path, "model", &kind, &builtin, &spec.context.registry, PartKind::Model)),
        };
    }
    let m: ModelSpec<N> = de_at(Value::Table(t.clone()), path)?;
    let load = match &spec.plant {
        PlantN::Rigid(r) | PlantN::DualMotor { load: r, .. } => r,
    };
    let scale = |p: &Option<PerJoint<N>>| p.map(|x| x.get()).unwrap_or([1.0; N]);
    let (ms, is) = (scale(&m.mass_scale), scale(&m.inertia_scale));
    let allow = |ok: bool, key: &str, what: &str| -> Result<(), ScenarioError> {
        if ok { Ok(()) } else { Err(ScenarioError::invalid(join(path, key), format!("not used by a {what} model"))) }
    };
    let base: DynModel<N> = match (kind.as_str(), load) {
        ("two_link", _) | ("plant", Rigid::TwoLinkArm(_)) => {
            allow(m.urdf.is_none() && m.base.is_none() && m.tip.is_none(), "urdf", "two-link")?;
            allow(m.armature.is_none() && !m.joint_terms && m.inertia.is_none(), "armature", "two-link")?;
            if N != 2 {
                return Err(ScenarioError::invalid(
                    join(path, "kind"),
                    format!("a two-link model for a plant of {N} joints"),
                ));
            }
            let mut links = match (m.links, load) {
                (Some(l), _) => l,
                (None, Rigid::TwoLinkArm(s)) => s.links,
                (None, _) => {
                    return Err(ScenarioError::invalid(
                        join(path, "links"),
                        "missing: the plant is not the two-link arm",
                    ));
                }
            };
            let (ms2, is2) = (ms, is);
            if ms2 != [1.0; N] || is2 != [1.0; N] {
                links.m1 *= ms2[0];
                links.m2 *= ms2[1];
                links.i01 *= is2[0];
                links.i02 *= is2[1];
            }
            if let Some(p) = &m.payload {
                let p: TwoLinkPayload = de_at(p.clone(), &join(path, "payload"))?;
                match p.link {
                    1 => links.m1 += p.mass,
                    2 => links.m2 += p.mass,
                    l => {
                        return Err(ScenarioError::invalid(
                            join(path, "payload.link"),
                            format!("link {l}: expected 1 or 2"),
                        ));
                    }
                }
            }
            let tl = TwoLink::new(&links).map_err(|e| param(&join(path, "links"), e))?;
            let tl: TwoLink<f64> = tl;
            same::<Models, 2, N>(DynModel::<2>::new(tl)).ok_or_else(|| ScenarioError::invalid(path, "internal: N"))?
        }
        ("diagonal", _) => {
            let d = m
                .inertia
                .ok_or_else(|| ScenarioError::invalid(join(path, "inertia"), "missing field `inertia` (per joint)"))?;
            DynModel::new(DiagonalInertia::new(d).map_err(|e| param(path, e))?)
        }
        ("urdf", _) | ("plant", Rigid::Urdf(_)) => urdf_model(&m, load, path, cx, ms, is)?,
        ("plant", Rigid::Inertia(s)) => {
            DynModel::new(DiagonalInertia::new([s.inertia; N]).map_err(|e| param(path, e))?)
        }
        _ => return Err(ScenarioError::invalid(join(path, "kind"), format!("unknown model kind `{kind}`"))),
    };
    let reflected = match (m.reflected, cx.side) {
        (Some(r), _) => Some(r),
        (None, Some(_)) => Some(ReflectedSpec { share: 0.5, motor_inertia: None }),
        (None, None) => None,
    };
    match reflected {
        None => Ok(base),
        Some(r) => {
            let motor = match (r.motor_inertia, &spec.plant, cx.side) {
                (Some(m), _, _) => m,
                (None, PlantN::DualMotor { gears, .. }, Some(Side::Auxiliary)) => {
                    gears.auxiliary.map(|g| g.motor_inertia())
                }
                (None, PlantN::DualMotor { gears, .. }, _) => gears.primary.map(|g| g.motor_inertia()),
                (None, _, _) => {
                    return Err(ScenarioError::invalid(
                        join(path, "reflected.motor_inertia"),
                        "missing: the plant has no gear trains",
                    ));
                }
            };
            let rm = ReflectedInertia::new(base, motor, r.share).map_err(|e| param(&join(path, "reflected"), e))?;
            Ok(DynModel::new(rm))
        }
    }
}

#[cfg(feature = "urdf")]
fn urdf_model<const N: usize>(
    m: &ModelSpec<N>,
    load: &Rigid<N>,
    path: &str,
    cx: &Ctl<N>,
    ms: [f64; N],
    is: [f64; N],
) -> Result<DynModel<N>, ScenarioError> {
    let chain = match (&m.urdf, load) {
        (Some(file), _) => {
            let mut t = Table::new();
            t.insert("urdf".into(), Value::String(file.clone()));
            let (base, tip) = match load {
                Rigid::Urdf(u) => (u.spec.base.clone(), u.spec.tip.clone()),
                _ => (String::new(), String::new()),
            };
            t.insert("base".into(), Value::String(m.base.clone().unwrap_or(base)));
            t.insert("tip".into(), Value::String(m.tip.clone().unwrap_or(tip)));
            t.insert("branches".into(), Value::try_from(m.branches).unwrap_or(Value::String("reject".into())));
            load_urdf::<N>(&t, &cx.spec.context, path)?.chain
        }
        (None, Rigid::Urdf(u)) => u.chain,
        (None, _) => {
            return Err(ScenarioError::invalid(join(path, "urdf"), "missing field `urdf`: the plant has no URDF"));
        }
    };
    let mut c = if m.joint_terms { chain } else { chain.without_joint_terms() };
    if let Some(a) = m.armature {
        c = c.with_armature(a).map_err(|e| param(&join(path, "armature"), e.renamed("")))?;
    }
    if ms != [1.0; N] || is != [1.0; N] {
        c = c.scaled(ms, is).map_err(|e| param(path, e))?;
    }
    if let Some(p) = &m.payload {
        let p: PayloadSpec = de_at(p.clone(), &join(path, "payload"))?;
        c = c.with_payload(Some(link_inertial(&p))).map_err(|e| param(&join(path, "payload"), e))?;
    }
    Ok(DynModel::new(c))
}

#[cfg(not(feature = "urdf"))]
fn urdf_model<const N: usize>(
    _m: &ModelSpec<N>,
    _load: &Rigid<N>,
    path: &str,
    _cx: &Ctl<N>,
    _ms: [f64; N],
    _is: [f64; N],
) -> Result<DynModel<N>, ScenarioError> {
    Err(ScenarioError::invalid(join(path, "kind"), "URDF models need ppsmc-sim's feature `urdf`"))
}

pub(crate) fn registered<S: Slot<In<N> = ()>, const N: usize>(
    t: &Table,
    path: &str,
    kind: &str,
    builtin: &[&str],
    what: &str,
    cx: &Ctl<N>,
) -> Result<S::Out<N>, ScenarioError>
where
    Count<N>: Counted<N>,
{
    let reg = &cx.spec.context.registry;
    let rest = Value::Table(without(t, &["kind"]));
    match reg.build::<S, N>(kind, &rest, (), &ctx_of(cx.spec)) {
        Some(r) => r.map_err(|e| part_err(path, e)),
        None => Err(unknown_kind(path, what, kind, builtin, reg, S::KIND)),
    }
}

/// `[controller.robust]`: `kind = "surface_boundary_layer"` (with `beta`, `eta`),
/// `"printed_observer_sign"` (with `beta`) or `"none"`; [`RobustTerm`]'s own serde form
/// (`robust = "none"`, `[controller.robust.surface_boundary_layer]`) is accepted too.
pub(crate) fn robust(v: Option<&Value>, path: &str) -> Result<RobustTerm<f64>, ScenarioError> {
    let Some(v) = v else { return Ok(RobustTerm::default()) };
    let v = match v {
        Value::Table(t) if t.contains_key("kind") => {
            let kind = kind_of(t, path, "")?;
            let rest = without(t, &["kind"]);
            if kind == "none" {
                if let Some(k) = rest.keys().next() {
                    return Err(ScenarioError::invalid(join(path, k), "the robust term `none` has no parameters"));
                }
                Value::String(kind)
            } else {
                let base = match kind.as_str() {
                    "surface_boundary_layer" => RobustTerm::<f64>::default(),
                    "printed_observer_sign" => RobustTerm::PrintedObserverSign { beta: 1.0 },
                    other => {
                        let known: Vec<String> =
                            kinds::names(&kinds::robust_terms()).iter().map(|s| format!("`{s}`")).collect();
                        return Err(ScenarioError::invalid(
                            join(path, "kind"),
                            format!("unknown robust term `{other}`, expected one of {}", known.join(", ")),
                        ));
                    }
                };
                let Ok(Value::Table(bt)) = Value::try_from(base) else { unreachable!("a robust term is a table") };
                let inner = bt.get(&kind).and_then(|x| x.as_table()).cloned().unwrap_or_default();
                let merged = resolve_table(&inner, &rest);
                // Check the keys against the variant with the file's path.
                let mut one = Table::new();
                one.insert(kind.clone(), Value::Table(merged.clone()));
                return de::<RobustTerm<f64>>(Value::Table(one)).map_err(|e| {
                    let rel = e.path.strip_prefix(&kind).unwrap_or(&e.path).trim_start_matches('.').to_string();
                    ScenarioError::at(join(path, &rel), Cause::Format(e.message))
                });
            }
        }
        other => other.clone(),
    };
    de_at(v, path)
}

fn resolve_table(base: &Table, top: &Table) -> Table {
    let mut b = base.clone();
    for (k, v) in top {
        b.insert(k.clone(), v.clone());
    }
    b
}

/// Builds the controller of table `t` (at `path`) for `N` joints: a kind of
/// [`kinds::controllers`], else a registered one; then its velocity estimator.
pub(crate) fn controller<const N: usize>(
    t: &Table,
    path: &str,
    cx: &Ctl<N>,
) -> Result<BuiltController<N>, ScenarioError>
where
    Count<N>: Counted<N>,
{
    let kind = kind_of(t, path, "ppsmc")?;
    let all = kinds::controllers::<N>();
    let builtin = all.iter().find(|c| c.kind.name == kind);
    if let Some(c) = builtin {
        check_keys(t, path, &kind, &c.allowed())?;
    }
    let _label: Option<String> = field(t, "label", path)?;
    let (controller, model, funnel_params) = match builtin {
        Some(c) => (c.kind.build)(t, path, cx)?,
        None => {
            let m = model_of(table_at(t, "model", path)?, &join(path, "model"), cx)?;
            let reg = &cx.spec.context.registry;
            let rest = Value::Table(without(t, &["kind", "label", "model", "velocity"]));
            let c = match reg.build::<ControllerSlot, N>(&kind, &rest, m.clone(), &ctx_of(cx.spec)) {
                Some(r) => r.map_err(|e| part_err(path, e))?,
                None => {
                    let names: Vec<&str> = all.iter().map(|c| c.kind.name).collect();
                    return Err(unknown_kind(path, "controller", &kind, &names, reg, PartKind::Controller));
                }
            };
            (c, m, None)
        }
    };
    let controller = velocity(t, path, controller, cx)?;
    Ok(BuiltController { controller, model, funnel: funnel_params })
}

/// The keys of a built-in controller's table, checked against its registration.
fn check_keys(t: &Table, path: &str, kind: &str, allowed: &[&str]) -> Result<(), ScenarioError> {
    match t.keys().find(|k| !allowed.contains(&k.as_str())) {
        None => Ok(()),
        Some(k) => {
            let list: Vec<String> = allowed.iter().map(|s| format!("`{s}`")).collect();
            Err(ScenarioError::at(
                join(path, k),
                Cause::Format(format!(
                    "unknown field `{k}` for controller kind `{kind}`, expected one of {}",
                    list.join(", ")
                )),
            ))
        }
    }
}

/// The funnel laws of F6 in the feasibility report: what the controller kind's registration
/// gives (a funnel law's own section), none for other kinds.
pub(crate) fn funnel_laws<const N: usize>(t: &Table) -> Result<crate::feasibility::Laws<N>, ScenarioError>
where
    Count<N>: Counted<N>,
{
    let kind = kind_of(t, "controller", "ppsmc")?;
    match kinds::controllers::<N>().iter().find(|c| c.kind.name == kind) {
        Some(c) => (c.laws)(t),
        None => Ok(crate::feasibility::Laws::default()),
    }
}

/// `[controller.velocity]`: a kind of [`kinds::velocities`] (default `measured`) or a
/// registered estimator.
fn velocity<const N: usize>(
    t: &Table,
    path: &str,
    c: DynController<N>,
    cx: &Ctl<N>,
) -> Result<DynController<N>, ScenarioError>
where
    Count<N>: Counted<N>,
{
    let vpath = join(path, "velocity");
    let law_key = |kind: &str| -> String {
        let own = ["funnel_rd2", "funnel_sampled", "funnel_constrained"];
        let k = if own.contains(&kind) { kind } else { "funnel_rd2" };
        let names: Vec<String> = kinds::names(&kinds::velocities::<N>()).iter().map(|n| format!("`{n}`")).collect();
        format!(
            "`[{path}] velocity` is the velocity estimator wrapping the controller, a table with `kind` = one of \
             {} (e.g. velocity = {{ kind = \"eso\", omega_o = [..] }}); where a funnel law gets ė is \
             `[{path}.{k}] derivative` (e.g. derivative = {{ eso = {{ omega_o = [..] }} }})",
            names.join(", ")
        )
    };
    let own_kind = kind_of(t, path, "ppsmc")?;
    let v = match t.get("velocity") {
        None => return Ok(c),
        Some(Value::String(s)) if s == "two_sample" || s == "measured" => {
            return Err(ScenarioError::invalid(vpath, law_key(&own_kind)));
        }
        Some(Value::Table(v)) if !v.contains_key("kind") && (v.contains_key("eso") || v.contains_key("two_sample")) => {
            return Err(ScenarioError::invalid(vpath, law_key(&own_kind)));
        }
        Some(_) => match table_at(t, "velocity", path)? {
            Some(v) => v,
            None => return Ok(c),
        },
    };
    let kind = kind_of(v, &vpath, "measured")?;
    let all = kinds::velocities::<N>();
    if let Some(k) = kinds::find(&all, &kind) {
        return (k.build)(v, &vpath, c, cx);
    }
    let reg = &cx.spec.context.registry;
    let rest = Value::Table(without(v, &["kind"]));
    match reg.build::<VelocitySlot, N>(&kind, &rest, c, &ctx_of(cx.spec)) {
        Some(r) => r.map_err(|e| part_err(&vpath, e)),
        None => Err(unknown_kind(&vpath, "velocity estimator", &kind, &kinds::names(&all), reg, PartKind::Velocity)),
    }
}

pub(crate) fn section_of<T: Serialize + DeserializeOwned>(t: &Table, base: &T, path: &str) -> Result<T, ScenarioError> {
    resolve(base, &without(t, &["kind"]), path)
}

pub(crate) fn section<T: Serialize + DeserializeOwned>(
    t: &Table,
    key: &str,
    path: &str,
    base: &T,
) -> Result<T, ScenarioError> {
    let empty = Table::new();
    let s = table_at(t, key, path)?.unwrap_or(&empty);
    resolve(base, s, &join(path, key))
}

pub(crate) fn ppsmc_err(path: &str, e: ParamError) -> ScenarioError {
    match e.name.split_once('.') {
        Some(("robust", rest)) => ScenarioError::at(join(path, &format!("robust.{rest}")), Cause::Param(e)),
        Some(("observer", _)) => ScenarioError::at(join(path, "observer"), Cause::Param(e)),
        _ if e.name == "robust" => ScenarioError::at(join(path, "robust"), Cause::Param(e)),
        _ => param("", e),
    }
}

/// `[controller.anti_backlash]` of dual-motor joints.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields, bound = "")]
struct RatedInputs<const N: usize> {
    #[serde(default, with = "opt_array")]
    tau_rated: Option<[f64; N]>,
    omega_a: Option<f64>,
    leak_ratio: Option<f64>,
}

pub(crate) struct DualParts<const N: usize> {
    pub primary: BuiltController<N>,
    pub auxiliary: BuiltController<N>,
    pub strategy: DynAntiBacklash<N>,
    /// APDMAB's preload target, when the strategy is APDMAB.
    pub preload_target: Option<[f64; N]>,
}

/// The parts of a dual-motor controller: `[controller.primary]`, `[controller.auxiliary]`
/// (each a controller of the `N` joints, default the paper's; their model defaults to the
/// plant's reflected through the gear trains) and `[controller.anti_backlash]`.
pub(crate) fn dual_parts<const N: usize>(spec: &Spec<N>) -> Result<DualParts<N>, ScenarioError>
where
    Count<N>: Counted<N>,
{
    let t = &spec.controller;
    let kind = kind_of(t, "controller", "dual_motor")?;
    if kind != "dual_motor" {
        return Err(ScenarioError::invalid(
            "controller.kind",
            format!("a plant of dual-motor joints needs controller kind `dual_motor`, found `{kind}`"),
        ));
    }
    let dual = kinds::controllers::<N>().into_iter().find(|c| c.kind.name == "dual_motor");
    check_keys(t, "controller", "dual_motor", &dual.map(|c| c.allowed()).unwrap_or_default())?;
    let PlantN::DualMotor { gears, .. } = &spec.plant else {
        return Err(ScenarioError::invalid("controller.kind", "`dual_motor` needs a plant of kind `dual_motor`"));
    };
    let empty = Table::new();
    let p_t = table_at(t, "primary", "controller")?.unwrap_or(&empty);
    let a_t = table_at(t, "auxiliary", "controller")?.unwrap_or(&empty);
    let primary = controller(p_t, "controller.primary", &Ctl { spec, side: Some(Side::Primary) })?;
    let auxiliary = controller(a_t, "controller.auxiliary", &Ctl { spec, side: Some(Side::Auxiliary) })?;
    let ab_t = table_at(t, "anti_backlash", "controller")?.unwrap_or(&empty);
    let path = "controller.anti_backlash";
    let nominal: [f64; N] = core::array::from_fn(|i| gears.primary[i].backlash + gears.auxiliary[i].backlash);
    let (strategy, target) = match kind_of(ab_t, path, "apdmab")?.as_str() {
        "apdmab" => {
            let preset: String = field(ab_t, "preset", path)?.unwrap_or_else(|| "rated".into());
            if preset != "rated" {
                return Err(ScenarioError::invalid(
                    join(path, "preset"),
                    format!("unknown preset `{preset}`, expected `rated`"),
                ));
            }
            let inputs: RatedInputs<N> = field(ab_t, "rated", path)?.unwrap_or_default();
            let tau_rated = inputs.tau_rated.unwrap_or(spec.torque_limit);
            let omega_a = inputs.omega_a.unwrap_or(20.0);
            let leak = inputs.leak_ratio.unwrap_or(0.1);
            let kx: [f64; N] = core::array::from_fn(|i| {
                let (kp, ka) = (gears.primary[i].mesh_stiffness, gears.auxiliary[i].mesh_stiffness);
                kp * ka / (kp + ka)
            });
            let l = core::array::from_fn(|i| ApdmabParams::<f64, N>::admittance_l(kx[i], omega_a));
            let mut base = ApdmabParams::from_rated(tau_rated, l);
            base.x0 = core::array::from_fn(|i| nominal[i] + 0.1 * tau_rated[i] / kx[i]);
            base.direction = Direction::NetTorque { filter: 0.01, band: 0.2 };
            base.h = core::array::from_fn(|i| leak * kx[i]);
            let p = resolve(&base, &without(ab_t, &["kind", "preset", "rated"]), path)?;
            let a = Apdmab::new(p, spec.sim.ts).map_err(|e| param(path, e))?;
            (DynAntiBacklash::new(a), Some(p.tau_p))
        }
        "fixed_offset" => {
            #[derive(Deserialize)]
            #[serde(deny_unknown_fields, bound = "")]
            struct Fixed<const N: usize> {
                #[serde(default, with = "opt_array")]
                offset: Option<[f64; N]>,
            }
            let f: Fixed<N> = de_at(Value::Table(without(ab_t, &["kind"])), path)?;
            let x = f.offset.unwrap_or(nominal);
            (DynAntiBacklash::new(FixedOffset::new(x, spec.sim.ts).map_err(|e| param(path, e))?), None)
        }
        other => {
            let known: Vec<String> = kinds::names(&kinds::anti_backlash()).iter().map(|s| format!("`{s}`")).collect();
            return Err(ScenarioError::invalid(
                join(path, "kind"),
                format!("unknown anti-backlash strategy `{other}`, expected one of {}", known.join(", ")),
            ));
        }
    };
    Ok(DualParts { primary, auxiliary, strategy, preload_target: target })
}

/// The label of a controller table: `label`, else its kind.
pub(crate) fn label_of(t: &Table, default_kind: &str) -> String {
    match (t.get("label"), t.get("kind")) {
        (Some(Value::String(l)), _) => l.clone(),
        (_, Some(Value::String(k))) => k.clone(),
        _ => default_kind.to_string(),
    }
}

/// Friction of a URDF plant on top of the chain's own, validated.
#[cfg(feature = "urdf")]
pub(crate) fn urdf_friction<const N: usize>(
    f: &Option<[StribeckFriction; N]>,
    path: &str,
) -> Result<Option<[StribeckFriction; N]>, ScenarioError> {
    if let Some(f) = f {
        for (i, x) in f.iter().enumerate() {
            x.validate().map_err(|e| param(&format!("{path}.friction[{i}]"), e))?;
        }
    }
    Ok(*f)
}

#[allow(unused)]
fn _assert_controller<const N: usize>(c: &DynController<N>) -> f64 {
    c.period()
}

/// The paper controller's configuration from `[controller]` (kind `ppsmc` with the paper's
/// parts: ASMDO, exponential funnel, NFTSM surface, fast TSM reaching law).
pub(crate) fn paper_config<const N: usize>(spec: &Spec<N>) -> Result<ppsmc::PaperConfig<f64, N>, ScenarioError> {
    let t = &spec.controller;
    let path = "controller";
    let kind = kind_of(t, path, "ppsmc")?;
    if kind != "ppsmc" {
        return Err(ScenarioError::invalid(
            "controller.kind",
            format!("the paper's configuration needs kind `ppsmc`, found `{kind}`"),
        ));
    }
    let empty = Table::new();
    let sub = |k: &str| -> Result<&Table, ScenarioError> { Ok(table_at(t, k, path)?.unwrap_or(&empty)) };
    let need = |s: &Table, p: &str, want: &str| -> Result<(), ScenarioError> {
        let k = kind_of(s, p, want)?;
        if k == want {
            Ok(())
        } else {
            Err(ScenarioError::invalid(join(p, "kind"), format!("the paper's part is `{want}`, found `{k}`")))
        }
    };
    let o = sub("observer")?;
    need(o, "controller.observer", "asmdo")?;
    let preset: String = field(o, "preset", "controller.observer")?.unwrap_or_else(|| "reproduction".into());
    let base = match preset.as_str() {
        "literal" => AsmdoParams::paper_literal(),
        "smoothed" => AsmdoParams::smoothed(),
        _ => AsmdoParams::default(),
    };
    let observer = resolve(&base, &without(o, &["kind", "preset"]), "controller.observer")?;
    let f = sub("funnel")?;
    need(f, "controller.funnel", "exponential")?;
    let ppf: PpfParams<f64, N> = de_at(Value::Table(without(f, &["kind"])), "controller.funnel")?;
    let s = sub("surface")?;
    need(s, "controller.surface", "nftsm")?;
    let surface: NftsmParams<f64> = de_at(Value::Table(without(s, &["kind"])), "controller.surface")?;
    let r = sub("reaching")?;
    need(r, "controller.reaching", "fast_tsm")?;
    let reaching: FastTsmParams<f64> = de_at(Value::Table(without(r, &["kind"])), "controller.reaching")?;
    let robust = robust(t.get("robust"), "controller.robust")?;
    Ok(ppsmc::PaperConfig { observer, ppf, surface, reaching, robust, drive: spec.drive() })
}

/// A boxed `M0(q)`.
#[cfg(feature = "parallel")]
pub(crate) type BoxedInertia<const N: usize> =
    crate::feasibility::InertiaFn<Box<dyn Fn(&[f64; N]) -> ppsmc::linalg::Matrix<f64, N>>>;

/// The inertia `M0(q)` of a `[controller.model]` table: what a design's controller is built on.
#[cfg(feature = "parallel")]
pub(crate) fn nominal_inertia<const N: usize>(spec: &Spec<N>, model: &Table) -> Result<BoxedInertia<N>, ScenarioError>
where
    Count<N>: Counted<N>,
{
    nominal_inertia_of(spec, model, None)
}

/// [`nominal_inertia`] of one side of a dual-motor controller (`Some(Side::Primary)`: the model a
/// primary motor group's controller builds, the load reflected through its gear train).
#[cfg(feature = "parallel")]
pub(crate) fn nominal_inertia_of<const N: usize>(
    spec: &Spec<N>,
    model: &Table,
    side: Option<Side>,
) -> Result<BoxedInertia<N>, ScenarioError>
where
    Count<N>: Counted<N>,
{
    let m = model_of(Some(model), "controller.model", &Ctl { spec, side })?;
    Ok(crate::feasibility::InertiaFn(Box::new(move |q: &[f64; N]| ppsmc::InertiaModel::<f64, N>::inertia(&m, q))))
}

//! Scenario files (feature `scenario`): one TOML document describes one closed-loop run of any
//! robot — the paper's two-link arm, a serial chain from a URDF file, or dual-motor joints with
//! backlash on either — with a controller composed part by part (or a baseline, or a
//! user-written part from a [`Registry`]), its own nominal model apart from the truth, the
//! references, disturbances and faults per joint, and what to record. The schema is documented
//! in `docs/scenarios.md`; every omitted field has a default, and an empty file is the paper's
//! Section 4.1 scenario with its controller.
//!
//! The joint count `N` is the plant's (2 for the two-link arm, the URDF's moving joints
//! between base and tip; dual-motor joints have twice as many motor coordinates); every
//! per-joint array must have `N` entries. Scenarios of 1 to [`MAX_JOINTS`] joints are compiled
//! in; more is a named error ([`Cause::TooManyJoints`]).
//!
//! Errors name the field by its TOML path (`controller.observer.alpha`) and, where the file
//! has it, the line and column ([`ScenarioError`]); a file is checked completely (its plant and
//! controller built, the controller started on the initial state, the trace's memory budget
//! checked) before anything runs.
//!
//! ```
//! use ppsmc_sim::scenario::Scenario;
//!
//! let s = Scenario::from_toml_str("[sim]\nduration = 1.0\n")?; // the paper's arm and controller
//! assert_eq!((s.joints(), s.name()), (2, "scenario"));
//! let run = s.run()?;
//! assert_eq!(run.metrics.bound_violations, vec![0, 0]);
//! let e = Scenario::from_toml_str("torque_limit = [50.0, 50.0, 50.0]\n").unwrap_err();
//! assert_eq!(e.field.as_deref(), Some("torque_limit"));
//! assert_eq!(e.line, Some((1, 16)));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub(crate) mod build;
mod check;
pub(crate) mod doc;
mod error;
mod feasibility;
mod joints;
mod kinds;
mod parts;
mod run;
mod schema;
mod spec;

pub use build::{MAX_JOINTS, PlantN, Rigid, Spec, UrdfPlant};
pub use check::{WALL, check_file, nominal_run_warnings};
pub use error::{Cause, ScenarioError};
pub use feasibility::feasibility_report;
pub use joints::{ByCount, Count, Counted, DualVisitor, Family, SpecRef, SpecRefs, TraceRefs, Traces, Visitor};
pub use kinds::{FieldDoc, KindDoc, SectionDoc, schema};
pub use parts::{
    DynAntiBacklash, DynController, DynFunnel, DynModel, DynObserver, DynReaching, DynSurface, MAX_SIGNALS,
    PartContext, PartError, PartKind, Registry, SignalTelemetry, WithSignals,
};
pub use run::{BothMotors, FunnelParams, RunOptions, RunTrace, ScaledSignals, ScenarioRun, ScoringFunnel};
pub use schema::{schema_markdown, schema_text};
pub use spec::{
    Branches, GearsSpec, InertiaLoadSpec, InitialSpec, OutputSpec, PayloadChange, PayloadSpec, ScoreSpec, SimSection,
    TraceMode, TwoLinkArmSpec, TwoLinkPayload, UrdfPlantSpec,
};

use build::Context;
use doc::Spans;
use joints::ErasedSpec;
use ppsmc::controller::{Controller, TelemetrySignals};
use ppsmc::error::ControlError;
use ppsmc::state::{JointState, Reference};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use toml::{Table, Value};

/// A validated scenario (of any joint count).
#[derive(Clone)]
pub struct Scenario {
    doc: Table,
    file: Option<PathBuf>,
    spans: Option<Arc<Spans>>,
    context: Context,
    joints: usize,
    spec: Arc<dyn ErasedSpec>,
    name: String,
    label: String,
}

impl std::fmt::Debug for Scenario {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Scenario")
            .field("name", &self.name)
            .field("joints", &self.joints)
            .field("file", &self.file)
            .finish_non_exhaustive()
    }
}

impl Scenario {
    /// Reads and validates a scenario file (relative paths in it, e.g. a URDF, are relative to
    /// the file's directory).
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        Self::load_with(path, &Registry::new())
    }

    /// [`Scenario::load`] with user parts.
    pub fn load_with(path: &Path, registry: &Registry) -> Result<Self, ScenarioError> {
        let with_file = |mut e: ScenarioError| {
            e.file = Some(path.to_path_buf());
            e
        };
        let bytes = crate::files::read_limited(path, crate::files::MAX_INPUT_BYTES)
            .map_err(|e| with_file(ScenarioError::new(None, Cause::Io(e))))?;
        let text = String::from_utf8(bytes).map_err(|e| {
            let (line, col) = doc::line_col(&String::from_utf8_lossy(e.as_bytes()), e.utf8_error().valid_up_to());
            let mut err = with_file(ScenarioError::new(None, Cause::Invalid("not a TOML file: not UTF-8 text".into())));
            err.line = Some((line, col));
            err
        })?;
        let base = path.parent().map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("."));
        let base = if base.as_os_str().is_empty() { PathBuf::from(".") } else { base };
        Self::parse(&text, base, registry).map_err(with_file).map(|mut s| {
            s.file = Some(path.to_path_buf());
            s
        })
    }

    /// Parses and validates a scenario from TOML text (relative paths: the working directory).
    pub fn from_toml_str(text: &str) -> Result<Self, ScenarioError> {
        Self::from_toml_str_with(text, &Registry::new())
    }

    /// [`Scenario::from_toml_str`] with user parts.
    pub fn from_toml_str_with(text: &str, registry: &Registry) -> Result<Self, ScenarioError> {
        Self::parse(text, PathBuf::from("."), registry)
    }

    /// A scenario from any serde value of the same schema (e.g. a JSON object or a Python dict),
    /// relative paths resolved against `base_dir`.
    pub fn from_value<V: serde::Serialize>(
        value: &V,
        base_dir: &Path,
        registry: &Registry,
    ) -> Result<Self, ScenarioError> {
        let v = Value::try_from(value)
            .map_err(|e| ScenarioError::new(None, Cause::Format(format!("not a scenario document: {e}"))))?;
        let Value::Table(t) = v else {
            return Err(ScenarioError::new(None, Cause::Format("a scenario is a table (a map of fields)".into())));
        };
        Self::from_table(t, base_dir.to_path_buf(), registry.clone(), None)
    }

    fn parse(text: &str, base: PathBuf, registry: &Registry) -> Result<Self, ScenarioError> {
        let spans = Arc::new(Spans::new(text));
        let doc: Table = toml::from_str(text).map_err(|e| {
            let line = e.span().map(|s| doc::line_col(text, s.start));
            let field = e.span().and_then(|s| spans.path_at(s.start));
            ScenarioError { file: None, field, line, cause: Box::new(Cause::Syntax(e)) }
        })?;
        Self::from_table(doc, base, registry.clone(), Some(spans))
    }

    fn from_table(
        mut doc: Table,
        base_dir: PathBuf,
        registry: Registry,
        spans: Option<Arc<Spans>>,
    ) -> Result<Self, ScenarioError> {
        doc.remove("sweep");
        let context = Context { base_dir, registry };
        let locate = |mut e: ScenarioError| {
            if e.line.is_none()
                && let (Some(f), Some(s)) = (&e.field, &spans)
            {
                e.line = s.line_of(f);
            }
            e
        };
        build::check_top(&doc).map_err(locate)?;
        let plant = match doc.get("plant") {
            None => Table::new(),
            Some(Value::Table(t)) => t.clone(),
            Some(other) => {
                return Err(locate(ScenarioError::invalid(
                    "plant",
                    format!("invalid type: {}, expected a table", other.type_str()),
                )));
            }
        };
        let joints = build::joints_of(&plant, &context, "plant").map_err(locate)?;
        if joints == 0 {
            return Err(locate(ScenarioError::invalid("plant", "the chain has no moving joints")));
        }
        let spec = joints::parse(joints, &doc, &context).map_err(locate)?;
        let name = match doc.get("name") {
            Some(Value::String(s)) => s.clone(),
            _ => "scenario".to_string(),
        };
        let ct = doc.get("controller").and_then(|v| v.as_table()).cloned().unwrap_or_default();
        let dual = plant.get("kind").and_then(|v| v.as_str()) == Some("dual_motor");
        let label = if dual {
            match ct.get("label") {
                Some(Value::String(l)) => l.clone(),
                _ => build::label_of(ct.get("primary").and_then(|v| v.as_table()).unwrap_or(&Table::new()), "ppsmc"),
            }
        } else {
            build::label_of(&ct, "ppsmc")
        };
        Ok(Self { doc, file: None, spans, context, joints, spec, name, label })
    }

    /// The same scenario with a different document (e.g. a sweep's draw), checked again; the
    /// file, its directory and the registry are kept.
    pub fn rebuild(&self, doc: Table) -> Result<Self, ScenarioError> {
        let mut s =
            Self::from_table(doc, self.context.base_dir.clone(), self.context.registry.clone(), self.spans.clone())
                .map_err(|mut e| {
                    e.file = self.file.clone();
                    e
                })?;
        s.file = self.file.clone();
        Ok(s)
    }

    /// The same scenario with other user parts (checked again).
    pub fn with_registry(&self, registry: &Registry) -> Result<Self, ScenarioError> {
        let mut s =
            Self::from_table(self.doc.clone(), self.context.base_dir.clone(), registry.clone(), self.spans.clone())?;
        s.file = self.file.clone();
        Ok(s)
    }

    /// The same scenario with the value at a TOML path set (created if missing), checked again.
    ///
    /// A table is merged into the table already there, key by key and recursively (other keys
    /// stay): setting `controller` to `{ kind = "ladrc" }` keeps `[controller.model]`, as
    /// setting `controller.kind` does. Any other value replaces what is there; to replace a
    /// whole table, use [`Scenario::replacing`].
    ///
    /// ```
    /// use ppsmc_sim::scenario::Scenario;
    /// use toml::{Table, Value};
    ///
    /// let s = Scenario::from_toml_str("[controller.model]\nmass_scale = 0.9\n")?;
    /// let mut t = Table::new();
    /// t.insert("kind".into(), Value::from("ladrc"));
    /// let merged = s.with("controller", t.clone())?;
    /// assert_eq!(merged.document()["controller"]["model"]["mass_scale"].as_float(), Some(0.9));
    /// let replaced = s.replacing("controller", t)?;
    /// assert!(replaced.document()["controller"].get("model").is_none());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn with(&self, path: &str, value: impl Into<Value>) -> Result<Self, ScenarioError> {
        self.set(path, value.into(), true)
    }

    /// The same scenario with the value at a TOML path replaced as a whole (a table too:
    /// keys it does not have are dropped), checked again.
    pub fn replacing(&self, path: &str, value: impl Into<Value>) -> Result<Self, ScenarioError> {
        self.set(path, value.into(), false)
    }

    fn set(&self, path: &str, v: Value, merge: bool) -> Result<Self, ScenarioError> {
        let mut d = self.doc.clone();
        doc::update(&mut d, path, Some(&v), &mut |slot, _| {
            if merge {
                merge_into(slot, &v)
            } else {
                *slot = v.clone()
            }
            Ok(())
        })
        .map_err(|_| ScenarioError::invalid(path, "not a path to a field"))?;
        self.rebuild(d)
    }

    /// Runs the scenario in memory and scores it.
    pub fn run(&self) -> Result<ScenarioRun, ScenarioError> {
        self.run_with(RunOptions::default())
    }

    /// Runs the scenario with options (where a streamed trace goes).
    pub fn run_with(&self, opts: RunOptions<'_>) -> Result<ScenarioRun, ScenarioError> {
        self.spec.run(opts).map_err(|mut e| {
            e.file = self.file.clone();
            e
        })
    }

    /// Just the controller, steppable sample by sample (its period is `sim.ts`).
    pub fn controller(&self) -> Result<Box<dyn SliceController>, ScenarioError> {
        self.spec.controller()
    }

    /// The typed scenario, if it has `N` joints.
    pub fn spec<const N: usize>(&self) -> Option<&Spec<N>>
    where
        Count<N>: Counted<N>,
    {
        <Count<N> as Counted<N>>::unwrap::<SpecRefs<'_>>(self.spec.typed())
    }

    /// The typed scenario of its own joint count (match it, or [`ByCount::visit`] it with a
    /// function generic over `N`).
    ///
    /// ```
    /// use ppsmc_sim::scenario::{ByCount, Scenario};
    ///
    /// let s = Scenario::from_toml_str("")?; // the paper's two-link arm
    /// let ByCount::C2(spec) = s.typed() else { panic!("2 joints") };
    /// assert_eq!(spec.torque_limit.len(), 2);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn typed(&self) -> SpecRef<'_> {
        self.spec.typed()
    }

    /// The controller of a rigid plant of `N` joints, as a typed [`DynController`].
    pub fn typed_controller<const N: usize>(&self) -> Result<DynController<N>, ScenarioError>
    where
        Count<N>: Counted<N>,
    {
        let spec = self.spec::<N>().ok_or_else(|| {
            ScenarioError::invalid("plant", format!("the scenario has {} joints, not {N}", self.joints))
        })?;
        if spec.is_dual_motor() {
            return Err(ScenarioError::invalid("plant.kind", "dual-motor joints: use Scenario::controller"));
        }
        run::rigid_controller(spec)
    }

    /// The paper controller's configuration, when `[controller]` is the paper's composition.
    pub fn paper_config<const N: usize>(&self) -> Result<ppsmc::PaperConfig<f64, N>, ScenarioError>
    where
        Count<N>: Counted<N>,
    {
        let spec = self.spec::<N>().ok_or_else(|| {
            ScenarioError::invalid("plant", format!("the scenario has {} joints, not {N}", self.joints))
        })?;
        build::paper_config(spec)
    }

    /// The true two-link arm, when the plant is that (its disturbance scaled).
    pub fn two_link_arm(&self) -> Option<crate::plant::two_link_arm::TwoLinkArm<ScaledSignals<2>>> {
        let spec = self.spec::<2>()?;
        match &spec.plant {
            PlantN::Rigid(Rigid::TwoLinkArm(s)) => run::two_link_plant(spec, s).ok(),
            _ => None,
        }
    }

    /// The joints' names in the controller's order: a URDF's moving joints from base to tip,
    /// else `joint1`, `joint2`, … (a dual-motor controller's coordinates are these joints'
    /// primary motors, then their auxiliary motors).
    ///
    /// ```
    /// use ppsmc_sim::scenario::Scenario;
    ///
    /// let s = Scenario::from_toml_str("")?;
    /// assert_eq!(s.joint_names(), ["joint1", "joint2"]);
    /// assert_eq!(s.torque_limits(), [50.0, 50.0]); // Section 4.1's limit, per coordinate
    /// let f = s.scoring_funnel()?; // Table 2's funnel: ε ρ(0) = 0.9 · 0.35
    /// assert_eq!(f.bound(0.0), [0.9 * 0.35, 0.9 * 0.35]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn joint_names(&self) -> Vec<String> {
        self.spec.joint_names()
    }

    /// The torque limit (N·m) per coordinate the controller commands, in its order (a
    /// dual-motor joint's limit for both its motors): the controller saturates at it.
    pub fn torque_limits(&self) -> Vec<f64> {
        self.spec.torque_limits()
    }

    /// The funnel a run's `bound_violations` and `max_bound_ratio` are counted against
    /// (`[score] funnel`, else the controller's own, else Table 2), also for a baseline that
    /// reports no funnel of its own; its [`ScoringFunnel::bound`] at a sample's time is the
    /// bound per joint.
    pub fn scoring_funnel(&self) -> Result<ScoringFunnel, ScenarioError> {
        self.spec.scoring_funnel()
    }

    /// The reference at time `t`: `(q_d, q̇_d, q̈_d)`, one entry per joint.
    pub fn reference(&self, t: f64) -> [Vec<f64>; 3] {
        self.spec.reference(t)
    }

    /// The `[output]` settings.
    pub fn spec_output(&self) -> OutputSpec {
        self.spec.output()
    }

    /// Joints of the plant.
    pub fn joints(&self) -> usize {
        self.joints
    }

    /// Coordinates the controller sees (twice the joints for dual-motor joints).
    pub fn coordinates(&self) -> usize {
        self.spec.coordinates()
    }

    /// Name in summaries and file names.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The controller's name in summaries (`controller.label`, else its kind).
    pub fn label(&self) -> &str {
        &self.label
    }

    /// The document as given (without any `[sweep]` table).
    pub fn document(&self) -> &Table {
        &self.doc
    }

    /// The file it was read from.
    pub fn file(&self) -> Option<&Path> {
        self.file.as_deref()
    }

    /// `(line, column)` of a field in the file, where the file has it.
    pub fn line_of(&self, path: &str) -> Option<(usize, usize)> {
        self.spans.as_ref().and_then(|s| s.line_of(path))
    }

    /// The text the scenario was parsed from, if any.
    pub fn text(&self) -> Option<&str> {
        self.spans.as_ref().map(|s| s.text())
    }

    /// The user parts it may name.
    pub fn registry(&self) -> &Registry {
        &self.context.registry
    }
}

/// Merges `new` into `slot`: a table into a table key by key, recursively; anything else
/// replaces what is there.
fn merge_into(slot: &mut Value, new: &Value) {
    match (slot, new) {
        (Value::Table(old), Value::Table(t)) => {
            for (k, v) in t {
                match old.get_mut(k) {
                    Some(o) => merge_into(o, v),
                    None => {
                        old.insert(k.clone(), v.clone());
                    }
                }
            }
        }
        (slot, new) => *slot = new.clone(),
    }
}

/// Why a sample-by-sample step was refused.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum StepError {
    /// A slice of the wrong length.
    Length {
        /// Which argument.
        what: &'static str,
        /// The controller's coordinates.
        expected: usize,
        /// Its length.
        found: usize,
    },
    /// The controller refused the step.
    Control(ControlError),
}

impl std::fmt::Display for StepError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StepError::Length { what, expected, found } => {
                write!(f, "`{what}` has {found} entries, the controller has {expected} coordinates")
            }
            StepError::Control(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for StepError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            StepError::Control(e) => Some(e),
            _ => None,
        }
    }
}

/// One sample of a reference and a measurement as slices (for bindings).
#[derive(Clone, Copy, Debug)]
pub struct SliceSample<'a> {
    /// `q_d`.
    pub q_d: &'a [f64],
    /// `q̇_d`.
    pub dq_d: &'a [f64],
    /// `q̈_d`.
    pub ddq_d: &'a [f64],
    /// Measured `q`.
    pub q: &'a [f64],
    /// Measured `q̇`.
    pub dq: &'a [f64],
}

/// A controller of any coordinate count, stepped with slices (what bindings use).
pub trait SliceController {
    /// Coordinates (joints, or motors of dual-motor joints).
    fn coordinates(&self) -> usize;
    /// Its period `Ts` (s).
    fn period(&self) -> f64;
    /// Initialises from the first sample.
    fn start(&mut self, t: f64, s: &SliceSample<'_>) -> Result<(), StepError>;
    /// One step: the torque per coordinate.
    fn update(&mut self, t: f64, s: &SliceSample<'_>) -> Result<Vec<f64>, StepError>;
    /// Back to the constructed state.
    fn reset(&mut self);
    /// The last step's telemetry: `estimate`, `bound` and the controller's own signals.
    fn telemetry(&self) -> Vec<(&'static str, Vec<f64>)>;
}

pub(crate) struct Slice<const M: usize, C>(pub C);

impl<const M: usize, C: Controller<f64, M>> Slice<M, C> {
    fn arrays(s: &SliceSample<'_>) -> Result<(Reference<f64, M>, JointState<f64, M>), StepError> {
        let a = |what: &'static str, v: &[f64]| -> Result<[f64; M], StepError> {
            <[f64; M]>::try_from(v).map_err(|_| StepError::Length { what, expected: M, found: v.len() })
        };
        Ok((
            Reference { q: a("q_d", s.q_d)?, dq: a("dq_d", s.dq_d)?, ddq: a("ddq_d", s.ddq_d)? },
            JointState { q: a("q", s.q)?, dq: a("dq", s.dq)? },
        ))
    }
}

impl<const M: usize, C: Controller<f64, M>> SliceController for Slice<M, C> {
    fn coordinates(&self) -> usize {
        M
    }
    fn period(&self) -> f64 {
        self.0.period()
    }
    fn start(&mut self, t: f64, s: &SliceSample<'_>) -> Result<(), StepError> {
        let (r, y) = Self::arrays(s)?;
        self.0.start(t, &r, &y).map_err(StepError::Control)
    }
    fn update(&mut self, t: f64, s: &SliceSample<'_>) -> Result<Vec<f64>, StepError> {
        let (r, y) = Self::arrays(s)?;
        self.0.update(t, &r, &y).map(|v| v.to_vec()).map_err(StepError::Control)
    }
    fn reset(&mut self) {
        self.0.reset()
    }
    fn telemetry(&self) -> Vec<(&'static str, Vec<f64>)> {
        let t = self.0.telemetry();
        let c = t.common();
        let mut v = vec![("estimate", c.estimate.to_vec()), ("bound", c.bound.to_vec())];
        t.for_each_signal(&mut |n, x| v.push((n, x.to_vec())));
        v
    }
}

//! The one registry of built-in kinds: every `kind = "…"` a scenario file accepts, section by
//! section, with its one-line description, its keys (defaults and ranges, from the parameter
//! structs' own `Default`) and its builder. Parsing, the "unknown kind" errors, the keys a
//! controller table may have, the feasibility laws of F6, `ppsmc kinds` and the kinds tables of
//! `docs/scenarios.md` all read it.
//!
//! **Adding a controller kind** is one entry in [`controllers`]: its name, description, the keys
//! of `[controller]` it reads, its own section's fields, its builder and (for a funnel law) its
//! F6 conditions. A part kind (observer, funnel, surface, reaching, velocity estimator) is one
//! entry in its section's list below. Then regenerate the doc's tables (`ppsmc kinds --markdown`;
//! the test `kinds_tables_match_the_doc` prints them). User-written parts from Rust go through
//! [`super::Registry`] with the same lookup: built-ins first, then the user's.

use super::build::{
    Ctl, de_at, field, kind_of, model_of, paper_arm_plant, param, ppsmc_err, resolve, robust, section, section_of,
    table_at,
};
use super::doc::{join, without};
use super::error::ScenarioError;
use super::joints::{Count, Counted, TdesmcParamsOf, same};
use super::parts::{
    DynController, DynFunnel, DynModel, DynObserver, DynReaching, DynSurface, FunnelSlot, ObserverSlot, ReachingSlot,
    Slot, SurfaceSlot,
};
use super::spec::{InertiaLoadSpec, TwoLinkArmSpec};
use crate::feasibility::Laws;
use crate::plant::dual_motor::GearParams;
use ppsmc::antibacklash::ApdmabParams;
use ppsmc::controller::{
    ConstrainedFunnel, ConstrainedFunnelParams, Dosmc, DosmcParams, FunnelParams, FunnelRd2, Ladrc, LadrcParams,
    NoObserver, Ppsmc, SampledFunnel, SampledFunnelParams, Tdesmc, TdesmcParams, WithVelocity,
};
use ppsmc::estimator::{
    BackwardDifference, ConstantAccelerationKalman, Eso, KalmanParams, Levant, LevantParams, TwoSample,
};
use ppsmc::observer::{Asmdo, AsmdoParams, MomentumObserver, MomentumParams, NonlinearDo};
use ppsmc::performance::{ExponentialPpf, PpfParams};
use ppsmc::reaching::{FastTsmParams, FastTsmReachingLaw};
use ppsmc::surface::{NftsmParams, NftsmSurface};
use serde::{Deserialize, Serialize};
use toml::{Table, Value};

/// One key of a kind's section: its name, its default as TOML (or `required`), and what it is
/// (units and range).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FieldDoc {
    /// The key.
    pub key: String,
    /// Its default, as TOML (`[x; N]`: the same value for every joint), or `required`.
    pub default: String,
    /// What it is: units and valid range.
    pub about: &'static str,
}

/// One kind of a section.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct KindDoc {
    /// `kind = "<name>"`.
    pub name: &'static str,
    /// One line.
    pub about: &'static str,
    /// The sections of `[controller]` a controller kind reads (empty for parts).
    pub reads: Vec<&'static str>,
    /// Its keys (a controller kind: those of its own section `[controller.<name>]`).
    pub fields: Vec<FieldDoc>,
}

/// One section of a scenario file that has a `kind`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SectionDoc {
    /// Its TOML path (`controller.observer`).
    pub path: &'static str,
    /// The kind when `kind` is omitted.
    pub default: &'static str,
    /// One line.
    pub about: &'static str,
    /// Every built-in kind.
    pub kinds: Vec<KindDoc>,
}

/// A built-in kind: name, description, fields (for the schema) and builder.
pub(crate) struct Kind<B> {
    pub name: &'static str,
    pub about: &'static str,
    pub fields: fn() -> Vec<FieldDoc>,
    pub build: B,
}

/// What a controller builder returns: the controller, its nominal model, its own exponential
/// funnel if it has one.
pub(crate) type Built<const N: usize> = (DynController<N>, DynModel<N>, Option<PpfParams<f64, N>>);

type ControllerFn<const N: usize> = fn(&Table, &str, &Ctl<N>) -> Result<Built<N>, ScenarioError>;

/// A built-in controller kind.
pub(crate) struct ControllerKind<const N: usize> {
    pub kind: Kind<ControllerFn<N>>,
    /// Keys of its table besides `kind` and `label`.
    pub keys: &'static [&'static str],
    /// The laws of F6 in the feasibility report (`docs/funnel_control.md` §4).
    pub laws: fn(&Table) -> Result<Laws<N>, ScenarioError>,
}

impl<const N: usize> ControllerKind<N> {
    /// Every key its table may have.
    pub fn allowed(&self) -> Vec<&'static str> {
        let mut v = vec!["kind", "label"];
        v.extend_from_slice(self.keys);
        v
    }
}

pub(crate) fn find<'a, B>(kinds: &'a [Kind<B>], name: &str) -> Option<&'a Kind<B>> {
    kinds.iter().find(|k| k.name == name)
}

pub(crate) fn names<B>(kinds: &[Kind<B>]) -> Vec<&'static str> {
    kinds.iter().map(|k| k.name).collect()
}

// ---- fields from the parameter structs ----

fn render(v: &Value) -> String {
    match v {
        Value::Array(a) if a.len() > 1 && a.iter().all(|x| x == &a[0]) && !matches!(a[0], Value::Table(_)) => {
            format!("[{}; N]", render(&a[0]))
        }
        Value::Float(f) if f.is_infinite() => if *f > 0.0 { "inf" } else { "-inf" }.to_string(),
        other => other.to_string(),
    }
}

/// The fields of a parameter struct: its keys and defaults as it serialises, in the order of
/// `notes` (key, units and range). A key without a note, or a note of no key, is marked so the
/// test of the registry fails.
fn from_default<P: Serialize>(p: &P, notes: &[(&'static str, &'static str)]) -> Vec<FieldDoc> {
    let Ok(Value::Table(t)) = Value::try_from(p) else {
        return vec![FieldDoc { key: "!".into(), default: String::new(), about: "!does not serialise to a table" }];
    };
    let mut v: Vec<FieldDoc> = notes
        .iter()
        .map(|(k, about)| FieldDoc {
            key: k.to_string(),
            default: t.get(*k).map(render).unwrap_or_else(|| "!not a field".into()),
            about,
        })
        .collect();
    for (k, val) in &t {
        if !notes.iter().any(|(n, _)| n == k) {
            v.push(FieldDoc { key: k.clone(), default: render(val), about: "!undocumented" });
        }
    }
    v
}

fn f(key: &str, default: &str, about: &'static str) -> FieldDoc {
    FieldDoc { key: key.to_string(), default: default.to_string(), about }
}

fn none() -> Vec<FieldDoc> {
    Vec::new()
}

const N2: usize = 2;

fn no_laws<const N: usize>(_: &Table) -> Result<Laws<N>, ScenarioError> {
    Ok(Laws::default())
}

// ---- [controller] ----

/// The funnel laws' own section: `derivative` (where the law gets `ė`) is the parameters'
/// `velocity`; the old spelling is refused naming the new key.
fn funnel_section<P: Serialize + serde::de::DeserializeOwned>(
    t: &Table,
    key: &str,
    path: &str,
    base: &P,
) -> Result<P, ScenarioError> {
    let sp = join(path, key);
    let mut own = table_at(t, key, path)?.cloned().unwrap_or_default();
    if own.contains_key("velocity") {
        return Err(ScenarioError::invalid(
            join(&sp, "velocity"),
            format!(
                "renamed: where the law gets ė is `derivative` (e.g. [{sp}] derivative = {{ eso = {{ omega_o = [..] }} }}); \
                 `[{path}] velocity` is the velocity estimator wrapping the controller"
            ),
        ));
    }
    if let Some(d) = own.remove("derivative") {
        own.insert("velocity".into(), d);
    }
    let mut outer = t.clone();
    outer.insert(key.into(), Value::Table(own));
    section(&outer, key, path, base).map_err(|mut e| {
        if let Some(f) = &e.field {
            let old = join(&sp, "velocity");
            if f == &old || f.starts_with(&format!("{old}.")) {
                e.field = Some(format!("{}{}", join(&sp, "derivative"), &f[old.len()..]));
            }
        }
        e
    })
}

fn funnel_fields<P: Serialize>(p: &P, notes: &[(&'static str, &'static str)]) -> Vec<FieldDoc> {
    from_default(p, notes)
        .into_iter()
        .map(|mut x| {
            if x.key == "velocity" {
                x.key = "derivative".into();
            }
            x
        })
        .collect()
}

const DERIVATIVE: &str =
    "where the law gets ė: `\"measured\"`, `\"two_sample\"` or `{ eso = { omega_o = [..] } }` (rad/s, > 0)";
const ACCEL_LIMIT: &str = "largest commanded |u_i| (rad/s², > 0; inf: none)";

fn funnel_parts<const N: usize>(t: &Table, path: &str, cx: &Ctl<N>) -> Result<FunnelParts<N>, ScenarioError>
where
    Count<N>: Counted<N>,
{
    let m = model_of(table_at(t, "model", path)?, &join(path, "model"), cx)?;
    let o = observer(table_at(t, "observer", path)?, &join(path, "observer"), cx, &m, "none")?;
    let (f, fp) = funnel(table_at(t, "funnel", path)?, &join(path, "funnel"), cx)?;
    Ok((m, o, f, fp))
}

type FunnelParts<const N: usize> = (DynModel<N>, DynObserver<N>, DynFunnel<N>, Option<PpfParams<f64, N>>);

/// `[controller.ppsmc_hardened]`: what is stated about the plant (`ppsmc::robust::PlantBounds`),
/// the regime the `b̂` box is sized for, the position sensor the gate is set for, and the
/// configurations the bounds are maximised over (the centre and Halton points of a box).
#[derive(Deserialize)]
#[serde(deny_unknown_fields, bound = "")]
struct HardenedSpec<const N: usize> {
    bounds: ppsmc::robust::PlantBounds<f64, N>,
    #[serde(default = "saturated")]
    regime: ppsmc::robust::Regime<f64, N>,
    #[serde(default = "zeros", with = "ppsmc::serde_arrays")]
    resolution: [f64; N],
    #[serde(default = "zeros", with = "ppsmc::serde_arrays")]
    noise_std: [f64; N],
    #[serde(default = "super::spec::yes")]
    start_at_bound: bool,
    #[serde(default)]
    input_delay: u8,
    #[serde(default = "minus_pi", with = "ppsmc::serde_arrays")]
    lower: [f64; N],
    #[serde(default = "plus_pi", with = "ppsmc::serde_arrays")]
    upper: [f64; N],
    #[serde(default = "samples")]
    samples: usize,
}

fn saturated<const N: usize>() -> ppsmc::robust::Regime<f64, N> {
    ppsmc::robust::Regime::Saturated
}
fn zeros<const N: usize>() -> [f64; N] {
    [0.0; N]
}
fn minus_pi<const N: usize>() -> [f64; N] {
    [-core::f64::consts::PI; N]
}
fn plus_pi<const N: usize>() -> [f64; N] {
    [core::f64::consts::PI; N]
}
fn samples() -> usize {
    HARDENED_SAMPLES
}

/// Configurations the hardened law's bounds are maximised over by default.
const HARDENED_SAMPLES: usize = 512;
/// At most this many configurations (each costs a Cholesky and `2N` model evaluations).
const HARDENED_SAMPLES_MAX: usize = 100_000;

impl<const N: usize> HardenedSpec<N> {
    /// The box's centre and `samples − 1` Halton points of it.
    fn configurations(&self, path: &str) -> Result<Vec<[f64; N]>, ScenarioError> {
        for i in 0..N {
            let (lo, hi) = (self.lower[i], self.upper[i]);
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(ScenarioError::invalid(
                    format!("{}[{i}]", join(path, "lower")),
                    format!("lower = {lo}, upper = {hi}: finite with lower <= upper"),
                ));
            }
        }
        if !(1..=HARDENED_SAMPLES_MAX).contains(&self.samples) {
            return Err(ScenarioError::invalid(
                join(path, "samples"),
                format!("{}: 1 ..= {HARDENED_SAMPLES_MAX}", self.samples),
            ));
        }
        let mut v = vec![core::array::from_fn(|i| 0.5 * (self.lower[i] + self.upper[i]))];
        for k in 1..self.samples as u64 {
            let h: [f64; N] = ppsmc_dynamics::bounds::halton_point(k);
            v.push(core::array::from_fn(|i| self.lower[i] + h[i] * (self.upper[i] - self.lower[i])));
        }
        Ok(v)
    }
}

fn hardened_fields() -> Vec<FieldDoc> {
    vec![
        f(
            "bounds",
            "required",
            "the stated plant: `v_max` (rad/s, > 0), `inertia_ratio` [λ_lo ≤ 1 ≤ λ_hi] of M0⁻¹M, `inertia_rate_error` (kg·m²/s, ≥ 0), `lumped_torque` n̄, `lumped_torque_rate` ṅ0, `lumped_torque_slope` s (≥ 0, per joint; docs/funnel_control.md §5)",
        ),
        f(
            "regime",
            "\"saturated\"",
            "what the b̂ box is sized for: `\"saturated\"` or `{ operational = { accel = [..] } }` (rad/s², > 0)",
        ),
        f("resolution", "[0.0; N]", "encoder resolution the gate is set for (rad, ≥ 0)"),
        f("noise_std", "[0.0; N]", "position noise σ the gate is set for (rad, ≥ 0)"),
        f("start_at_bound", "true", "start the adaptation at the bound, b̂(0) = (G, 0, 0)"),
        f("input_delay", "0", "samples between a command and the drive applying it (≤ 8)"),
        f("lower", "[-π; N]", "lower corner of the configurations the bounds are maximised over (rad)"),
        f("upper", "[π; N]", "upper corner (rad, ≥ lower)"),
        f("samples", "512", "configurations: the box's centre and Halton points (1 ..= 100000)"),
    ]
}

/// Every built-in controller kind (for `N` joints).
pub(crate) fn controllers<const N: usize>() -> Vec<ControllerKind<N>>
where
    Count<N>: Counted<N>,
{
    vec![
        ControllerKind {
            kind: Kind {
                name: "ppsmc",
                about: "the paper's composite law (eq 44), composed of the part sections",
                fields: none,
                build: |t, path, cx| {
                    let m = model_of(table_at(t, "model", path)?, &join(path, "model"), cx)?;
                    let o = observer(table_at(t, "observer", path)?, &join(path, "observer"), cx, &m, "asmdo")?;
                    let (f, fp) = funnel(table_at(t, "funnel", path)?, &join(path, "funnel"), cx)?;
                    let s = surface(table_at(t, "surface", path)?, &join(path, "surface"), cx)?;
                    let r = reaching(table_at(t, "reaching", path)?, &join(path, "reaching"), cx)?;
                    let rob = robust(t.get("robust"), &join(path, "robust"))?;
                    let c = Ppsmc::new(m.clone(), o, f, s, r, rob, cx.spec.drive()).map_err(|e| ppsmc_err(path, e))?;
                    Ok((DynController::of(c), m, fp))
                },
            },
            keys: &["model", "velocity", "observer", "funnel", "surface", "reaching", "robust"],
            laws: no_laws,
        },
        ControllerKind {
            kind: Kind {
                name: "ppsmc_hardened",
                about: "the paper's law hardened (docs/funnel_control.md §5): ASMDO bounds, anti-windup and the plausibility gate derived from the stated plant bounds of [controller.ppsmc_hardened]; `ppsmc design` writes them",
                fields: hardened_fields,
                build: |t, path, cx| {
                    let m = model_of(table_at(t, "model", path)?, &join(path, "model"), cx)?;
                    let opath = join(path, "observer");
                    let empty = Table::new();
                    let ot = table_at(t, "observer", path)?.unwrap_or(&empty);
                    let okind = kind_of(ot, &opath, "asmdo")?;
                    if okind != "asmdo" {
                        return Err(ScenarioError::invalid(
                            join(&opath, "kind"),
                            format!("`ppsmc_hardened` hardens the ASMDO: the observer must be `asmdo`, not `{okind}`"),
                        ));
                    }
                    let op = asmdo_params(ot, &opath, "smoothed")?;
                    let hpath = join(path, "ppsmc_hardened");
                    let ht = table_at(t, "ppsmc_hardened", path)?.ok_or_else(|| {
                        ScenarioError::invalid(
                            &hpath,
                            "required: the stated plant bounds (`bounds = { v_max, inertia_ratio, lumped_torque, .. }`); \
                             `ppsmc design` writes them from a [design] statement",
                        )
                    })?;
                    let h: HardenedSpec<N> = de_at(Value::Table(ht.clone()), &hpath)?;
                    let configs = h.configurations(&hpath)?;
                    let drive = cx.spec.drive();
                    let sensor = ppsmc::robust::Sensor { resolution: h.resolution, noise_std: h.noise_std };
                    let (mut hardening, gate) =
                        ppsmc::robust::harden(&op, &drive, &m, configs, &h.bounds, &h.regime, &sensor)
                            .map_err(|e| param(&hpath, e))?;
                    hardening.start_at_bound = h.start_at_bound;
                    hardening.input_delay = h.input_delay;
                    let o = Asmdo::<f64, N>::hardened(op, cx.spec.sim.ts, hardening).map_err(|e| param(&opath, e))?;
                    let (f, fp) = funnel(table_at(t, "funnel", path)?, &join(path, "funnel"), cx)?;
                    let s = surface(table_at(t, "surface", path)?, &join(path, "surface"), cx)?;
                    let r = reaching(table_at(t, "reaching", path)?, &join(path, "reaching"), cx)?;
                    let rob = robust(t.get("robust"), &join(path, "robust"))?;
                    let law = Ppsmc::new(m.clone(), o, f, s, r, rob, drive).map_err(|e| ppsmc_err(path, e))?;
                    let c = ppsmc::robust::Gated::new(law, gate).map_err(|e| param(&hpath, e))?;
                    Ok((DynController::of(c), m, fp))
                },
            },
            keys: &["model", "velocity", "observer", "funnel", "surface", "reaching", "robust", "ppsmc_hardened"],
            laws: no_laws,
        },
        ControllerKind {
            kind: Kind {
                name: "tdesmc",
                about: "time-delay-estimation SMC baseline (docs/baselines.md §1); on the paper's arm its defaults are the paper's 2-DoF gains",
                fields: || {
                    from_default(
                        &TdesmcParams::<f64, N2>::default(),
                        &[
                            ("m_bar", "diagonal of the constant inertia M̄ (kg·m², > 0), per joint"),
                            ("lambda", "surface slope Λ_i (1/s, > 0)"),
                            ("k_switch", "switching gain K_i (rad/s², > 0)"),
                            ("eta", "boundary-layer width η of s/(|s| + η) (rad/s, > 0)"),
                        ],
                    )
                },
                build: |t, path, cx| {
                    let base = if paper_arm_plant(&cx.spec.plant) {
                        same::<TdesmcParamsOf, 2, N>(TdesmcParams::paper_2dof())
                            .ok_or_else(|| ScenarioError::invalid(path, "internal: the paper's arm has 2 joints"))?
                    } else {
                        TdesmcParams::default()
                    };
                    let p = section(t, "tdesmc", path, &base)?;
                    let m = model_of(table_at(t, "model", path)?, &join(path, "model"), cx)?;
                    let c = Tdesmc::new(p, cx.spec.drive()).map_err(|e| param(&join(path, "tdesmc"), e))?;
                    Ok((DynController::of(c), m, None))
                },
            },
            keys: &["velocity", "tdesmc"],
            laws: no_laws,
        },
        ControllerKind {
            kind: Kind {
                name: "dosmc",
                about: "disturbance-observer SMC baseline (docs/baselines.md §2)",
                fields: || {
                    from_default(
                        &DosmcParams::<f64, N2>::default(),
                        &[
                            ("l_o", "observer bandwidth L_o (1/s, > 0)"),
                            ("lambda", "surface slope λ_i (1/s, > 0)"),
                            ("k", "linear reaching gain k_i (1/s, ≥ 0)"),
                            ("k_switch", "switching gain K_i (rad/s², ≥ 0)"),
                            ("eta", "boundary-layer width η (rad/s, > 0)"),
                        ],
                    )
                },
                build: |t, path, cx| {
                    let p = section(t, "dosmc", path, &DosmcParams::default())?;
                    let m = model_of(table_at(t, "model", path)?, &join(path, "model"), cx)?;
                    let c = Dosmc::new(m.clone(), p, cx.spec.drive()).map_err(|e| param(&join(path, "dosmc"), e))?;
                    Ok((DynController::of(c), m, None))
                },
            },
            keys: &["model", "velocity", "dosmc"],
            laws: no_laws,
        },
        ControllerKind {
            kind: Kind {
                name: "ladrc",
                about: "linear active-disturbance-rejection baseline (docs/baselines.md §3)",
                fields: || {
                    from_default(
                        &LadrcParams::<f64, N2>::default(),
                        &[
                            ("omega_c", "controller bandwidth ω_c (rad/s, > 0)"),
                            ("omega_o", "extended-state-observer bandwidth ω_o (rad/s, > 0)"),
                        ],
                    )
                },
                build: |t, path, cx| {
                    let p = section(t, "ladrc", path, &LadrcParams::default())?;
                    let m = model_of(table_at(t, "model", path)?, &join(path, "model"), cx)?;
                    let c = Ladrc::new(m.clone(), p, cx.spec.drive()).map_err(|e| param(&join(path, "ladrc"), e))?;
                    Ok((DynController::of(c), m, None))
                },
            },
            keys: &["model", "velocity", "ladrc"],
            laws: no_laws,
        },
        ControllerKind {
            kind: Kind {
                name: "funnel_rd2",
                about: "relative-degree-2 funnel law: Berger–Lê–Reis or low-complexity (docs/funnel_control.md §1)",
                fields: || {
                    funnel_fields(
                        &FunnelParams::<f64, N2>::default(),
                        &[
                            ("form", "`\"berger_le_reis\"` or `\"low_complexity\"`"),
                            ("gamma", "gain scale γ_i (rad/s², > 0): u = −γ k1 v"),
                            ("nu", "Berger–Lê–Reis: velocity-stage width ν_i (1/s, > 0)"),
                            ("alpha", "Berger–Lê–Reis: position-stage rate α_i (1/s, > 0)"),
                            ("kappa", "low-complexity: surface slope κ_i (1/s, > a of the funnel)"),
                            ("theta", "low-complexity: margin θ (0 < θ < 1)"),
                            ("velocity", DERIVATIVE),
                            ("accel_limit", ACCEL_LIMIT),
                        ],
                    )
                },
                build: |t, path, cx| {
                    let (m, o, f, fp) = funnel_parts(t, path, cx)?;
                    let p = funnel_section(t, "funnel_rd2", path, &FunnelParams::<f64, N>::default())?;
                    let c = FunnelRd2::new(m.clone(), f, o, p, cx.spec.drive())
                        .map_err(|e| param(&join(path, "funnel_rd2"), e))?;
                    Ok((DynController::of(c), m, fp))
                },
            },
            keys: &["model", "velocity", "observer", "funnel", "funnel_rd2"],
            laws: |t| {
                let p = funnel_section(t, "funnel_rd2", "controller", &FunnelParams::<f64, N>::default())?;
                Ok(Laws { funnel: Some(p), ..Laws::default() })
            },
        },
        ControllerKind {
            kind: Kind {
                name: "funnel_sampled",
                about: "sampled-data funnel law with a guaranteed bound at the samples (docs/funnel_control.md §2)",
                fields: || {
                    funnel_fields(
                        &SampledFunnelParams::<f64, N2>::default(),
                        &[
                            ("kappa", "surface slope κ_i (1/s, > a of the funnel; κ Ts < 1)"),
                            ("theta", "margin θ of ψ_ξ = θ(ψ̇ + κψ) (0 < θ < 1)"),
                            ("lambda", "threshold λ of the push (0 < λ < 1)"),
                            ("push", "constant part U_c,i of the push (rad/s², > 0)"),
                            ("velocity", DERIVATIVE),
                            ("accel_limit", ACCEL_LIMIT),
                        ],
                    )
                },
                build: |t, path, cx| {
                    let (m, o, f, fp) = funnel_parts(t, path, cx)?;
                    let p = funnel_section(t, "funnel_sampled", path, &SampledFunnelParams::<f64, N>::default())?;
                    let c = SampledFunnel::new(m.clone(), f, o, p, cx.spec.drive())
                        .map_err(|e| param(&join(path, "funnel_sampled"), e))?;
                    Ok((DynController::of(c), m, fp))
                },
            },
            keys: &["model", "velocity", "observer", "funnel", "funnel_sampled"],
            laws: |t| {
                let p = funnel_section(t, "funnel_sampled", "controller", &SampledFunnelParams::<f64, N>::default())?;
                Ok(Laws { sampled: Some(p), ..Laws::default() })
            },
        },
        ControllerKind {
            kind: Kind {
                name: "funnel_constrained",
                about: "input-constrained funnel law with a fallback when its conditions fail (docs/funnel_control.md §3)",
                fields: || {
                    funnel_fields(
                        &ConstrainedFunnelParams::<f64, N2>::default(),
                        &[
                            ("k1", "position-stage rate k1_i (1/s, > 0)"),
                            ("k2", "velocity-stage push k2_i (rad/s², > 0)"),
                            ("theta_s", "velocity-funnel fraction θ_s (0 < θ_s < 1)"),
                            ("fallback", "what to do when the conditions fail"),
                            ("velocity", DERIVATIVE),
                            ("accel_limit", ACCEL_LIMIT),
                        ],
                    )
                },
                build: |t, path, cx| {
                    let (m, o, f, fp) = funnel_parts(t, path, cx)?;
                    let p =
                        funnel_section(t, "funnel_constrained", path, &ConstrainedFunnelParams::<f64, N>::default())?;
                    let c = ConstrainedFunnel::new(m.clone(), f, o, p, cx.spec.drive())
                        .map_err(|e| param(&join(path, "funnel_constrained"), e))?;
                    Ok((DynController::of(c), m, fp))
                },
            },
            keys: &["model", "velocity", "observer", "funnel", "funnel_constrained"],
            laws: |t| {
                let p = funnel_section(
                    t,
                    "funnel_constrained",
                    "controller",
                    &ConstrainedFunnelParams::<f64, N>::default(),
                )?;
                Ok(Laws { constrained: Some(p), ..Laws::default() })
            },
        },
        ControllerKind {
            kind: Kind {
                name: "dual_motor",
                about: "dual-motor joints (plant kind `dual_motor`): a controller per motor side and an anti-backlash strategy",
                fields: none,
                build: |_, path, _| {
                    Err(ScenarioError::invalid(
                        join(path, "kind"),
                        "`dual_motor` composes the controllers of dual-motor joints: use it at [controller] of a plant of kind `dual_motor`",
                    ))
                },
            },
            keys: &["primary", "auxiliary", "anti_backlash"],
            laws: no_laws,
        },
    ]
}

// ---- the parts ----

/// `[controller.model]` kinds (one builder: the kinds share their keys).
pub(crate) fn models<const N: usize>() -> Vec<Kind<()>> {
    fn common() -> Vec<FieldDoc> {
        vec![
            f("mass_scale", "1.0", "factor on the link masses: one number or per joint (> 0)"),
            f("inertia_scale", "1.0", "factor on the link inertias: one number or per joint (> 0)"),
            f(
                "payload",
                "none",
                "the payload the controller assumes (two-link: `{ link, mass }`; URDF: `{ mass, com, inertia }`)",
            ),
            f(
                "reflected",
                "dual-motor joints: `{ share = 0.5 }`",
                "`{ share, motor_inertia }`: the load's inertia shared, plus each motor's reflected inertia (kg·m²)",
            ),
        ]
    }
    fn urdf_keys() -> Vec<FieldDoc> {
        vec![
            f("armature", "none", "rotor inertia per joint added to the chain (kg·m², ≥ 0)"),
            f("joint_terms", "false", "keep the URDF's friction and armature in the model"),
        ]
    }
    vec![
        Kind {
            name: "plant",
            about: "the plant's own description without what only the truth has (inertia error, payload, URDF friction)",
            fields: || {
                let mut v = common();
                v.extend(urdf_keys());
                v
            },
            build: (),
        },
        Kind {
            name: "two_link",
            about: "a two-link arm of its own links (N = 2)",
            fields: || {
                let mut v = vec![f("links", "the plant's", "Table 1's `l1, l2, m1, m2, i01, i02, g, coefficients`")];
                v.extend(common());
                v
            },
            build: (),
        },
        Kind {
            name: "urdf",
            about: "a serial chain of its own URDF file",
            fields: || {
                let mut v = vec![
                    f("urdf", "the plant's", "URDF file, relative to the scenario file"),
                    f("base", "the plant's", "base link"),
                    f("tip", "the plant's", "tip link"),
                    f("branches", "\"reject\"", "moving joints off the chain: `\"reject\"` or `\"lock_at_zero\"`"),
                ];
                v.extend(urdf_keys());
                v.extend(common());
                v
            },
            build: (),
        },
        Kind {
            name: "diagonal",
            about: "a constant diagonal inertia",
            fields: || {
                let mut v = vec![f("inertia", "required", "diagonal inertia per joint (kg·m², > 0)")];
                v.extend(common());
                v
            },
            build: (),
        },
    ]
}

type ObserverFn<const N: usize> = fn(&Table, &str, &Ctl<N>, &DynModel<N>) -> Result<DynObserver<N>, ScenarioError>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NonlinearDoSpec<const N: usize> {
    #[serde(with = "ppsmc::serde_arrays")]
    l_o: [f64; N],
}

fn no_parameters(t: &Table, path: &str, what: &str) -> Result<(), ScenarioError> {
    match t.keys().find(|k| *k != "kind") {
        Some(k) => Err(ScenarioError::invalid(join(path, k), format!("{what} has no parameters"))),
        None => Ok(()),
    }
}

/// The ASMDO's parameters of an `asmdo` observer table: its `preset` (`default` when absent)
/// overridden by the table's other keys.
fn asmdo_params(t: &Table, path: &str, default: &str) -> Result<AsmdoParams<f64>, ScenarioError> {
    let preset: String = field(t, "preset", path)?.unwrap_or_else(|| default.into());
    let base = match preset.as_str() {
        "reproduction" => AsmdoParams::default(),
        "literal" => AsmdoParams::paper_literal(),
        "smoothed" => AsmdoParams::smoothed(),
        other => {
            return Err(ScenarioError::invalid(
                join(path, "preset"),
                format!("unknown preset `{other}`, expected one of `reproduction`, `literal`, `smoothed`"),
            ));
        }
    };
    resolve(&base, &without(t, &["kind", "preset"]), path)
}

/// `[controller.observer]` kinds.
pub(crate) fn observers<const N: usize>() -> Vec<Kind<ObserverFn<N>>> {
    vec![
        Kind {
            name: "asmdo",
            about: "the paper's adaptive sliding-mode disturbance observer (eqs 16–19)",
            fields: || {
                let mut v = vec![f(
                    "preset",
                    "\"reproduction\"",
                    "the base the other keys override: `\"reproduction\"`, `\"literal\"` (as printed) or `\"smoothed\"`",
                )];
                v.extend(from_default(
                    &AsmdoParams::<f64>::default(),
                    &[
                        ("alpha", "exponent α of sig^α(z) (0 < α < 1, eq 16)"),
                        ("eta1", "linear gain η1 (> 0, eq 16)"),
                        ("eta2", "terminal gain η2 (> 0, eq 16)"),
                        ("lambda", "σ-leakage λ of the adaptive law (≥ 0, eq 19)"),
                        ("c", "constant switching gain c (> 0, eq 18)"),
                        ("dead_zone", "dead zone ϑ of the adaptive law (≥ 0, eq 19)"),
                        ("b0", "initial estimate b̂(0), with b̂1 ≥ |b̂3|, b̂2 ≥ 0"),
                        ("adaptation_gain", "adaptation gain Γ on eq 19 (> 0)"),
                        ("switching", "sgn(s1) in eq 18 (`\"sign\"`) or a boundary layer"),
                        ("zdot_filter", "time constant of a low-pass on ż (s, ≥ 0; 0: none)"),
                    ],
                ));
                v
            },
            build: |t, path, cx, _| {
                let p = asmdo_params(t, path, "reproduction")?;
                Ok(DynObserver::new(Asmdo::<f64, N>::new(p, cx.spec.sim.ts).map_err(|e| param(path, e))?))
            },
        },
        Kind {
            name: "nonlinear_do",
            about: "the nonlinear disturbance observer of the DOSMC baseline",
            fields: || vec![f("l_o", "required", "observer bandwidth per joint (1/s, > 0)")],
            build: |t, path, cx, _| {
                let p: NonlinearDoSpec<N> = de_at(Value::Table(without(t, &["kind"])), path)?;
                Ok(DynObserver::new(NonlinearDo::<f64, N>::new(p.l_o, cx.spec.sim.ts).map_err(|e| param(path, e))?))
            },
        },
        Kind {
            name: "momentum",
            about: "generalised-momentum observer of the model's Φ (docs/estimation.md)",
            fields: || {
                from_default(
                    &MomentumParams::<f64, N2>::default(),
                    &[("gain", "bandwidth K_i of the residual ṙ = K(M0Φ − r) (1/s, > 0)")],
                )
            },
            build: |t, path, cx, model| {
                let p = section_of(t, &MomentumParams::<f64, N>::default(), path)?;
                let o = MomentumObserver::new(model.clone(), p, cx.spec.sim.ts).map_err(|e| param(path, e))?;
                Ok(DynObserver::new(o))
            },
        },
        Kind {
            name: "none",
            about: "no observer: Φ̂ = 0 (the funnel laws' default)",
            fields: none,
            build: |t, path, cx, _| {
                no_parameters(t, path, "the observer `none`")?;
                Ok(DynObserver::new(NoObserver::<f64>::new(cx.spec.sim.ts).map_err(|e| param(path, e))?))
            },
        },
    ]
}

type FunnelFn<const N: usize> =
    fn(&Table, &str, &Ctl<N>) -> Result<(DynFunnel<N>, Option<PpfParams<f64, N>>), ScenarioError>;

/// `[controller.funnel]` kinds.
pub(crate) fn funnels<const N: usize>() -> Vec<Kind<FunnelFn<N>>> {
    vec![Kind {
        name: "exponential",
        about: "the exponential performance function ρ(t) = (μ0 − μ)e^{−at} + μ, bound ε_i ρ (eq 8, Table 2)",
        fields: || {
            from_default(
                &PpfParams::<f64, N2>::default(),
                &[
                    ("a", "convergence rate a (1/s, > 0)"),
                    ("mu0", "initial radius μ0 (rad, > μ)"),
                    ("mu", "steady-state radius μ (rad, > 0)"),
                    ("epsilon", "per-joint fractions ε_i (0 < ε_i ≤ 1)"),
                ],
            )
        },
        build: |t, path, _| {
            let p: PpfParams<f64, N> = de_at(Value::Table(without(t, &["kind"])), path)?;
            Ok((DynFunnel::new(ExponentialPpf::new(p).map_err(|e| param(path, e))?), Some(p)))
        },
    }]
}

type SurfaceFn<const N: usize> = fn(&Table, &str, &Ctl<N>) -> Result<DynSurface<N>, ScenarioError>;

/// `[controller.surface]` kinds.
pub(crate) fn surfaces<const N: usize>() -> Vec<Kind<SurfaceFn<N>>> {
    vec![Kind {
        name: "nftsm",
        about: "the paper's nonsingular fast terminal sliding surface (eq 26)",
        fields: || {
            from_default(
                &NftsmParams::<f64>::default(),
                &[
                    ("zeta1", "ζ1 (> 0)"),
                    ("zeta2", "ζ2 (1/s, > 0)"),
                    ("upsilon", "υ (½ ≤ υ < 1); the surface exponent is 1/υ"),
                    ("f", "which f of eq 42"),
                    ("f_switching", "sig^{2−1/υ}(u) in f: exact, or |u|^{2−1/υ} BLF(u) (Remark 6)"),
                ],
            )
        },
        build: |t, path, _| {
            let p: NftsmParams<f64> = de_at(Value::Table(without(t, &["kind"])), path)?;
            Ok(DynSurface::new(NftsmSurface::new(p).map_err(|e| param(path, e))?))
        },
    }]
}

type ReachingFn<const N: usize> = fn(&Table, &str, &Ctl<N>) -> Result<DynReaching<N>, ScenarioError>;

/// `[controller.reaching]` kinds.
pub(crate) fn reachings<const N: usize>() -> Vec<Kind<ReachingFn<N>>> {
    vec![Kind {
        name: "fast_tsm",
        about: "the paper's fast terminal reaching law (eq 33)",
        fields: || {
            from_default(
                &FastTsmParams::<f64>::default(),
                &[
                    ("gamma1", "linear gain γ1 (> 0)"),
                    ("gamma2", "terminal gain γ2 (> 0)"),
                    ("beta", "terminal exponent β (0 < β < 1)"),
                    ("x1", "R(s) floor x1 (0 < x1 < 1)"),
                    ("y1", "R(s) rate y1 (> 0)"),
                    ("z1", "R(s) exponent z1, an even integer ≥ 2"),
                ],
            )
        },
        build: |t, path, _| {
            let p: FastTsmParams<f64> = de_at(Value::Table(without(t, &["kind"])), path)?;
            Ok(DynReaching::new(FastTsmReachingLaw::new(p).map_err(|e| param(path, e))?))
        },
    }]
}

/// `[controller.robust]` kinds (parsed by `build::robust`, which reads these names).
pub(crate) fn robust_terms() -> Vec<Kind<()>> {
    vec![
        Kind {
            name: "surface_boundary_layer",
            about: "−β BLF(s2), BLF(s) = s/(|s| + η): the Lyapunov-consistent default",
            fields: || {
                vec![f("beta", "1.0", "β_γ (rad/s², ≥ 0; Table 2)"), f("eta", "0.05", "boundary-layer width η (> 0)")]
            },
            build: (),
        },
        Kind {
            name: "printed_observer_sign",
            about: "−(ψΘ)⁻¹ β sgn(s1) as printed in eq 42 (needs an observer with a residual)",
            fields: || vec![f("beta", "1.0", "β_γ (≥ 0)")],
            build: (),
        },
        Kind { name: "none", about: "no robust term", fields: none, build: () },
    ]
}

type VelocityFn<const N: usize> =
    fn(&Table, &str, DynController<N>, &Ctl<N>) -> Result<DynController<N>, ScenarioError>;

/// `[controller.velocity]` kinds: a velocity estimator wrapping the controller.
/// `c` fed the velocities of estimator `e` (an error at `path`).
fn wrapped<const N: usize, E>(c: DynController<N>, e: E, path: &str) -> Result<DynController<N>, ScenarioError>
where
    E: ppsmc::estimator::VelocityEstimator<f64, N> + Clone + 'static,
{
    Ok(DynController::of(WithVelocity::new(c, e).map_err(|e| param(path, e))?))
}

pub(crate) fn velocities<const N: usize>() -> Vec<Kind<VelocityFn<N>>> {
    vec![
        Kind {
            name: "measured",
            about: "the measured q̇ (no estimator)",
            fields: none,
            build: |t, path, c, _| {
                no_parameters(t, path, "the velocity estimator `measured`")?;
                Ok(c)
            },
        },
        Kind {
            name: "backward_difference",
            about: "(q_k − q_{k−1})/Ts",
            fields: none,
            build: |t, path, c, cx| {
                no_parameters(t, path, "the velocity estimator `backward_difference`")?;
                let e = BackwardDifference::<f64, N>::new(cx.spec.sim.ts).map_err(|e| param(path, e))?;
                wrapped(c, e, path)
            },
        },
        Kind {
            name: "two_sample",
            about: "v_k = (q_k − q_{k−1})/Δt + (Δt/2)·a_{k−1}, a the controller's applied acceleration where it reports one",
            fields: none,
            build: |t, path, c, cx| {
                no_parameters(t, path, "the velocity estimator `two_sample`")?;
                let e = TwoSample::<f64, N>::new(cx.spec.sim.ts).map_err(|e| param(path, e))?;
                wrapped(c, e, path)
            },
        },
        Kind {
            name: "eso",
            about: "third-order extended state observer on q, poles at e^{−ω_o Ts} (docs/estimation.md)",
            fields: || vec![f("omega_o", "required", "observer bandwidth ω_o (rad/s, > 0), per joint")],
            build: |t, path, c, cx| {
                #[derive(Deserialize)]
                #[serde(deny_unknown_fields, bound = "")]
                struct EsoSpec<const N: usize> {
                    #[serde(with = "ppsmc::serde_arrays")]
                    omega_o: [f64; N],
                }
                let p: EsoSpec<N> = de_at(Value::Table(without(t, &["kind"])), path)?;
                let e = Eso::new(p.omega_o, cx.spec.sim.ts).map_err(|e| param(path, e))?;
                wrapped(c, e, path)
            },
        },
        Kind {
            name: "levant",
            about: "Levant's robust exact differentiator (docs/estimation.md)",
            fields: || {
                vec![
                    f("lipschitz", "required", "bound L_i on the third derivative of q_i (rad/s³, > 0)"),
                    f("filtering", "required", "the filtering differentiator (n_f = 1) instead of the plain one"),
                ]
            },
            build: |t, path, c, cx| {
                let p: LevantParams<f64, N> = de_at(Value::Table(without(t, &["kind"])), path)?;
                let e = Levant::new(p, cx.spec.sim.ts).map_err(|e| param(path, e))?;
                wrapped(c, e, path)
            },
        },
        Kind {
            name: "kalman",
            about: "constant-acceleration Kalman filter on the positions (docs/estimation.md)",
            fields: || {
                vec![
                    f("jerk_density", "required", "spectral density q_j of the white jerk (rad²/s⁵, > 0), per joint"),
                    f("measurement_variance", "required", "variance R of a position sample (rad², > 0), per joint"),
                    f("initial_std", "required", "[velocity, acceleration] standard deviations at a reset (> 0)"),
                ]
            },
            build: |t, path, c, cx| {
                let p: KalmanParams<f64, N> = de_at(Value::Table(without(t, &["kind"])), path)?;
                let e = ConstantAccelerationKalman::new(p, cx.spec.sim.ts).map_err(|e| param(path, e))?;
                wrapped(c, e, path)
            },
        },
    ]
}

/// `[controller.anti_backlash]` kinds of dual-motor joints (built by `build::dual_parts`).
pub(crate) fn anti_backlash() -> Vec<Kind<()>> {
    vec![
        Kind {
            name: "apdmab",
            about: "adaptive preload dual-motor anti-backlash (docs/dual_motor.md)",
            fields: || {
                let mut v = vec![
                    f("preset", "\"rated\"", "the base: `\"rated\"`, from `rated`"),
                    f(
                        "rated",
                        "{ tau_rated = torque_limit, omega_a = 20.0, leak_ratio = 0.1 }",
                        "rated torque per joint (N·m), admittance bandwidth (rad/s), leak as a fraction of the mesh stiffness",
                    ),
                ];
                let p = ApdmabParams::<f64, N2>::from_rated([10.0; N2], [1.0; N2]);
                v.extend(
                    from_default(
                        &p,
                        &[
                            ("tau_l", "lower threshold τ_l (N·m, ≥ 0; eqs 1–2)"),
                            ("tau_p", "preload target τ_p (τ_l < τ_p < τ_u; eq 5)"),
                            ("tau_u", "upper threshold τ_u (N·m; eqs 1–2)"),
                            ("l", "admittance damping l (N·m·s/rad, > 0)"),
                            ("h", "leak h on the offset (N·m/rad, ≥ 0; Ts h/l ≤ 1)"),
                            ("x0", "initial offset x_0 (rad)"),
                            ("x_limit", "hard limit |x| ≤ x_limit (rad, > 0)"),
                            ("form", "which update of eq 4"),
                            ("direction", "what names the driving motor"),
                            ("startup", "run the forced start-up preload first"),
                            ("startup_tolerance", "start-up ends once |p − τ_p| < tol · τ_p (0 < tol < 1) …"),
                            ("startup_hold", "… for this many samples (≥ 1)"),
                            ("startup_filter", "time constant of the low-pass on p during start-up (s, ≥ 0)"),
                            (
                                "freeze_at_rest",
                                "true: the paper's mode sets also at rest (q̇_d = 0), which can freeze the offset; false: force control at rest (docs/dual_motor.md §2)",
                            ),
                        ],
                    )
                    .into_iter()
                    .map(|mut x| {
                        x.default = "from `rated`".into();
                        x
                    }),
                );
                v
            },
            build: (),
        },
        Kind {
            name: "fixed_offset",
            about: "a constant position offset between the motors",
            fields: || vec![f("offset", "2b (both gears' backlash)", "offset per joint (rad)")],
            build: (),
        },
    ]
}

fn friction_fields() -> Vec<FieldDoc> {
    vec![f(
        "friction",
        "eq 50 per joint",
        "Stribeck friction per joint: `coulomb, stiction, viscous` (N·m, N·m·s/rad, ≥ 0), `stribeck_velocity` (rad/s, > 0), `shape`",
    )]
}

fn two_link_arm_fields() -> Vec<FieldDoc> {
    let d = TwoLinkArmSpec::default();
    let mut v = vec![
        f("links", "Table 1", "`l1, l2` (m), `m1, m2` (kg), `i01, i02` (kg·m²), `g` (m/s²), `coefficients`"),
        f(
            "inertia_error",
            &d.inertia_error.to_string(),
            "relative inertia error of the true arm, IΔ = inertia_error · I0",
        ),
    ];
    v.extend(friction_fields());
    v.push(f("gravity", &d.gravity.to_string(), "gravity in the arm's plane (false: a horizontal arm)"));
    v.push(f("payload", "none", "`{ link = 2, mass }` on the true arm only (kg, ≥ 0)"));
    v
}

fn urdf_plant_fields() -> Vec<FieldDoc> {
    vec![
        f("urdf", "required", "URDF file, relative to the scenario file (not xacro)"),
        f("base", "required", "base link"),
        f("tip", "required", "tip link (N = the moving joints between base and tip, 1 to 7)"),
        f("branches", "\"reject\"", "moving joints off the chain: `\"reject\"` or `\"lock_at_zero\"`"),
        f("coulomb_smoothing", "0.01", "smoothing velocity of the URDF's Coulomb friction (rad/s, > 0)"),
        f("joint_friction", "true", "keep the URDF's `<dynamics>` friction"),
        f(
            "mass_scale",
            "1.0",
            "factor on every link's mass, centre of mass kept (> 0; the design's verification draws it)",
        ),
        f("inertia_scale", "1.0", "factor on every link's rotational inertia about its centre of mass (> 0)"),
        f("armature", "none", "rotor inertia per joint (kg·m², ≥ 0)"),
        f("friction", "none", "Stribeck friction per joint on top of the URDF's"),
        f("gravity", "[0.0, 0.0, -9.81]", "gravity vector (m/s²)"),
        f("payload", "none", "`{ mass, com, inertia }` at the tip from the start (kg, m, kg·m²)"),
        f("payload_change", "none", "`{ time, mass, com, inertia }`: a pick-up (or, without mass, a drop) at a time"),
        f(
            "check_limits",
            "true",
            "refuse a reference outside the URDF's joint position and velocity limits, and end a run that leaves the position limits (false: neither)",
        ),
    ]
}

/// `[plant]` kinds (counted and built by `build`, which reads these names).
pub(crate) fn plants() -> Vec<Kind<()>> {
    vec![
        Kind {
            name: "two_link_arm",
            about: "the paper's arm (eq 48, Table 1; N = 2)",
            fields: two_link_arm_fields,
            build: (),
        },
        Kind { name: "urdf", about: "a serial chain from a URDF file", fields: urdf_plant_fields, build: () },
        Kind {
            name: "dual_motor",
            about: "two gear trains with backlash per joint on a load [plant.load]; the controller sees 2N coordinates",
            fields: || {
                let g = Value::try_from(GearParams::default()).map(|v| render(&v)).unwrap_or_default();
                vec![
                    f("load", "required", "the load: a table of a `plant.load` kind"),
                    f(
                        "primary",
                        &g,
                        "gear train per joint: `ratio` (> 0), `rotor_inertia` (kg·m², > 0), `motor_damping`, `mesh_stiffness` (N·m/rad, > 0), `mesh_damping`, `backlash` (rad, half-gap, ≥ 0)",
                    ),
                    f("auxiliary", &g, "the same, the auxiliary motors"),
                    f(
                        "measurement",
                        "\"motor_side\"",
                        "what the encoders measure: `\"motor_side\"` or `\"joint_side\"`",
                    ),
                    f("engagement", "\"dual\"", "which motors drive the load: `\"dual\"` or `\"primary_only\"`"),
                ]
            },
            build: (),
        },
    ]
}

/// `[plant.load]` kinds of dual-motor joints.
pub(crate) fn loads() -> Vec<Kind<()>> {
    vec![
        Kind { name: "two_link_arm", about: "the paper's arm (N = 2)", fields: two_link_arm_fields, build: () },
        Kind { name: "urdf", about: "a serial chain from a URDF file", fields: urdf_plant_fields, build: () },
        Kind {
            name: "inertia",
            about: "one joint on a load inertia",
            fields: || {
                let d = InertiaLoadSpec::default();
                let mut v = vec![f("inertia", &d.inertia.to_string(), "load inertia J_L (kg·m², > 0)")];
                v.push(f("friction", "none", "load Stribeck friction"));
                v
            },
            build: (),
        },
    ]
}

// ---- building through the registry ----

fn builtin_or_registered<S: Slot<In<N> = ()>, const N: usize>(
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
    super::build::registered::<S, N>(t, path, kind, builtin, what, cx)
}

/// `[controller.observer]` (default kind `default`).
pub(crate) fn observer<const N: usize>(
    t: Option<&Table>,
    path: &str,
    cx: &Ctl<N>,
    model: &DynModel<N>,
    default: &str,
) -> Result<DynObserver<N>, ScenarioError>
where
    Count<N>: Counted<N>,
{
    let empty = Table::new();
    let t = t.unwrap_or(&empty);
    let kind = kind_of(t, path, default)?;
    let all = observers::<N>();
    match find(&all, &kind) {
        Some(k) => (k.build)(t, path, cx, model),
        None => builtin_or_registered::<ObserverSlot, N>(t, path, &kind, &names(&all), "observer", cx),
    }
}

/// `[controller.funnel]`; also its parameters when it is the exponential funnel.
pub(crate) fn funnel<const N: usize>(
    t: Option<&Table>,
    path: &str,
    cx: &Ctl<N>,
) -> Result<(DynFunnel<N>, Option<PpfParams<f64, N>>), ScenarioError>
where
    Count<N>: Counted<N>,
{
    let empty = Table::new();
    let t = t.unwrap_or(&empty);
    let kind = kind_of(t, path, "exponential")?;
    let all = funnels::<N>();
    match find(&all, &kind) {
        Some(k) => (k.build)(t, path, cx),
        None => Ok((builtin_or_registered::<FunnelSlot, N>(t, path, &kind, &names(&all), "funnel", cx)?, None)),
    }
}

/// `[controller.surface]`.
pub(crate) fn surface<const N: usize>(
    t: Option<&Table>,
    path: &str,
    cx: &Ctl<N>,
) -> Result<DynSurface<N>, ScenarioError>
where
    Count<N>: Counted<N>,
{
    let empty = Table::new();
    let t = t.unwrap_or(&empty);
    let kind = kind_of(t, path, "nftsm")?;
    let all = surfaces::<N>();
    match find(&all, &kind) {
        Some(k) => (k.build)(t, path, cx),
        None => builtin_or_registered::<SurfaceSlot, N>(t, path, &kind, &names(&all), "surface", cx),
    }
}

/// `[controller.reaching]`.
pub(crate) fn reaching<const N: usize>(
    t: Option<&Table>,
    path: &str,
    cx: &Ctl<N>,
) -> Result<DynReaching<N>, ScenarioError>
where
    Count<N>: Counted<N>,
{
    let empty = Table::new();
    let t = t.unwrap_or(&empty);
    let kind = kind_of(t, path, "fast_tsm")?;
    let all = reachings::<N>();
    match find(&all, &kind) {
        Some(k) => (k.build)(t, path, cx),
        None => builtin_or_registered::<ReachingSlot, N>(t, path, &kind, &names(&all), "reaching law", cx),
    }
}

// ---- the schema ----

fn docs<B>(kinds: &[Kind<B>]) -> Vec<KindDoc> {
    kinds.iter().map(|k| KindDoc { name: k.name, about: k.about, reads: Vec::new(), fields: (k.fields)() }).collect()
}

/// Every section with a `kind`, and every built-in kind of each: what `ppsmc kinds` prints and
/// the kinds tables of `docs/scenarios.md` are generated from.
///
/// ```
/// let schema = ppsmc_sim::scenario::schema();
/// let observer = schema.iter().find(|s| s.path == "controller.observer").unwrap();
/// assert!(observer.kinds.iter().any(|k| k.name == "momentum"));
/// # let f = schema.iter().find(|s| s.path == "controller").unwrap();
/// # assert!(f.kinds.iter().any(|k| k.name == "funnel_rd2"));
/// ```
pub fn schema() -> Vec<SectionDoc> {
    let controllers: Vec<KindDoc> = controllers::<N2>()
        .iter()
        .map(|c| KindDoc { name: c.kind.name, about: c.kind.about, reads: c.keys.to_vec(), fields: (c.kind.fields)() })
        .collect();
    vec![
        SectionDoc { path: "plant", default: "two_link_arm", about: "the truth", kinds: docs(&plants()) },
        SectionDoc {
            path: "plant.load",
            default: "two_link_arm",
            about: "the load of dual-motor joints",
            kinds: docs(&loads()),
        },
        SectionDoc {
            path: "controller",
            default: "ppsmc",
            about: "the controller (`dual_motor` on a dual-motor plant); `label` names it in summaries",
            kinds: controllers,
        },
        SectionDoc {
            path: "controller.model",
            default: "plant",
            about: "what the controller knows of the plant, apart from the truth",
            kinds: docs(&models::<N2>()),
        },
        SectionDoc {
            path: "controller.observer",
            default: "asmdo",
            about: "the estimate Φ̂ of the lumped uncertainty (default `none` for the funnel laws)",
            kinds: docs(&observers::<N2>()),
        },
        SectionDoc {
            path: "controller.funnel",
            default: "exponential",
            about: "the prescribed performance function",
            kinds: docs(&funnels::<N2>()),
        },
        SectionDoc {
            path: "controller.surface",
            default: "nftsm",
            about: "the sliding surface of `ppsmc`",
            kinds: docs(&surfaces::<N2>()),
        },
        SectionDoc {
            path: "controller.reaching",
            default: "fast_tsm",
            about: "the reaching law of `ppsmc`",
            kinds: docs(&reachings::<N2>()),
        },
        SectionDoc {
            path: "controller.robust",
            default: "surface_boundary_layer",
            about: "the robust term of `ppsmc` (eq 42)",
            kinds: docs(&robust_terms()),
        },
        SectionDoc {
            path: "controller.velocity",
            default: "measured",
            about: "a velocity estimator wrapping the controller: the controller sees its q̇ instead of the measured one",
            kinds: docs(&velocities::<N2>()),
        },
        SectionDoc {
            path: "controller.anti_backlash",
            default: "apdmab",
            about: "the anti-backlash strategy of dual-motor joints",
            kinds: docs(&anti_backlash()),
        },
    ]
}

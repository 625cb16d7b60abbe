//! From what a user states about a robot to a controller that keeps the prescribed bound, with
//! its certificate and a Monte Carlo that checks it (`docs/design.md`): `ppsmc design FILE`.
//!
//! ```no_run
//! use ppsmc_sim::design::{DesignOptions, design};
//! use ppsmc_sim::scenario::Scenario;
//!
//! let s = Scenario::load("scenarios/paper_printed.toml".as_ref())?;
//! let d = design(&s, &DesignOptions::default())?;
//! println!("{d}");                           // the choices, the certificate, what would buy a guarantee
//! std::fs::write("designed.toml", d.scenario_toml()?)?;
//! let v = d.verify(None)?;                   // the stated family and faults, a few hundred seeded runs
//! assert!(v.controllers[0].violation_rate <= 0.01);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! The steps, each in its own file: [`statement`] reads `[design]`; `case` computes the
//! robot's bounds over the stated family (the two-link arm in closed form, a URDF chain with
//! `ppsmc_dynamics::bounds::chain_bounds`); [`rule`] chooses every gain from those bounds;
//! the feasibility report (`crate::feasibility`) is the certificate; `verify` writes and runs
//! the Monte Carlo.

mod case;
mod hardened;
pub mod rule;
pub mod statement;
mod verify;

pub use verify::{ACCEPTED_VIOLATION_RATE, Verification};

use crate::feasibility::{FeasibilityReport, Laws, ObserverBounds, report};
use crate::scenario::{Count, Counted, PlantN, Rigid, Scenario, ScenarioError, Spec, SpecRefs, Visitor};
use case::Case;
use core::fmt;
use ppsmc::{Drive, PpfParams};
use toml::{Table, Value};

/// Options of [`design`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DesignOptions {
    /// Search what would buy a guarantee (loop rate, torque, funnel width) and the tightest
    /// funnel the design keeps (default true).
    pub search: bool,
}

impl Default for DesignOptions {
    fn default() -> Self {
        Self { search: true }
    }
}

/// A knob that, turned far enough, makes every row of the certificate hold.
#[derive(Clone, Debug, PartialEq)]
pub struct Purchase {
    /// `"loop rate"`, `"torque limit"` or `"funnel width"`.
    pub knob: &'static str,
    /// The factor on it (`None`: not within the searched range).
    pub factor: Option<f64>,
    /// The value it gives, in words.
    pub value: String,
}

/// One row of the certificate, with the joint count erased.
#[derive(Clone, Debug, PartialEq)]
pub struct CertificateRow {
    /// `F1` … `F6`.
    pub check: String,
    /// What is compared.
    pub what: String,
    /// 1-based joint.
    pub joint: Option<usize>,
    /// Needed.
    pub lhs: f64,
    /// Available.
    pub rhs: f64,
    /// The row holds.
    pub pass: bool,
    /// What it rests on.
    pub assumption: String,
}

/// A design: the controller table, the certificate and what it would take to get one.
#[derive(Clone, Debug)]
pub struct Design {
    /// The `[controller]` table of the law the design adopts: the funnel law, or the hardened
    /// paper law once [`Design::adopt`] has seen only it keep the bound in the verification.
    pub controller: Table,
    /// Which contender `controller` is: `"designed"` (the funnel law) or `"hardened"`.
    pub adopted: &'static str,
    /// The `[controller]` table of the LADRC designed from the same statement.
    pub ladrc: Table,
    /// The `[controller]` table of the hardened paper law (kind `ppsmc_hardened`) with its plant
    /// bounds derived from the same statement (`docs/design.md` §3.5).
    pub hardened: Table,
    /// The prescribed funnel (`[score] funnel`, Table 2 by default), as a table.
    pub funnel: Table,
    /// The funnel the controller enforces (inside the prescribed one), as a table.
    pub enforced: Table,
    /// Every row of the certificate but F0 holds (no check predicts a violation).
    pub keeps: bool,
    /// The certificate as a Markdown table (the feasibility report of the designed law).
    pub certificate: String,
    /// The certificate's rows.
    pub rows: Vec<CertificateRow>,
    /// The binding row: the most violated one, or the tightest.
    pub binding: Option<CertificateRow>,
    /// What would make every row hold, when one fails.
    pub purchases: Vec<Purchase>,
    /// The tightest funnel the rule keeps, as a factor on `ε` (`None`: not searched, or not
    /// even the prescribed one).
    pub tightest: Option<f64>,
    /// Why each gain is what it is.
    pub why: Vec<String>,
    /// How each bound was computed.
    pub how: Vec<String>,
    /// The statement as resolved (key = value, defaults marked).
    pub statement: Vec<String>,
    /// Warnings about the file.
    pub warnings: Vec<String>,
    /// Where the reference leaves the operating box: `joint (1-based), time, what`.
    pub outside: Vec<(usize, f64, String)>,
    /// The file's document with the designed controller (and its funnel) in place.
    pub document: Table,
    /// The verification sweep's document.
    pub sweep: Table,
}

/// Designs the controller of a scenario file from its `[design]` statement (`docs/design.md`).
///
/// Plants: the paper's two-link arm, URDF chains (1–7 joints), and dual-motor joints on either
/// (the same law on both motor groups, the file's anti-backlash strategy; `docs/design.md` §2.1).
///
/// ```
/// use ppsmc_sim::design::{DesignOptions, design};
/// use ppsmc_sim::scenario::Scenario;
///
/// // The paper's arm with a stated payload range; no search for purchases (faster).
/// let s = Scenario::from_toml_str("[sim]\nduration = 2.0\n[design]\npayload_mass = [0.0, 0.5]\n")?;
/// let d = design(&s, &DesignOptions { search: false })?;
/// assert_eq!(d.controller["kind"].as_str(), Some("funnel_rd2"));
/// // Every gain is derived: here the acceleration limit is half of F0's a_max per joint.
/// let limit = d.controller["funnel_rd2"]["accel_limit"].as_array().unwrap();
/// assert!(limit.iter().all(|v| v.as_float().unwrap() > 0.0));
/// // The certificate names the rows that fail and the one that binds.
/// assert_eq!(d.keeps, d.rows.iter().all(|r| r.pass));
/// # Ok::<(), ppsmc_sim::scenario::ScenarioError>(())
/// ```
pub fn design(s: &Scenario, opts: &DesignOptions) -> Result<Design, ScenarioError> {
    struct V<'s>(&'s Scenario, DesignOptions);
    impl<'a, 's> Visitor<SpecRefs<'a>> for V<'s> {
        type Output = Result<Design, ScenarioError>;
        fn visit<const N: usize>(self, spec: &'a Spec<N>) -> Self::Output
        where
            Count<N>: Counted<N>,
        {
            match &spec.plant {
                PlantN::Rigid(Rigid::TwoLinkArm(_)) => {
                    let s2 = self.0.spec::<2>().ok_or_else(|| ScenarioError::invalid("plant", "expected 2 joints"))?;
                    let c = case::two_link(self.0, s2)?;
                    design_n::<2>(self.0, s2, c, &self.1)
                }
                #[cfg(feature = "urdf")]
                PlantN::Rigid(Rigid::Urdf(_)) => {
                    let c = case::chain::<N>(self.0, spec)?;
                    design_n::<N>(self.0, spec, c, &self.1)
                }
                PlantN::DualMotor { load, .. } => {
                    let rigid = case::load_scenario(self.0, spec)?;
                    match load {
                        Rigid::TwoLinkArm(_) => {
                            let s2 = self
                                .0
                                .spec::<2>()
                                .ok_or_else(|| ScenarioError::invalid("plant", "expected 2 joints"))?;
                            let r2 = rigid
                                .spec::<2>()
                                .ok_or_else(|| ScenarioError::invalid("plant", "expected 2 joints"))?;
                            let c = case::dual_motor::<2>(s2, case::two_link(&rigid, r2)?)?;
                            design_n::<2>(self.0, s2, c, &self.1)
                        }
                        #[cfg(feature = "urdf")]
                        Rigid::Urdf(_) => {
                            let r = rigid
                                .spec::<N>()
                                .ok_or_else(|| ScenarioError::invalid("plant.load", "internal: joint count"))?;
                            let c = case::dual_motor::<N>(spec, case::chain::<N>(&rigid, r)?)?;
                            design_n::<N>(self.0, spec, c, &self.1)
                        }
                        _ => Err(ScenarioError::invalid(
                            "plant.load.kind",
                            "`ppsmc design` covers dual-motor joints on a `two_link_arm` or `urdf` load",
                        )),
                    }
                }
                _ => Err(ScenarioError::invalid("plant.kind", "`ppsmc design` covers two_link_arm and urdf plants")),
            }
        }
    }
    s.typed().visit(V(s, *opts))
}

/// The design rule and the certificate at one drive and funnel.
fn certify<const N: usize>(
    case: &Case<N>,
    drive: Drive<f64, N>,
    funnel: PpfParams<f64, N>,
) -> (rule::Choice<N>, FeasibilityReport<N>) {
    let z = [0.0; N];
    let first = report(&case.inputs(drive, funnel, ObserverBounds { error: z, rate: None, bandwidth: None }));
    let choice =
        rule::choose(&first.derived, &case.statement, &drive, &funnel, (case.initial_error, case.initial_error_rate));
    let obs = ObserverBounds { error: choice.push, rate: None, bandwidth: Some(choice.omega_o) };
    let mut inp = case.inputs(drive, funnel, obs);
    inp.laws = Laws { funnel: Some(choice.params), ..Laws::default() };
    (choice, report(&inp))
}

/// The largest rate the funnel may close at that the reference leaves torque for
/// (`docs/design.md` §3.1).
pub const RATE_CAP: f64 = 4.0;

/// The funnel the controller enforces: the prescribed one with its rate `a` raised as far as
/// the torque left along the reference allows the start transient (`A_req ∝ a²` against the
/// push-back along `q_d`), at most ×[`RATE_CAP`]. `ε ρ_{a'}(t) ≤ ε ρ_a(t)` for `a' ≥ a` (same `μ0`,
/// `μ`, `ε`): keeping it keeps the prescribed funnel.
fn enforced_funnel<const N: usize>(
    case: &Case<N>,
    drive: Drive<f64, N>,
    prescribed: PpfParams<f64, N>,
) -> (PpfParams<f64, N>, String) {
    let z = [0.0; N];
    let r = report(&case.inputs(drive, prescribed, ObserverBounds { error: z, rate: None, bandwidth: None }));
    let d = &r.derived;
    let mut k = RATE_CAP;
    for i in 0..N {
        let room = if d.push_back[i][1].is_finite() { d.push_back[i][1] } else { d.push_back[i][0] };
        let need = d.demand[i];
        let ki = if need > 0.0 && room.is_finite() { (room / need).max(0.0).sqrt() } else { RATE_CAP };
        k = k.min(ki);
    }
    if k > 1.0 {
        let f = PpfParams { a: prescribed.a * k, ..prescribed };
        let note = format!(
            "enforced funnel: the prescribed one with a = {:.4} instead of {} (×{k:.3}: the start transient A_req ∝ a²              fits the torque margin A_pb left along the reference; at most ×{RATE_CAP}); inside the prescribed one at every t",
            f.a, prescribed.a
        );
        (f, note)
    } else {
        (
            prescribed,
            format!(
                "enforced funnel: the prescribed one (no torque margin along the reference for a faster start: ×{k:.3})"
            ),
        )
    }
}

/// The smallest factor `k ∈ [lo, hi]` at which `ok(k)` holds, by geometric bisection (assumes
/// `ok` is monotone; `None` if `ok(hi)` fails, `lo` if `ok(lo)` holds).
fn smallest(lo: f64, hi: f64, ok: impl Fn(f64) -> bool) -> Option<f64> {
    if !ok(hi) {
        return None;
    }
    if ok(lo) {
        return Some(lo);
    }
    let (mut lo, mut up) = (lo, hi);
    for _ in 0..30 {
        let mid = (lo * up).sqrt();
        if ok(mid) {
            up = mid;
        } else {
            lo = mid;
        }
    }
    Some(up)
}

fn rows_of<const N: usize>(r: &FeasibilityReport<N>) -> Vec<CertificateRow> {
    r.rows
        .iter()
        .filter(|row| row.check != "F0")
        .map(|row| CertificateRow {
            check: row.check.to_string(),
            what: row.what.clone(),
            joint: row.joint.map(|j| j + 1),
            lhs: row.lhs,
            rhs: row.rhs,
            pass: row.pass,
            assumption: row.assumption.to_string(),
        })
        .collect()
}

fn value<T: serde::Serialize>(x: &T, what: &str) -> Result<Value, ScenarioError> {
    Value::try_from(x).map_err(|e| ScenarioError::invalid(what, format!("internal: {e}")))
}

fn design_n<const N: usize>(
    s: &Scenario,
    spec: &Spec<N>,
    case: Case<N>,
    opts: &DesignOptions,
) -> Result<Design, ScenarioError>
where
    Count<N>: Counted<N>,
{
    let drive = spec.drive();
    let prescribed = spec.score.funnel.unwrap_or_default();
    let (funnel, rate_note) = enforced_funnel(&case, drive, prescribed);
    let (choice, rep) = certify(&case, drive, funnel);
    let keeps = rep.practical();
    let mut purchases = Vec::new();
    let mut tightest = None;
    if opts.search {
        let holds = |d: Drive<f64, N>, f: PpfParams<f64, N>| certify(&case, d, f).1.practical();
        if let (false, Some(b)) = (keeps, rep.binding()) {
            // What makes the binding row hold, one knob at a time (the others as stated).
            let key = (b.check, b.what.clone(), b.joint);
            let row_holds = |d: Drive<f64, N>, f: PpfParams<f64, N>| {
                let r = certify(&case, d, f).1;
                r.rows.iter().filter(|x| (x.check, x.what.clone(), x.joint) == key).all(|x| x.pass)
            };
            let rate = smallest(1.0, 1000.0, |k| row_holds(Drive { ts: drive.ts / k, ..drive }, funnel));
            purchases.push(Purchase {
                knob: "loop rate",
                factor: rate,
                value: rate.map_or("not within ×1000".into(), |k| {
                    format!("{:.4} kHz (Ts = {:.4e} s)", k / drive.ts / 1e3, drive.ts / k)
                }),
            });
            let torque = smallest(1.0, 1000.0, |k| {
                row_holds(Drive { torque_limit: drive.torque_limit.map(|t| t * k), ..drive }, funnel)
            });
            purchases.push(Purchase {
                knob: "torque limit",
                factor: torque,
                value: torque.map_or("not within ×1000".into(), |k| {
                    format!("{:?} N·m", drive.torque_limit.map(|t| (t * k * 1e3).round() / 1e3))
                }),
            });
            let width = smallest(1.0, 1000.0, |k| {
                row_holds(drive, PpfParams { epsilon: funnel.epsilon.map(|e| e * k), ..funnel })
            });
            purchases.push(Purchase {
                knob: "funnel width",
                factor: width,
                value: width.map_or("not within ×1000".into(), |k| {
                    format!("ε = {:?}", funnel.epsilon.map(|e| (e * k * 1e6).round() / 1e6))
                }),
            });
        } else {
            // The tightest funnel: the smallest factor on ε at which every row still holds.
            tightest =
                smallest(0.01, 1.0, |k| holds(drive, PpfParams { epsilon: funnel.epsilon.map(|e| e * k), ..funnel }));
        }
    }
    // The tables.
    let mut law = match value(&choice.params, "controller.funnel_rd2")? {
        Value::Table(t) => t,
        _ => Table::new(),
    };
    if let Some(v) = law.remove("velocity") {
        law.insert("derivative".into(), v);
    }
    law.remove("kappa");
    law.remove("theta");
    let table_of = |f: &PpfParams<f64, N>| -> Result<Table, ScenarioError> {
        match value(f, "score.funnel")? {
            Value::Table(t) => Ok(t),
            _ => Ok(Table::new()),
        }
    };
    let funnel_t = table_of(&funnel)?;
    let prescribed_t = table_of(&prescribed)?;
    let mut why = choice.why;
    // Dual-motor joints: the same law on both motor groups, with the file's anti-backlash strategy.
    let wrap = |c: Table| match &case.anti_backlash {
        None => c,
        Some(ab) => {
            let mut d = Table::new();
            d.insert("kind".into(), "dual_motor".into());
            if let Some(Value::String(k)) = c.get("kind") {
                d.insert("label".into(), Value::String(k.clone()));
            }
            d.insert("primary".into(), Value::Table(c.clone()));
            d.insert("auxiliary".into(), Value::Table(c));
            d.insert("anti_backlash".into(), Value::Table(ab.clone()));
            d
        }
    };
    let table = |law: Table| {
        let mut c = Table::new();
        c.insert("kind".into(), "funnel_rd2".into());
        c.insert("model".into(), Value::Table(case.model.clone()));
        c.insert("funnel".into(), Value::Table(funnel_t.clone()));
        c.insert("funnel_rd2".into(), Value::Table(law));
        wrap(c)
    };
    // The velocity source: the ESO, unless the nominal run says the measured (or differenced)
    // velocity keeps the funnel where the ESO does not (docs/design.md §3.4).
    let mut measured = law.clone();
    measured.insert("derivative".into(), "measured".into());
    let nominal = |c: &Table| -> Result<(bool, f64), ScenarioError> {
        let r = s.replacing("controller", Value::Table(c.clone()))?.run()?;
        let ratio = r.metrics.max_bound_ratio.iter().copied().fold(0.0, f64::max);
        Ok((r.metrics.diverged, if ratio.is_finite() { ratio } else { f64::INFINITY }))
    };
    let eso = nominal(&table(law.clone()))?;
    let controller = if eso.0 || eso.1 >= 1.0 {
        let m = nominal(&table(measured.clone()))?;
        let pick = !m.0 && m.1 < eso.1;
        why.push(format!(
            "velocity source: nominal run with the ESO {} (max |e|/ερ = {:.3}), with the measured velocity {} ({:.3}): {}",
            if eso.0 { "diverged" } else { "completed" },
            eso.1,
            if m.0 { "diverged" } else { "completed" },
            m.1,
            if pick { "measured" } else { "ESO" }
        ));
        if pick { table(measured) } else { table(law) }
    } else {
        why.push(format!("velocity source: the ESO (nominal run: max |e|/ερ = {:.3})", eso.1));
        table(law)
    };
    let mut ladrc = Table::new();
    ladrc.insert("kind".into(), "ladrc".into());
    ladrc.insert("model".into(), Value::Table(case.model.clone()));
    ladrc.insert("ladrc".into(), value(&choice.ladrc, "controller.ladrc")?);
    let ladrc = wrap(ladrc);
    let hardened = hardened::table(&case, &rep.derived, &prescribed_t)?;
    if let Some(Value::Table(h)) = hardened.get("ppsmc_hardened") {
        why.push(format!(
            "hardened paper law (contender `hardened`): its stated bounds from the case (§3.5): {}",
            toml::to_string(h.get("bounds").unwrap_or(&Value::Table(Table::new())))
                .unwrap_or_default()
                .lines()
                .collect::<Vec<_>>()
                .join("; ")
        ));
    }
    let hardened = wrap(hardened);
    if case.anti_backlash.is_some() {
        // Dual-motor joints: what the anti-backlash strategy achieves with each law, nominal run.
        for (name, c) in [("designed", &controller), ("ladrc", &ladrc), ("hardened", &hardened)] {
            let r = s.replacing("controller", Value::Table(c.clone()))?.run()?;
            let g = |k: &str| -> String {
                match r.record.extra.get(k).and_then(|v| v.as_array()) {
                    Some(a) => a
                        .iter()
                        .map(|x| x.as_f64().map_or("—".into(), |x| format!("{x:.3}")))
                        .collect::<Vec<_>>()
                        .join(" / "),
                    None => "—".into(),
                }
            };
            why.push(format!(
                "dual-motor joints, nominal run of `{name}`: flank contact {}, preload mean {} N·m (target {}), \
                 max |e|/ερ {:.3}{}",
                g("flank_contact_fraction"),
                g("preload_mean"),
                g("preload_target"),
                r.metrics.max_bound_ratio.iter().copied().fold(0.0, f64::max),
                if r.metrics.diverged { ", diverged" } else { "" }
            ));
        }
    }
    let mut document = s.document().clone();
    document.insert("controller".into(), Value::Table(controller.clone()));
    // The runs are scored against the prescribed funnel, whatever the controller enforces.
    let mut score = match document.get("score") {
        Some(Value::Table(t)) => t.clone(),
        _ => Table::new(),
    };
    score.insert("funnel".into(), Value::Table(prescribed_t.clone()));
    document.insert("score".into(), Value::Table(score));
    why.insert(0, rate_note);
    let base = spec_base(spec);
    if let (Some(b), Some(Value::Table(p))) = (&base, document.get_mut("plant")) {
        absolutise(p, b);
    }
    let st = &case.statement;
    let sweep = verify::sweep_document(
        spec,
        &case,
        &document,
        &[("designed", &controller), ("ladrc", &ladrc), ("hardened", &hardened)],
    )?;
    let statement = statement_lines(st);
    let binding = rep
        .binding()
        .map(|b| rows_of(&FeasibilityReport { rows: vec![b.clone()], derived: rep.derived.clone() }).pop());
    Ok(Design {
        controller,
        adopted: "designed",
        ladrc,
        hardened,
        funnel: prescribed_t,
        enforced: funnel_t,
        keeps,
        certificate: rep.to_string(),
        rows: rows_of(&rep),
        binding: binding.flatten(),
        purchases,
        tightest,
        why,
        how: case.how.clone(),
        statement,
        warnings: case.warnings.clone(),
        outside: case.outside.iter().map(|(j, t, w)| (j + 1, *t, w.clone())).collect(),
        document,
        sweep,
    })
}

fn spec_base<const N: usize>(spec: &Spec<N>) -> Option<std::path::PathBuf> {
    std::fs::canonicalize(&spec.context.base_dir).ok()
}

/// Makes `urdf = "…"` (here and in `load`) absolute, so the written file runs from anywhere.
fn absolutise(plant: &mut Table, base: &std::path::Path) {
    if let Some(Value::String(u)) = plant.get("urdf") {
        let p = base.join(u);
        plant.insert("urdf".into(), Value::String(p.to_string_lossy().into_owned()));
    }
    if let Some(Value::Table(l)) = plant.get_mut("load") {
        absolutise(l, base);
    }
}

fn statement_lines<const N: usize>(st: &statement::Statement<N>) -> Vec<String> {
    let mark = |k: &str| if st.stated.iter().any(|s| s == k) { "" } else { "  (default)" };
    let r = |x: &[f64]| x.iter().map(|v| format!("{v:.4}")).collect::<Vec<_>>().join(", ");
    vec![
        format!("mass_scale = [{}]{}", r(&st.mass_scale), mark("mass_scale")),
        format!("inertia_scale = [{}]{}", r(&st.inertia_scale), mark("inertia_scale")),
        format!("armature_scale = [{}]{}", r(&st.armature_scale), mark("armature_scale")),
        format!("payload_mass = [{}] kg{}", r(&st.payload_mass), mark("payload_mass")),
        format!("payload_com = [{}]–[{}] m{}", r(&st.payload_com[0]), r(&st.payload_com[1]), mark("payload_com")),
        format!("coulomb = [{}] N·m{}", r(&st.coulomb), mark("coulomb")),
        format!("viscous = [{}] N·m·s/rad{}", r(&st.viscous), mark("viscous")),
        format!("disturbance = [{}] N·m{}", r(&st.disturbance), mark("disturbance")),
        format!("lower = [{}] rad{}", r(&st.lower), mark("lower")),
        format!("upper = [{}] rad{}", r(&st.upper), mark("upper")),
        format!("velocity = [{}] rad/s{}", r(&st.velocity), mark("velocity")),
        format!(
            "sensors: resolution = {:.3e} rad, noise = {:.3e} rad, delay = {} samples, loss = {}{}",
            st.sensors.resolution,
            st.sensors.noise,
            st.sensors.delay,
            st.sensors.loss,
            mark("sensors")
        ),
        format!("roughness = {} N·m per sample{}", st.roughness, mark("roughness")),
        format!("verification: runs = {}, seed = {}, plant_dt = {:.3e} s", st.runs, st.seed, st.plant_dt),
    ]
}

impl Design {
    /// The file with the designed controller, as TOML.
    pub fn scenario_toml(&self) -> Result<String, ScenarioError> {
        toml::to_string(&self.document).map_err(|e| ScenarioError::invalid("design", format!("internal: {e}")))
    }

    /// The file with the hardened paper law as its controller, as TOML.
    ///
    /// ```
    /// # use ppsmc_sim::design::{DesignOptions, design};
    /// # use ppsmc_sim::scenario::Scenario;
    /// let s = Scenario::from_toml_str("[sim]\nduration = 1.0\n")?;
    /// let text = design(&s, &DesignOptions { search: false })?.hardened_toml()?;
    /// let h = Scenario::from_toml_str(&text)?; // runs as written: its bounds are in the file
    /// assert_eq!(h.label(), "ppsmc_hardened");
    /// assert!(!h.run()?.metrics.diverged);
    /// # Ok::<(), ppsmc_sim::scenario::ScenarioError>(())
    /// ```
    pub fn hardened_toml(&self) -> Result<String, ScenarioError> {
        let mut doc = self.document.clone();
        doc.insert("controller".into(), Value::Table(self.hardened.clone()));
        toml::to_string(&doc).map_err(|e| ScenarioError::invalid("design", format!("internal: {e}")))
    }

    /// The verification sweep, as TOML (`ppsmc sweep` runs it).
    pub fn sweep_toml(&self) -> Result<String, ScenarioError> {
        toml::to_string(&self.sweep).map_err(|e| ScenarioError::invalid("design", format!("internal: {e}")))
    }

    /// Adopts the law the verification confirms (`docs/design.md` §3.6): the funnel law if it
    /// keeps the bound ([`Verification::kept`]); else the hardened paper law if that one does
    /// (the designed file then has it as its controller, and `why` says so); else the funnel law
    /// stays, unconfirmed. Returns the adopted contender's name.
    ///
    /// ```
    /// # use ppsmc_sim::design::{DesignOptions, design};
    /// # use ppsmc_sim::scenario::Scenario;
    /// let s = Scenario::from_toml_str("[sim]\nduration = 1.0\n")?;
    /// let mut d = design(&s, &DesignOptions { search: false })?;
    /// let v = d.verify(Some(2))?;
    /// assert_eq!(d.adopt(&v), "designed"); // the funnel law keeps the bound on the paper's arm
    /// # Ok::<(), ppsmc_sim::scenario::ScenarioError>(())
    /// ```
    pub fn adopt(&mut self, v: &Verification) -> &'static str {
        let rate = |n: &str| v.controllers.iter().find(|c| c.controller == n).map(|c| c.violation_rate);
        if v.kept("designed") != Some(false) || v.kept("hardened") != Some(true) {
            return self.adopted;
        }
        self.why.push(format!(
            "adopted: the hardened paper law. In the verification the funnel law left the funnel in {:.1} % of the runs \
             (or diverged), the hardened paper law in {:.1} % and diverged in none",
            100.0 * rate("designed").unwrap_or(f64::NAN),
            100.0 * rate("hardened").unwrap_or(f64::NAN)
        ));
        self.controller = self.hardened.clone();
        self.document.insert("controller".into(), Value::Table(self.hardened.clone()));
        self.adopted = "hardened";
        self.adopted
    }

    /// Runs the verification Monte Carlo (`runs`: the statement's unless given): the designed
    /// law first, then the LADRC, then the hardened paper law.
    ///
    /// ```
    /// # use ppsmc_sim::design::{DesignOptions, design};
    /// # use ppsmc_sim::scenario::Scenario;
    /// let s = Scenario::from_toml_str("[sim]\nduration = 1.0\n")?;
    /// let v = design(&s, &DesignOptions { search: false })?.verify(Some(2))?;
    /// assert_eq!(v.controllers[0].controller, "designed");
    /// assert_eq!(v.controllers[1].controller, "ladrc");
    /// assert_eq!(v.controllers[2].controller, "hardened");
    /// # Ok::<(), ppsmc_sim::scenario::ScenarioError>(())
    /// ```
    pub fn verify(&self, runs: Option<usize>) -> Result<Verification, ScenarioError> {
        verify::run(&self.sweep, runs)
    }
}

impl fmt::Display for Design {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "## Statement\n")?;
        for l in &self.statement {
            writeln!(f, "- {l}")?;
        }
        for w in &self.warnings {
            writeln!(f, "- warning: {w}")?;
        }
        for (j, t, w) in &self.outside {
            writeln!(f, "- **the reference leaves the operating box**: joint {j} at t = {t:.4} s: {w}")?;
        }
        writeln!(f, "\n## How the bounds were computed\n")?;
        for l in &self.how {
            writeln!(f, "- {l}")?;
        }
        writeln!(f, "\n## Choices\n")?;
        for l in &self.why {
            writeln!(f, "- {l}")?;
        }
        writeln!(f, "\n## Certificate (the feasibility report of the designed law)\n")?;
        writeln!(f, "{}", self.certificate)?;
        if self.keeps {
            writeln!(f, "The design keeps the prescribed funnel: every row holds.")?;
            if let Some(k) = self.tightest {
                writeln!(f, "Tightest funnel every row still holds for: ε × {k:.4}.")?;
            }
        } else {
            let b = self.binding.as_ref();
            writeln!(
                f,
                "No guarantee: {} fails (binding: {} {}, joint {}).",
                self.rows.iter().filter(|r| !r.pass).count(),
                b.map_or("—", |b| b.check.as_str()),
                b.map_or("", |b| b.what.as_str()),
                b.and_then(|b| b.joint).map_or("—".into(), |j| j.to_string())
            )?;
            for p in &self.purchases {
                writeln!(
                    f,
                    "- what would make the binding row hold: {} × {}: {}",
                    p.knob,
                    p.factor.map_or("—".into(), |k| format!("{k:.4}")),
                    p.value
                )?;
            }
        }
        Ok(())
    }
}

//! The verification Monte Carlo of a design (`docs/design.md` §5): the stated family and
//! faults drawn per run (seeded), the designed funnel law next to the LADRC designed from the
//! same statement.

use super::case::Case;
use crate::scenario::{PlantN, Rigid, ScenarioError, Spec};
use crate::sweep::Sweep;
use crate::sweep::summary::Summary;
use core::fmt;
use toml::{Table, Value};

/// What the verification measured, per contender.
#[derive(Clone, Debug)]
pub struct Verification {
    /// The designed law first, then the LADRC, then the hardened paper law.
    pub controllers: Vec<Summary>,
    /// Runs per contender.
    pub runs: usize,
}

fn uniform(lo: f64, hi: f64, paths: &[&str], scale: bool) -> Value {
    let mut t = Table::new();
    t.insert("uniform".into(), Value::Array(vec![Value::Float(lo), Value::Float(hi)]));
    t.insert("paths".into(), Value::Array(paths.iter().map(|p| Value::String((*p).into())).collect()));
    if scale {
        t.insert("op".into(), "scale".into());
    }
    Value::Table(t)
}

fn floats(x: &[f64]) -> Value {
    Value::Array(x.iter().map(|v| Value::Float(*v)).collect())
}

/// The share of each stated bound the draws start from (they end at the bound).
pub const DRAW_FLOOR: f64 = 1.0 / 3.0;

/// The sweep document: the designed file with the family written out at its bounds, the
/// draws over it, the faults, and the contenders.
pub(crate) fn sweep_document<const N: usize>(
    spec: &Spec<N>,
    case: &Case<N>,
    document: &Table,
    contenders: &[(&str, &Table)],
) -> Result<Table, ScenarioError> {
    let st = &case.statement;
    let mut doc = document.clone();
    doc.remove("design");
    let mut params = Table::new();
    // The rigid plant the family is drawn over: `[plant]`, or the load of dual-motor joints.
    let (rigid, at) = match &spec.plant {
        PlantN::Rigid(r) => (r, "plant"),
        PlantN::DualMotor { load, .. } => (load, "plant.load"),
    };
    let outer = match doc.get("plant") {
        Some(Value::Table(t)) => t.clone(),
        _ => Table::new(),
    };
    let mut plant = if at == "plant" {
        outer.clone()
    } else {
        match outer.get("load") {
            Some(Value::Table(t)) => t.clone(),
            _ => Table::new(),
        }
    };
    let path = |p: &str| format!("{at}.{p}");
    // Friction: the file's shape scaled to the stated bound (none: Coulomb = stiction), drawn
    // from DRAW_FLOOR of it to it.
    let mut fr = Vec::new();
    let file_friction: Option<Vec<Table>> = match plant.get("friction") {
        Some(Value::Array(a)) => a.iter().map(|v| v.as_table().cloned()).collect(),
        _ => None,
    };
    for i in 0..N {
        let mut t = Table::new();
        let (c, s, v) = match &file_friction {
            Some(f) if f.len() == N => {
                let g = |k: &str| f[i].get(k).and_then(|x| x.as_float().or(x.as_integer().map(|n| n as f64)));
                let (c, s, v) =
                    (g("coulomb").unwrap_or(0.0), g("stiction").unwrap_or(0.0), g("viscous").unwrap_or(0.0));
                if let Some(Value::Float(vs)) = f[i].get("stribeck_velocity") {
                    t.insert("stribeck_velocity".into(), Value::Float(*vs));
                }
                let top = c.max(s);
                if top > 0.0 {
                    (c * st.coulomb[i] / top, s * st.coulomb[i] / top, st.viscous[i])
                } else {
                    (st.coulomb[i], st.coulomb[i], v.max(st.viscous[i]))
                }
            }
            _ => (st.coulomb[i], st.coulomb[i], st.viscous[i]),
        };
        t.insert("coulomb".into(), Value::Float(c));
        t.insert("stiction".into(), Value::Float(s));
        t.insert("viscous".into(), Value::Float(v));
        fr.push(Value::Table(t));
    }
    plant.insert("friction".into(), Value::Array(fr));
    params.insert(
        "friction_scale".into(),
        uniform(
            DRAW_FLOOR,
            1.0,
            &[&path("friction[*].coulomb"), &path("friction[*].stiction"), &path("friction[*].viscous")],
            true,
        ),
    );
    match rigid {
        Rigid::TwoLinkArm(arm) => {
            let ie = |s: f64| (1.0 + arm.inertia_error) * s - 1.0;
            params.insert(
                "inertia_error".into(),
                uniform(ie(st.inertia_scale[0]), ie(st.inertia_scale[1]), &[&path("inertia_error")], false),
            );
            let mut p = Table::new();
            p.insert("link".into(), Value::Integer(2));
            p.insert("mass".into(), Value::Float(0.0));
            plant.insert("payload".into(), Value::Table(p));
        }
        _ => {
            plant.insert("mass_scale".into(), Value::Float(1.0));
            plant.insert("inertia_scale".into(), Value::Float(1.0));
            params.insert(
                "mass_scale".into(),
                uniform(st.mass_scale[0], st.mass_scale[1], &[&path("mass_scale")], false),
            );
            params.insert(
                "inertia_scale".into(),
                uniform(st.inertia_scale[0], st.inertia_scale[1], &[&path("inertia_scale")], false),
            );
            if plant.contains_key("armature") {
                params.insert(
                    "armature_scale".into(),
                    uniform(st.armature_scale[0], st.armature_scale[1], &[&path("armature[*]")], true),
                );
            }
            let mut p = match plant.get("payload") {
                Some(Value::Table(t)) => t.clone(),
                _ => Table::new(),
            };
            let c = st.payload_com;
            // A URDF payload has a mass > 0: the draws start at a microgram.
            p.insert("mass".into(), Value::Float(st.payload_mass[0].max(1e-9)));
            p.insert(
                "com".into(),
                floats(&[0.5 * (c[0][0] + c[1][0]), 0.5 * (c[0][1] + c[1][1]), 0.5 * (c[0][2] + c[1][2])]),
            );
            plant.insert("payload".into(), Value::Table(p));
        }
    }
    let lowest = if matches!(rigid, Rigid::TwoLinkArm(_)) { 0.0 } else { 1e-9 };
    if st.payload_mass[1] > lowest {
        params.insert(
            "payload".into(),
            uniform(st.payload_mass[0].max(lowest), st.payload_mass[1], &[&path("payload.mass")], false),
        );
    }
    if at == "plant" {
        doc.insert("plant".into(), Value::Table(plant));
    } else {
        let mut o = outer;
        o.insert("load".into(), Value::Table(plant));
        doc.insert("plant".into(), Value::Table(o));
    }
    // Disturbance: the file's signals scaled to the stated bound per joint; a joint without one
    // gets a sinusoid and a pulse (half the bound each).
    let mut signals = Vec::new();
    let mut scale = Vec::new();
    for i in 0..N {
        let s = &spec.disturbance[i];
        let m = super::case::signal_max(spec, s);
        if m > 0.0 {
            signals.push(Value::try_from(s).map_err(|e| ScenarioError::invalid("disturbance", e.to_string()))?);
            scale.push(st.disturbance[i] / m);
        } else {
            let mut t = Table::new();
            let mut h = Table::new();
            h.insert("amplitude".into(), Value::Float(0.5));
            h.insert("omega".into(), Value::Float(2.0));
            t.insert("sin".into(), Value::Array(vec![Value::Table(h)]));
            let mut p = Table::new();
            p.insert("start".into(), Value::Float(1.0));
            p.insert("end".into(), Value::Float(1.2));
            p.insert("value".into(), Value::Float(0.5));
            t.insert("pulses".into(), Value::Array(vec![Value::Table(p)]));
            signals.push(Value::Table(t));
            scale.push(st.disturbance[i]);
        }
    }
    doc.insert("disturbance".into(), Value::Array(signals));
    doc.insert("disturbance_scale".into(), floats(&scale));
    params.insert("disturbance_scale".into(), uniform(DRAW_FLOOR, 1.0, &["disturbance_scale[*]"], true));
    // Faults: the file's, else the stated sensors; the noise drawn up to the stated σ.
    let mut faults = match doc.get("faults") {
        Some(Value::Table(t)) => t.clone(),
        _ => {
            let mut t = Table::new();
            let s = st.sensors;
            if s.resolution > 0.0 {
                t.insert("counts_per_rev".into(), Value::Float(core::f64::consts::TAU / s.resolution));
            }
            t.insert("delay".into(), Value::Integer(s.delay as i64));
            t.insert("loss_probability".into(), Value::Float(s.loss));
            t
        }
    };
    faults.insert("noise_q".into(), Value::Float(0.0));
    doc.insert("faults".into(), Value::Table(faults));
    params.insert("faults.noise_q".into(), uniform(0.0, st.sensors.noise, &["faults.noise_q"], false));
    let mut sim = match doc.get("sim") {
        Some(Value::Table(t)) => t.clone(),
        _ => Table::new(),
    };
    sim.insert("plant_dt".into(), Value::Float(st.plant_dt));
    doc.insert("sim".into(), Value::Table(sim));
    let contender = |name: &str, c: &Table| {
        let mut t = Table::new();
        t.insert("name".into(), name.into());
        t.insert("controller".into(), Value::Table(c.clone()));
        Value::Table(t)
    };
    let mut sweep = Table::new();
    sweep.insert("runs".into(), Value::Integer(st.runs as i64));
    sweep.insert("seed".into(), Value::Integer(st.seed as i64));
    sweep.insert("params".into(), Value::Table(params));
    sweep.insert("contender".into(), Value::Array(contenders.iter().map(|(n, c)| contender(n, c)).collect()));
    doc.insert("sweep".into(), Value::Table(sweep));
    Ok(doc)
}

/// The most runs a verified law may leave the funnel in, as a share (`docs/design.md` §5).
pub const ACCEPTED_VIOLATION_RATE: f64 = 0.01;

impl Verification {
    /// Whether contender `name` kept the bound: at most [`ACCEPTED_VIOLATION_RATE`] of its runs
    /// left the funnel, and none diverged, was refused or panicked (`None`: no such contender).
    ///
    /// ```
    /// # use ppsmc_sim::design::{DesignOptions, design};
    /// # use ppsmc_sim::scenario::Scenario;
    /// let s = Scenario::from_toml_str("[sim]\nduration = 1.0\n")?;
    /// let mut v = design(&s, &DesignOptions { search: false })?.verify(Some(2))?;
    /// assert_eq!(v.kept("designed"), Some(true));
    /// v.controllers[0].diverged = 1; // one diverged run is enough to fail
    /// assert_eq!(v.kept("designed"), Some(false));
    /// assert_eq!(v.kept("no such contender"), None);
    /// # Ok::<(), ppsmc_sim::scenario::ScenarioError>(())
    /// ```
    pub fn kept(&self, name: &str) -> Option<bool> {
        self.controllers.iter().find(|c| c.controller == name).map(|c| {
            c.violation_rate <= ACCEPTED_VIOLATION_RATE && c.diverged == 0 && c.refused == 0 && c.panicked == 0
        })
    }
}

/// Runs the verification sweep.
pub(crate) fn run(sweep: &Table, runs: Option<usize>) -> Result<Verification, ScenarioError> {
    let mut doc = sweep.clone();
    if let (Some(r), Some(Value::Table(s))) = (runs, doc.get_mut("sweep")) {
        s.insert("runs".into(), Value::Integer(r as i64));
    }
    let text = toml::to_string(&doc).map_err(|e| ScenarioError::invalid("design", format!("internal: {e}")))?;
    let registry = crate::scenario::Registry::new();
    let sw = Sweep::from_toml_str(&text, &registry)?;
    let r = sw.run(None, false).map_err(|e| ScenarioError::invalid("design", e.to_string()))?;
    Ok(Verification { runs: sw.spec.runs, controllers: r.controllers })
}

impl fmt::Display for Verification {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "| controller | runs | violation rate | diverged | refused | RMSE p50 per joint (rad) | rms Δτ p50 per joint (N·m) |"
        )?;
        writeln!(f, "|---|---|---|---|---|---|---|")?;
        for c in &self.controllers {
            let rmse: Vec<String> = c.rmse.iter().map(|p| p.p50.map_or("—".into(), |x| format!("{x:.4}"))).collect();
            // A median over no completed run is none, not a number.
            let dt: Vec<String> = c
                .torque_rms_delta_p50
                .iter()
                .map(|x| if x.is_finite() { format!("{x:.3}") } else { "—".into() })
                .collect();
            writeln!(
                f,
                "| {} | {} | {:.4} | {} | {} | {} | {} |",
                c.controller,
                c.runs,
                c.violation_rate,
                c.diverged,
                c.refused,
                rmse.join(" / "),
                dt.join(" / ")
            )?;
        }
        Ok(())
    }
}

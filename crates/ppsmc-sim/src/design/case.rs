//! The robot a design is for, as the feasibility report needs it: the bounds of its dynamics
//! over the stated family and operating box, its reference and initial state
//! (`docs/design.md` §2). One constructor per plant kind; everything after is common.

use super::statement::{DEFAULT_SPEED, FileDefaults, Statement};
use crate::feasibility::{
    AlongReference, ConfigGrid, FeasibilityInputs, InertiaBounds, InertiaFn, InertiaUncertainty, LoadBounds,
    ObserverBounds, ReferenceBounds, TwoLinkBounds,
};
use crate::plant::friction::StribeckFriction;
use crate::scenario::{Scenario, ScenarioError, Spec};
use crate::signal::Signal;
use ppsmc::linalg::Matrix;
use ppsmc::{Drive, PpfParams};

/// A boxed inertia function.
pub(crate) type InertiaBox<const N: usize> = InertiaFn<Box<dyn Fn(&[f64; N]) -> Matrix<f64, N>>>;

/// Everything about the robot the report and the design rule read, owned.
pub(crate) struct Case<const N: usize> {
    /// The statement, resolved.
    pub statement: Statement<N>,
    /// The controller's nominal `M0(q)`.
    pub nominal: InertiaBox<N>,
    /// The `[controller.model]` table it comes from: the family's nominal member (the file's
    /// plant, with its rotor inertia).
    pub model: toml::Table,
    /// The true `M(q)` at the family's heaviest member, when known pointwise (two-link arm).
    pub truth: Option<InertiaBox<N>>,
    /// Entrywise bounds of `M`, `M⁻¹` over the family (URDF chains).
    pub inertia_bounds: Option<InertiaBounds<N>>,
    /// `[λ_lo, λ_hi]`: the range of the eigenvalues of `M0(q)⁻¹ M(q)` over the box and the
    /// family (`λ_lo ≤ 1 ≤ λ_hi`), for the hardened paper law's bounds.
    pub inertia_ratio: [f64; 2],
    pub grid: ConfigGrid<N>,
    pub reference: ReferenceBounds<N>,
    pub loads: LoadBounds<N>,
    pub along: Option<AlongReference<N>>,
    pub initial_error: [f64; N],
    pub initial_error_rate: [f64; N],
    /// How each bound was obtained, one line each (printed with the certificate).
    pub how: Vec<String>,
    /// Where the reference leaves the operating box: `(joint, time, what)`.
    pub outside: Vec<(usize, f64, String)>,
    /// Warnings about the file (placeholder efforts, missing rotor inertia).
    pub warnings: Vec<String>,
    /// Dual-motor joints: the file's `[controller.anti_backlash]` table (the designed laws run
    /// on both motor groups of a `dual_motor` controller with it); `None` for rigid joints.
    pub anti_backlash: Option<toml::Table>,
}

impl<const N: usize> Case<N> {
    /// The report's inputs at `drive` and `funnel`, with an observer.
    pub fn inputs(
        &self,
        drive: Drive<f64, N>,
        funnel: PpfParams<f64, N>,
        observer: ObserverBounds<N>,
    ) -> FeasibilityInputs<'_, N> {
        let mut inp = FeasibilityInputs::new(&self.nominal, self.grid.clone(), drive, funnel);
        if let Some(t) = &self.truth {
            inp.inertia = InertiaUncertainty::Known(t);
        }
        inp.inertia_bounds = self.inertia_bounds;
        inp.reference = self.reference;
        inp.loads = self.loads;
        inp.along_reference = self.along;
        inp.initial_error = self.initial_error;
        inp.initial_error_rate = self.initial_error_rate;
        inp.observer = observer;
        inp.encoder_resolution = self.statement.sensors.resolution;
        inp.position_noise = self.statement.sensors.noise;
        inp.delay = self.statement.sensors.delay;
        inp
    }
}

/// The reference's bounds, where it leaves the box, `e(0)` and `ė(0)`.
type ReferenceOf<const N: usize> = (ReferenceBounds<N>, Vec<(usize, f64, String)>, [f64; N], [f64; N]);

/// The reference's bounds over the run and where it leaves the box (sampled at `Ts`).
fn reference_of<const N: usize>(spec: &Spec<N>, st: &Statement<N>) -> ReferenceOf<N> {
    let ts = spec.sim.ts;
    let n = (spec.sim.duration / ts).round().max(1.0) as usize;
    let mut b = ReferenceBounds { velocity: [0.0; N], acceleration: [0.0; N], jerk: [0.0; N] };
    let mut outside = Vec::new();
    for (i, sig) in spec.reference.iter().enumerate() {
        let mut prev_a = None;
        let mut reported = [false; 3];
        for k in 0..=n {
            let t = k as f64 * ts;
            let (q, dq, ddq) = sig.eval(t);
            b.velocity[i] = b.velocity[i].max(dq.abs());
            b.acceleration[i] = b.acceleration[i].max(ddq.abs());
            if let Some(a) = prev_a {
                let j: f64 = (ddq - a) / ts;
                // A step of the reference's acceleration is not a jerk the funnel has to follow.
                if j.abs() < 1e6 {
                    b.jerk[i] = b.jerk[i].max(j.abs());
                }
            }
            prev_a = Some(ddq);
            let checks = [
                (q < st.lower[i], format!("q_d = {q:.4} rad below the lower limit {:.4} rad", st.lower[i])),
                (q > st.upper[i], format!("q_d = {q:.4} rad above the upper limit {:.4} rad", st.upper[i])),
                (
                    dq.abs() > st.velocity[i],
                    format!("|q̇_d| = {:.4} rad/s above the speed limit {:.4} rad/s", dq.abs(), st.velocity[i]),
                ),
            ];
            for (c, (bad, what)) in checks.into_iter().enumerate() {
                if bad && !reported[c] {
                    reported[c] = true;
                    outside.push((i, t, what));
                }
            }
        }
    }
    let r0: [(f64, f64, f64); N] = core::array::from_fn(|i| spec.reference[i].eval(0.0));
    let e0 = core::array::from_fn(|i| spec.initial.q[i] - r0[i].0);
    let de0 = core::array::from_fn(|i| spec.initial.dq[i] - r0[i].1);
    (b, outside, e0, de0)
}

/// `max_t |s(t)|` of a signal, sampled at `Ts` over the run.
pub(crate) fn signal_max<const N: usize>(spec: &Spec<N>, s: &Signal) -> f64 {
    let ts = spec.sim.ts;
    let n = (spec.sim.duration / ts).round().max(1.0) as usize;
    (0..=n).map(|k| s.eval(k as f64 * ts).0.abs()).fold(0.0, f64::max)
}

/// `max_t |d_i(t)|` of the file's disturbance (times its scale).
fn disturbance_max<const N: usize>(spec: &Spec<N>) -> [f64; N] {
    core::array::from_fn(|i| signal_max(spec, &spec.disturbance[i]) * spec.disturbance_scale[i].abs())
}

fn friction<const N: usize>(st: &Statement<N>) -> [StribeckFriction; N] {
    core::array::from_fn(|i| StribeckFriction {
        coulomb: st.coulomb[i],
        stiction: st.coulomb[i],
        viscous: st.viscous[i],
        ..StribeckFriction::none()
    })
}

/// The paper's two-link arm: the closed-form dynamics at the family's heaviest member (inertia
/// scale and payload at the top), on a 721-point grid of `q₂` (`q₁` does not enter `M`).
pub(crate) fn two_link(s: &Scenario, spec: &Spec<2>) -> Result<Case<2>, ScenarioError> {
    use crate::scenario::{PlantN, Rigid};
    let PlantN::Rigid(Rigid::TwoLinkArm(arm)) = &spec.plant else {
        return Err(ScenarioError::invalid("plant.kind", "internal: not the two-link arm"));
    };
    let pi = core::f64::consts::PI;
    let file = FileDefaults {
        coulomb: arm.friction.map(|f| f.coulomb.max(f.stiction)),
        viscous: arm.friction.map(|f| f.viscous),
        disturbance: disturbance_max(spec),
        lower: [-pi; 2],
        upper: [pi; 2],
        velocity: [DEFAULT_SPEED; 2],
        payload_mass_max: 1.0,
    };
    let st = Statement::resolve(s.document(), spec, &file)?;
    if st.stated.iter().any(|k| k == "mass_scale" || k == "payload_com" || k == "armature_scale") {
        return Err(ScenarioError::invalid(
            "design",
            "the two-link arm's family is `inertia_scale` (its 1 + inertia_error), `payload_mass` (on link 2), \
             friction and disturbance: `mass_scale`, `payload_com` and `armature_scale` apply to URDF chains",
        ));
    }
    // The heaviest member: inertia at the top of its scale, the heaviest payload.
    let ie = (1.0 + arm.inertia_error) * st.inertia_scale[1] - 1.0;
    let heavy = s
        .with("plant.inertia_error", ie)?
        .replacing("plant.payload", toml::Value::Table(payload_table(st.payload_mass[1])))?;
    let plant = heavy.two_link_arm().ok_or_else(|| ScenarioError::invalid("plant", "internal: two-link arm"))?;
    let (reference, outside, e0, de0) = reference_of(spec, &st);
    let b = TwoLinkBounds::of(
        &plant,
        &crate::signal::JointSignals(spec.reference.clone()),
        (spec.initial.q, spec.initial.dq),
        spec.sim.duration,
        spec.sim.ts,
        st.velocity[0].max(st.velocity[1]),
    );
    let mut loads = b.loads;
    loads.velocity_max = st.velocity;
    loads.friction = friction(&st);
    loads.disturbance = st.disturbance;
    loads.disturbance_step = st.disturbance;
    let model = model_table(None);
    let nominal = crate::scenario::build::nominal_inertia::<2>(spec, &model)?;
    // The eigenvalues of M0⁻¹M at the family's corners (M is affine in the inertia scale and the
    // payload mass, so its extreme ratios are at the corners), on the q₂ grid.
    let (mut lo, mut hi) = (1.0f64, 1.0f64);
    for scale in st.inertia_scale {
        for mass in st.payload_mass {
            let member = s
                .with("plant.inertia_error", (1.0 + arm.inertia_error) * scale - 1.0)?
                .replacing("plant.payload", toml::Value::Table(payload_table(mass)))?;
            let p = member.two_link_arm().ok_or_else(|| ScenarioError::invalid("plant", "internal: two-link arm"))?;
            for k in 0..=720 {
                let q = [0.0, -pi + k as f64 * pi / 360.0];
                if let Some([a, b]) =
                    generalized_eigenvalues(&ppsmc::model::InertiaModel::inertia(&nominal, &q), &p.true_inertia(&q))
                {
                    lo = lo.min(a);
                    hi = hi.max(b);
                }
            }
        }
    }
    let truth: InertiaBox<2> = InertiaFn(Box::new(move |q: &[f64; 2]| plant.true_inertia(q)));
    Ok(Case {
        statement: st,
        nominal,
        model,
        truth: Some(truth),
        inertia_bounds: None,
        inertia_ratio: [lo, hi],
        grid: ConfigGrid::tensor([(0.0, 0.0), (-pi, pi)], [1, 721]),
        reference,
        loads,
        along: Some(b.along_reference),
        initial_error: e0,
        initial_error_rate: de0,
        how: vec![
            "M, M⁻¹: closed form (eq 48) of the heaviest member on 721 points of q₂ ∈ [−π, π] (q₁ does not enter M)"
                .into(),
            "gravity, Coriolis: closed form at the heaviest member, |q̇| ≤ the speed limit".into(),
            "friction, disturbance: the statement's bounds".into(),
        ],
        outside,
        warnings: Vec::new(),
        anti_backlash: None,
    })
}

/// `[controller.model]`: the plant's own model, with the rotor inertia the plant states.
fn model_table(armature: Option<Vec<f64>>) -> toml::Table {
    let mut t = toml::Table::new();
    t.insert("kind".into(), "plant".into());
    if let Some(a) = armature {
        t.insert("armature".into(), toml::Value::Array(a.into_iter().map(toml::Value::Float).collect()));
    }
    t
}

fn payload_table(mass: f64) -> toml::Table {
    let mut t = toml::Table::new();
    t.insert("link".into(), toml::Value::Integer(2));
    t.insert("mass".into(), toml::Value::Float(mass));
    t
}

/// A serial chain from URDF: `ppsmc_dynamics::bounds::chain_bounds` over the stated family
/// and the operating box (`docs/chain_bounds.md`), the report's grid on Halton points.
#[cfg(feature = "urdf")]
pub(crate) fn chain<const N: usize>(s: &Scenario, spec: &Spec<N>) -> Result<Case<N>, ScenarioError>
where
    crate::scenario::Count<N>: crate::scenario::Counted<N>,
{
    use crate::scenario::build::{PLACEHOLDER_EFFORT, PLACEHOLDER_SPEED};
    use crate::scenario::{PlantN, Rigid};
    use ppsmc_dynamics::bounds::{BoundsOptions, Family, OperatingBox, chain_bounds, halton_point};
    let PlantN::Rigid(Rigid::Urdf(u)) = &spec.plant else {
        return Err(ScenarioError::invalid("plant.kind", "internal: not a URDF chain"));
    };
    let pe = |field: &str, e: ppsmc::ParamError| ScenarioError::invalid(field, e.to_string());
    let truth = crate::scenario::build::truth_chain(u, "plant")?;
    let mut warnings = Vec::new();
    // A URDF speed of 0, of more than PLACEHOLDER_SPEED or none is a placeholder: 4 rad/s instead.
    let velocity: [f64; N] = core::array::from_fn(|i| {
        let v = u.velocities[i];
        if v > 0.0 && v <= PLACEHOLDER_SPEED { v } else { DEFAULT_SPEED }
    });
    for i in 0..N {
        let v = u.velocities[i];
        if !(v > 0.0 && v <= PLACEHOLDER_SPEED) {
            warnings.push(format!(
                "joint `{}`: URDF velocity limit {v} rad/s looks like a placeholder; the design uses {} rad/s unless [design] velocity states one",
                u.joint_names[i], velocity[i]
            ));
        }
    }
    let bx0 = OperatingBox::from_chain(&truth, velocity).map_err(|e| pe("plant", e))?;
    let joints = truth.joints();
    let extra = u.spec.friction;
    let links_mass: f64 = truth.links().iter().map(|l| l.mass).sum();
    let file = FileDefaults {
        coulomb: core::array::from_fn(|i| {
            joints[i].friction.coulomb + extra.map_or(0.0, |f| f[i].coulomb.max(f[i].stiction))
        }),
        viscous: core::array::from_fn(|i| joints[i].friction.viscous + extra.map_or(0.0, |f| f[i].viscous)),
        disturbance: disturbance_max(spec),
        lower: bx0.lower,
        upper: bx0.upper,
        velocity,
        payload_mass_max: 0.1 * links_mass,
    };
    let st = Statement::resolve(s.document(), spec, &file)?;
    for i in 0..N {
        let e = u.efforts[i];
        if !(e > 0.0 && e.is_finite()) {
            warnings.push(format!("joint `{}`: the URDF gives no effort limit", u.joint_names[i]));
        } else if e >= PLACEHOLDER_EFFORT || (e - spec.torque_limit[i]).abs() > 1e-12 && spec.torque_limit[i] < e {
            warnings.push(format!(
                "joint `{}`: URDF effort {e} N·m{}; the design uses torque_limit = {} N·m",
                u.joint_names[i],
                if e >= PLACEHOLDER_EFFORT { " looks like a placeholder" } else { "" },
                spec.torque_limit[i]
            ));
        }
    }
    let bare: Vec<&str> = (0..N).filter(|&i| joints[i].armature <= 0.0).map(|i| u.joint_names[i].as_str()).collect();
    if !bare.is_empty() {
        warnings.push(format!(
            "no rotor inertia (armature = 0) on joint(s) {}: a light distal joint's inertia can be tiny and its M⁻¹ \
             large (F3–F5 bind there); state the drive's reflected rotor inertia in [plant] armature if it has one",
            bare.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ")
        ));
    }
    let bx = OperatingBox::new(st.lower, st.upper, st.velocity).map_err(|e| pe("design.lower", e))?;
    let family = Family {
        coulomb: core::array::from_fn(|i| [0.0, st.coulomb[i]]),
        viscous: core::array::from_fn(|i| [0.0, st.viscous[i]]),
        disturbance: st.disturbance,
        armature: core::array::from_fn(|i| {
            [joints[i].armature * st.armature_scale[0], joints[i].armature * st.armature_scale[1]]
        }),
        ..Family::nominal(&truth)
    }
    .with_scales(st.mass_scale, st.inertia_scale)
    .map_err(|e| pe("design.mass_scale", e))?
    .with_payload(st.payload_mass, st.payload_com)
    .map_err(|e| pe("design.payload_mass", e))?;
    let options = BoundsOptions::new(spec.torque_limit).map_err(|e| pe("torque_limit", e))?;
    let cb = chain_bounds(&truth, &bx, &family, &options).map_err(|e| pe("design", e))?;
    let (reference, outside, e0, de0) = reference_of(spec, &st);
    let loads = LoadBounds {
        velocity_max: st.velocity,
        gravity: cb.gravity,
        coriolis: cb.coriolis,
        friction: friction(&st),
        disturbance: st.disturbance,
        disturbance_step: st.disturbance,
    };
    let mut grid = vec![core::array::from_fn(|i| 0.5 * (bx.lower[i] + bx.upper[i]))];
    for k in 1..256u64 {
        let h: [f64; N] = halton_point(k);
        grid.push(core::array::from_fn(|i| bx.lower[i] + h[i] * (bx.upper[i] - bx.lower[i])));
    }
    let model = model_table(u.spec.armature.map(|a| a.to_vec()));
    let nominal = crate::scenario::build::nominal_inertia::<N>(spec, &model)?;
    Ok(Case {
        statement: st,
        nominal,
        model,
        truth: None,
        inertia_bounds: Some(InertiaBounds { max_abs: cb.max_abs, inverse_max_abs: cb.inverse_max_abs }),
        inertia_ratio: [cb.ratio_min.min(1.0), cb.ratio_max.max(1.0)],
        grid: ConfigGrid(grid),
        reference,
        loads,
        along: None,
        initial_error: e0,
        initial_error_rate: de0,
        how: vec![
            format!(
                "max|M_ij|, max|(M⁻¹)_ij|, gravity, Coriolis: chain_bounds over the family ({} evaluations: {} Halton samples \
                 of the box, a compass search from the best, ×{:.2} margin; exact or guaranteed over the family, sampled in q: \
                 docs/chain_bounds.md)",
                cb.evaluations,
                options.samples,
                1.0 + cb.margin
            ),
            "M0 (the controller's model): its eigenvalues on the box centre and 255 Halton points".into(),
            "friction, disturbance: the statement's bounds".into(),
        ],
        outside,
        warnings,
        anti_backlash: None,
    })
}

/// The same file with its load as a rigid plant (`[plant] = [plant.load]`) and no controller:
/// the scenario the load's bounds are computed on.
pub(crate) fn load_scenario<const N: usize>(s: &Scenario, spec: &Spec<N>) -> Result<Scenario, ScenarioError> {
    let mut doc = s.document().clone();
    let load = doc
        .get("plant")
        .and_then(|p| p.get("load"))
        .and_then(|l| l.as_table())
        .cloned()
        .ok_or_else(|| ScenarioError::invalid("plant.load", "missing: a dual-motor plant needs its load"))?;
    doc.insert("plant".into(), toml::Value::Table(load));
    doc.remove("controller");
    Scenario::from_value(&doc, &spec.context.base_dir, &crate::scenario::Registry::new())
}

/// Dual-motor joints (`docs/design.md` §2.1): the plant one motor group's controller sees, from
/// the load's case `load` (its bounds over the stated family). Per joint, the group sees its
/// motor inertia `J` (joint side) plus a share `s ∈ [0, 1]` of the load: `s = 0` with its pinion
/// in the backlash gap, `s = 1` carrying the whole load. So
///
/// ```text
/// max|M_ij|     = J_i δ_ij + max|M_load,ij|              (s = 1)
/// max|M⁻¹_ij|   ≤ 1/√(J_i J_j)                           ((J + sM)⁻¹ ≤ J⁻¹, |A_ij| ≤ √(A_ii A_jj))
/// M0⁻¹M ratios  ∈ [λ_min(M0'⁻¹ J), λ_max(M0'⁻¹(J + λ_hi M0_load))]
/// ```
///
/// with `M0'` the controller's own model (the load reflected through its gear train, share ½ by
/// default), `λ_hi` the load family's upper ratio. The other group's torque reaches it through the
/// load: the anti-backlash preload target `τ_p` is a disturbance and a step (at a mode switch), the
/// motor's damping a viscous friction. The larger `J` of the two groups bounds `M`, the smaller
/// `M⁻¹`.
pub(crate) fn dual_motor<const N: usize>(spec: &Spec<N>, load: Case<N>) -> Result<Case<N>, ScenarioError>
where
    crate::scenario::Count<N>: crate::scenario::Counted<N>,
{
    use crate::scenario::PlantN;
    use crate::scenario::build::{Side, dual_parts, nominal_inertia_of};
    let PlantN::DualMotor { gears, .. } = &spec.plant else {
        return Err(ScenarioError::invalid("plant.kind", "internal: not dual-motor joints"));
    };
    let j_p: [f64; N] = core::array::from_fn(|i| gears.primary[i].motor_inertia());
    let j_a: [f64; N] = core::array::from_fn(|i| gears.auxiliary[i].motor_inertia());
    let j_lo: [f64; N] = core::array::from_fn(|i| j_p[i].min(j_a[i]));
    let j_hi: [f64; N] = core::array::from_fn(|i| j_p[i].max(j_a[i]));
    let damping: [f64; N] =
        core::array::from_fn(|i| gears.primary[i].motor_damping.max(gears.auxiliary[i].motor_damping));
    let parts = dual_parts(spec)?;
    let preload =
        parts.preload_target.unwrap_or(core::array::from_fn(|i| DEFAULT_PRELOAD_SHARE * spec.torque_limit[i]));
    let seen = nominal_inertia_of::<N>(spec, &load.model, Some(Side::Primary))?;
    // max |M_load,ij| over the family: the case's entrywise bound, else its pointwise truth.
    let load_abs: Matrix<f64, N> = match (&load.inertia_bounds, &load.truth) {
        (Some(b), _) => b.max_abs,
        (None, Some(t)) => {
            let mut m = [[0.0; N]; N];
            for q in &load.grid.0 {
                let x = ppsmc::InertiaModel::inertia(t, q);
                for i in 0..N {
                    for k in 0..N {
                        m[i][k] = f64::max(m[i][k], x[i][k].abs());
                    }
                }
            }
            m
        }
        (None, None) => return Err(ScenarioError::invalid("plant.load", "internal: no inertia bound of the load")),
    };
    let max_abs =
        core::array::from_fn(|i| core::array::from_fn(|k| load_abs[i][k] + if i == k { j_hi[i] } else { 0.0 }));
    let inverse_max_abs = core::array::from_fn(|i| core::array::from_fn(|k| 1.0 / (j_lo[i] * j_lo[k]).sqrt()));
    let (mut lo, mut hi) = (1.0f64, 1.0f64);
    let lambda_hi = load.inertia_ratio[1];
    for q in &load.grid.0 {
        let m0s = ppsmc::InertiaModel::inertia(&seen, q);
        let m0l = ppsmc::InertiaModel::inertia(&load.nominal, q);
        let gap: Matrix<f64, N> =
            core::array::from_fn(|i| core::array::from_fn(|k| if i == k { j_lo[i] } else { 0.0 }));
        let full: Matrix<f64, N> = core::array::from_fn(|i| {
            core::array::from_fn(|k| lambda_hi * m0l[i][k] + if i == k { j_hi[i] } else { 0.0 })
        });
        if let (Some(a), Some(b)) = (generalized_eigenvalues(&m0s, &gap), generalized_eigenvalues(&m0s, &full)) {
            lo = lo.min(a[0]);
            hi = hi.max(b[N - 1]);
        }
    }
    let mut loads = load.loads;
    for i in 0..N {
        loads.friction[i].viscous += damping[i];
        loads.disturbance[i] += preload[i];
        loads.disturbance_step[i] += preload[i];
    }
    let mut how = load.how.clone();
    how.push(format!(
        "dual-motor joints: each motor group sees J + s·M_load, s ∈ [0, 1] (pinion in the gap … carrying the whole load), \
         J = {:?} kg·m² (joint side): max|M_ij| = J_i δ_ij + max|M_load,ij|, max|M⁻¹_ij| ≤ 1/√(J_i J_j); \
         the ratios of M0'⁻¹M ∈ [{lo:.4}, {hi:.4}] on the grid (M0' the controller's reflected model)",
        j_lo
    ));
    how.push(format!(
        "dual-motor joints: the other group's torque through the load: the preload target τ_p = {preload:?} N·m \
         as a disturbance and a step; the motor damping {damping:?} N·m·s/rad as viscous friction"
    ));
    let anti_backlash = spec.controller.get("anti_backlash").and_then(|v| v.as_table()).cloned().unwrap_or_else(|| {
        let mut t = toml::Table::new();
        t.insert("kind".into(), "apdmab".into());
        t
    });
    Ok(Case {
        statement: load.statement,
        nominal: seen,
        model: load.model,
        truth: None,
        inertia_bounds: Some(InertiaBounds { max_abs, inverse_max_abs }),
        inertia_ratio: [lo, hi],
        grid: load.grid,
        reference: load.reference,
        loads,
        along: None,
        initial_error: load.initial_error,
        initial_error_rate: load.initial_error_rate,
        how,
        outside: load.outside,
        // The motors' inertia is the gear trains': the load's lack of rotor inertia is no warning.
        warnings: load.warnings.into_iter().filter(|w| !w.starts_with("no rotor inertia")).collect(),
        anti_backlash: Some(anti_backlash),
    })
}

/// The preload target as a share of the torque limit when the anti-backlash strategy states
/// none (a fixed offset): APDMAB's rated default, `τ_p = 0.1 τ_rat`.
pub const DEFAULT_PRELOAD_SHARE: f64 = 0.1;

/// The eigenvalues (ascending) of `A⁻¹ B` for SPD `A` and symmetric `B`: those of `L⁻¹ B L⁻ᵀ`,
/// `A = L Lᵀ` (`None` if `A` is not SPD).
fn generalized_eigenvalues<const N: usize>(a: &Matrix<f64, N>, b: &Matrix<f64, N>) -> Option<[f64; N]> {
    let l = ppsmc::linalg::cholesky(a)?;
    // X = L⁻¹ B (forward substitution per column), then W = L⁻¹ Xᵀ = L⁻¹ B L⁻ᵀ.
    let solve = |m: &Matrix<f64, N>| -> Matrix<f64, N> {
        let mut x = [[0.0; N]; N];
        for c in 0..N {
            for r in 0..N {
                let mut v = m[r][c];
                for k in 0..r {
                    v -= l[r][k] * x[k][c];
                }
                x[r][c] = v / l[r][r];
            }
        }
        x
    };
    let x = solve(b);
    let xt: Matrix<f64, N> = core::array::from_fn(|i| core::array::from_fn(|k| x[k][i]));
    let w = solve(&xt);
    let sym: Matrix<f64, N> = core::array::from_fn(|i| core::array::from_fn(|k| 0.5 * (w[i][k] + w[k][i])));
    Some(ppsmc::linalg::sym_eigenvalues(&sym))
}

#[cfg(test)]
mod tests {
    use super::generalized_eigenvalues;

    #[test]
    fn generalized_eigenvalues_are_the_roots_of_det_b_minus_lambda_a() {
        // Diagonal: A⁻¹B = diag(1, 2).
        let e = generalized_eigenvalues(&[[2.0, 0.0], [0.0, 4.0]], &[[2.0, 0.0], [0.0, 8.0]]).unwrap();
        assert!((e[0] - 1.0).abs() < 1e-12 && (e[1] - 2.0).abs() < 1e-12, "{e:?}");
        // Coupled: the roots of det(B − λA) = det(A) λ² − (b00 a11 + b11 a00 − 2 b01 a01) λ + det(B).
        let (a, b) = ([[2.0, 1.0], [1.0, 3.0]], [[4.0, 1.0], [1.0, 2.0]]);
        let e = generalized_eigenvalues(&a, &b).unwrap();
        let (da, db) = (a[0][0] * a[1][1] - a[0][1] * a[1][0], b[0][0] * b[1][1] - b[0][1] * b[1][0]);
        let m = b[0][0] * a[1][1] + b[1][1] * a[0][0] - 2.0 * b[0][1] * a[0][1];
        let disc = (m * m - 4.0 * da * db).sqrt();
        let roots = [(m - disc) / (2.0 * da), (m + disc) / (2.0 * da)];
        for k in 0..2 {
            assert!((e[k] - roots[k]).abs() < 1e-12, "{e:?} vs {roots:?}");
        }
        // Not SPD: none.
        assert!(generalized_eigenvalues(&[[1.0, 2.0], [2.0, 1.0]], &b).is_none());
    }
}

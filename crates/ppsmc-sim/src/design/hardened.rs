//! The hardened paper law of a design (`docs/design.md` §3.5): the stated plant bounds of
//! `ppsmc::robust::PlantBounds`, computed from the statement and the robot's bounds instead of
//! being typed in, as the `[controller]` table of the kind `ppsmc_hardened`. Every number comes
//! from the case; the law's own parameters are the paper's (Table 2), its observer the smoothed
//! ASMDO with the adaptation started at the bound.

use super::case::Case;
use crate::feasibility::Derived;
use crate::scenario::ScenarioError;
use ppsmc::robust::PlantBounds;
use toml::{Table, Value};

/// The rate of the stated disturbance (1/s) when the statement gives none: `|τ̇_d| ≤ ω_d d̄`, the
/// rate of a sinusoid of amplitude `d̄` at `ω_d` (the verification's disturbance has 2 rad/s).
pub const DISTURBANCE_RATE_OMEGA: f64 = 2.0;

/// Configurations the hardened law's bounds are maximised over (the box's centre and Halton
/// points, the report's grid size).
pub const SAMPLES: usize = 256;

/// The stated limits of every member of the family (`docs/design.md` §3.5), per joint `j`, at
/// `|q̇| ≤ v`:
///
/// ```text
/// n̄_j  = Ḡ_j + C̄_j + F_c,j + F_v,j v_j + d̄_j
/// ṅ0_j = (Ḡ_j + C̄_j) Σ_l v_l + ω_d d̄_j            (∂G/∂q q̇ and ∂(Cq̇)/∂q q̇: each term a
///                                                   sinusoid of amplitude ≤ Ḡ_j, C̄_j per joint angle)
/// s_j  = F_v,j + 2 C̄_j / min_l v_l                 (C q̈: C q̇ is quadratic in q̇)
/// ε_Ṁ  = κ_M max_q max_j Σ_k D_jk(q)                (M − M0 shaped like M0: |Ṁ − Ṁ0| ≤ κ_M |Ṁ0|)
/// ```
///
/// with `Ḡ`, `C̄` the case's gravity and Coriolis bounds, `κ_M = max(1 − λ_lo, λ_hi − 1)` and `D`
/// of `ppsmc::robust::bounds::inertia_rate_bound`.
pub(crate) fn plant_bounds<const N: usize>(case: &Case<N>) -> PlantBounds<f64, N> {
    let st = &case.statement;
    let l = &case.loads;
    let v = st.velocity;
    let v_sum: f64 = v.iter().sum();
    let v_min = v.iter().copied().fold(f64::INFINITY, f64::min);
    let [lo, hi] = case.inertia_ratio;
    let kappa_m = (1.0 - lo).max(hi - 1.0);
    let mut rate = 0.0f64;
    for q in &case.grid.0 {
        let d = ppsmc::robust::bounds::inertia_rate_bound(&case.nominal, q, &v);
        for row in &d {
            rate = rate.max(row.iter().sum());
        }
    }
    PlantBounds {
        v_max: v,
        inertia_ratio: [lo, hi],
        inertia_rate_error: kappa_m * rate,
        lumped_torque: core::array::from_fn(|j| {
            l.gravity[j] + l.coriolis[j] + st.coulomb[j] + st.viscous[j] * v[j] + st.disturbance[j]
        }),
        lumped_torque_rate: core::array::from_fn(|j| {
            (l.gravity[j] + l.coriolis[j]) * v_sum + DISTURBANCE_RATE_OMEGA * st.disturbance[j]
        }),
        lumped_torque_slope: core::array::from_fn(|j| st.viscous[j] + 2.0 * l.coriolis[j] / v_min),
    }
}

fn floats(x: &[f64]) -> Value {
    Value::Array(x.iter().map(|v| Value::Float(*v)).collect())
}

/// The `[controller]` table of the hardened paper law: the case's model, the smoothed ASMDO,
/// the prescribed funnel, and `[controller.ppsmc_hardened]` with [`plant_bounds`], the
/// operational regime `|q̈_j| ≤ max|q̈_d,j| + A_req,j` (the reference's acceleration and the
/// funnel's start transient, the report's `demand`), the stated sensors and delay, and the
/// operating box.
pub(crate) fn table<const N: usize>(
    case: &Case<N>,
    derived: &Derived<N>,
    funnel: &Table,
) -> Result<Table, ScenarioError> {
    let st = &case.statement;
    let b = plant_bounds(case);
    let bounds = Value::try_from(b).map_err(|e| ScenarioError::invalid("design", format!("internal: {e}")))?;
    let accel: [f64; N] =
        core::array::from_fn(|j| (case.reference.acceleration[j] + derived.demand[j]).max(f64::MIN_POSITIVE));
    let mut op = Table::new();
    op.insert("accel".into(), floats(&accel));
    let mut regime = Table::new();
    regime.insert("operational".into(), Value::Table(op));
    let mut h = Table::new();
    h.insert("bounds".into(), bounds);
    h.insert("regime".into(), Value::Table(regime));
    h.insert("resolution".into(), floats(&[st.sensors.resolution; N]));
    h.insert("noise_std".into(), floats(&[st.sensors.noise; N]));
    h.insert("input_delay".into(), Value::Integer(st.sensors.delay.min(8) as i64));
    h.insert("lower".into(), floats(&st.lower));
    h.insert("upper".into(), floats(&st.upper));
    h.insert("samples".into(), Value::Integer(SAMPLES as i64));
    let mut observer = Table::new();
    observer.insert("kind".into(), "asmdo".into());
    observer.insert("preset".into(), "smoothed".into());
    let mut c = Table::new();
    c.insert("kind".into(), "ppsmc_hardened".into());
    c.insert("model".into(), Value::Table(case.model.clone()));
    c.insert("observer".into(), Value::Table(observer));
    c.insert("funnel".into(), Value::Table(funnel.clone()));
    c.insert("ppsmc_hardened".into(), Value::Table(h));
    Ok(c)
}

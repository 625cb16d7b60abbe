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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::case::InertiaBox;
    use crate::design::statement::Statement;
    use crate::feasibility::{ConfigGrid, InertiaFn, LoadBounds, ReferenceBounds};
    use crate::plant::friction::StribeckFriction;

    /// A case whose every input is chosen by hand: `M0(q) = [[3 + cos q₁, 0], [0, 1]]`, evaluated at
    /// `q₁ = π/2` only (there `|∂M0₀₀/∂q₁| = 1`).
    fn case() -> Case<2> {
        let mut st = Statement::conservative([50.0, 50.0], 1e-3);
        st.velocity = [2.0, 4.0];
        st.coulomb = [1.0, 0.5];
        st.viscous = [0.3, 0.2];
        st.disturbance = [4.0, 2.0];
        let nominal: InertiaBox<2> = InertiaFn(Box::new(|q: &[f64; 2]| [[3.0 + q[0].cos(), 0.0], [0.0, 1.0]]));
        let z = [0.0; 2];
        Case {
            statement: st,
            nominal,
            model: toml::Table::new(),
            truth: None,
            inertia_bounds: None,
            inertia_ratio: [0.8, 1.5],
            grid: ConfigGrid(vec![[core::f64::consts::FRAC_PI_2, 0.0]]),
            reference: ReferenceBounds { velocity: z, acceleration: [10.0, 20.0], jerk: z },
            loads: LoadBounds {
                velocity_max: [2.0, 4.0],
                gravity: [10.0, 5.0],
                coriolis: [3.0, 1.0],
                friction: [StribeckFriction::none(); 2],
                disturbance: z,
                disturbance_step: z,
            },
            along: None,
            initial_error: z,
            initial_error_rate: z,
            how: Vec::new(),
            outside: Vec::new(),
            warnings: Vec::new(),
            anti_backlash: None,
        }
    }

    #[test]
    fn every_term_of_the_stated_bounds_is_the_documented_one() {
        let b = plant_bounds(&case());
        let close = |a: f64, e: f64| (a - e).abs() <= 1e-6 * (1.0 + e.abs());
        assert_eq!(b.v_max, [2.0, 4.0]);
        assert_eq!(b.inertia_ratio, [0.8, 1.5]);
        // n̄ = Ḡ + C̄ + F_c + F_v v + d̄
        assert!(close(b.lumped_torque[0], 10.0 + 3.0 + 1.0 + 0.3 * 2.0 + 4.0), "{:?}", b.lumped_torque);
        assert!(close(b.lumped_torque[1], 5.0 + 1.0 + 0.5 + 0.2 * 4.0 + 2.0), "{:?}", b.lumped_torque);
        // ṅ0 = (Ḡ + C̄) Σ v + ω_d d̄, Σ v = 6
        assert!(
            close(b.lumped_torque_rate[0], 13.0 * 6.0 + DISTURBANCE_RATE_OMEGA * 4.0),
            "{:?}",
            b.lumped_torque_rate
        );
        assert!(close(b.lumped_torque_rate[1], 6.0 * 6.0 + DISTURBANCE_RATE_OMEGA * 2.0), "{:?}", b.lumped_torque_rate);
        // s = F_v + 2 C̄ / min v, min v = 2
        assert!(close(b.lumped_torque_slope[0], 0.3 + 2.0 * 3.0 / 2.0), "{:?}", b.lumped_torque_slope);
        assert!(close(b.lumped_torque_slope[1], 0.2 + 2.0 * 1.0 / 2.0), "{:?}", b.lumped_torque_slope);
        // ε_Ṁ = κ_M · max row sum of D: κ_M = max(0.2, 0.5), D₀₀ = |sin q₁| v₁ = 2 at q₁ = π/2
        assert!(close(b.inertia_rate_error, 0.5 * 2.0), "{}", b.inertia_rate_error);
    }

    #[test]
    fn the_regime_is_the_references_acceleration_plus_the_funnels_demand() {
        let c = case();
        let mut derived = crate::feasibility::report(&c.inputs(
            ppsmc::Drive { ts: 1e-3, torque_limit: [50.0; 2] },
            ppsmc::PpfParams::default(),
            crate::feasibility::ObserverBounds { error: [0.0; 2], rate: None, bandwidth: None },
        ))
        .derived;
        derived.demand = [1.0, 2.0];
        let t = table(&c, &derived, &toml::Table::new()).unwrap();
        let accel = &t["ppsmc_hardened"]["regime"]["operational"]["accel"];
        assert_eq!(accel.as_array().unwrap().iter().map(|v| v.as_float().unwrap()).collect::<Vec<_>>(), [11.0, 22.0]);
        assert_eq!(t["ppsmc_hardened"]["input_delay"].as_integer(), Some(c.statement.sensors.delay as i64));
    }
}

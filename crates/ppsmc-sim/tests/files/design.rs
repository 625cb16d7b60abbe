//! `ppsmc design`: the statement, the rule, the certificate (docs/design.md).

use ppsmc_sim::design::{DesignOptions, design};
use ppsmc_sim::scenario::Scenario;
use std::path::Path;

fn paper() -> Scenario {
    Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper_printed.toml")).unwrap()
}

const QUICK: DesignOptions = DesignOptions { search: false };

#[test]
fn the_design_is_deterministic_and_uses_no_hand_set_number() {
    let s = paper();
    let a = design(&s, &QUICK).unwrap();
    let b = design(&s, &QUICK).unwrap();
    assert_eq!(a.controller, b.controller);
    assert_eq!(a.certificate, b.certificate);
    // The gains follow the robot: a stronger drive raises the acceleration limit.
    let strong =
        design(&s.with("torque_limit", toml::Value::try_from([100.0, 100.0]).unwrap()).unwrap(), &QUICK).unwrap();
    let lim = |d: &ppsmc_sim::design::Design| -> Vec<f64> {
        d.controller["funnel_rd2"]["accel_limit"].as_array().unwrap().iter().map(|v| v.as_float().unwrap()).collect()
    };
    assert!(lim(&strong)[0] > 1.3 * lim(&a)[0], "{:?} vs {:?}", lim(&strong), lim(&a));
}

#[test]
fn a_certificate_row_flips_when_its_inequality_is_made_to_fail() {
    let s = paper();
    let row = |d: &ppsmc_sim::design::Design| {
        d.rows.iter().find(|r| r.check == "F1" && r.joint == Some(1) && r.what.contains("worst")).unwrap().clone()
    };
    let weak = design(&s, &QUICK).unwrap();
    assert!(!row(&weak).pass, "F1 joint 1 at ±50 N·m: {:?}", row(&weak));
    let strong =
        design(&s.with("torque_limit", toml::Value::try_from([120.0, 120.0]).unwrap()).unwrap(), &QUICK).unwrap();
    assert!(row(&strong).pass, "F1 joint 1 at ±120 N·m: {:?}", row(&strong));
    // The needed torque is the same: only the available one changed.
    assert!((row(&strong).lhs - row(&weak).lhs).abs() < 1e-9 * row(&weak).lhs);
}

#[test]
fn the_rule_puts_gamma_inside_the_stiffness_window() {
    // The rule's ν makes the sampled barrier loop's window non-empty (docs/design.md §3.3), so
    // F6 holds on both joints of the paper's arm.
    let d = design(&paper(), &QUICK).unwrap();
    for j in [1, 2] {
        let f6 = d.rows.iter().find(|r| r.check == "F6" && r.joint == Some(j)).unwrap();
        assert!(f6.pass && f6.lhs < f6.rhs, "joint {j}: {f6:?}");
    }
}

#[test]
fn what_would_buy_a_guarantee_makes_the_binding_row_hold() {
    let s = paper();
    let d = design(&s, &DesignOptions::default()).unwrap();
    assert!(!d.keeps);
    let b = d.binding.clone().unwrap();
    let torque = d.purchases.iter().find(|p| p.knob == "torque limit").unwrap();
    let k = torque.factor.expect("a torque limit buys the binding row");
    let same = |d: &ppsmc_sim::design::Design| {
        d.rows.iter().filter(|r| r.check == b.check && r.what == b.what && r.joint == b.joint).all(|r| r.pass)
    };
    let at = |k: f64| {
        design(&s.with("torque_limit", toml::Value::try_from([50.0 * k, 50.0 * k]).unwrap()).unwrap(), &QUICK).unwrap()
    };
    assert!(same(&at(k * 1.01)), "×{k} should make {b:?} hold");
    assert!(!same(&at(k * 0.95)), "×{} should not", k * 0.95);
}

#[test]
fn statement_errors_name_the_key_and_its_range() {
    let s = paper();
    let bad = |key: &str, v: toml::Value| {
        let mut t = toml::Table::new();
        t.insert(key.into(), v);
        design(&s.with("design", toml::Value::Table(t)).unwrap(), &QUICK).unwrap_err().to_string()
    };
    let e = bad("inertia_scale", toml::Value::try_from([1.2, 0.8]).unwrap());
    assert!(e.contains("design.inertia_scale") && e.contains("lo <= hi"), "{e}");
    let e = bad("velocity", toml::Value::try_from([4.0, -1.0]).unwrap());
    assert!(e.contains("design.velocity[1]") && e.contains("> 0"), "{e}");
    let e = bad("mass_scale", toml::Value::try_from([0.9, 1.1]).unwrap());
    assert!(e.contains("URDF chains"), "{e}");
    let e = bad("nonsense", toml::Value::Float(1.0));
    assert!(e.contains("nonsense"), "{e}");
}

#[test]
fn the_verification_keeps_the_bound_on_the_paper_arm() {
    // A small seeded Monte Carlo over the default statement (the full one: docs/design.md §7).
    let d = design(&paper(), &QUICK).unwrap();
    let v = d.verify(Some(8)).unwrap();
    let c = &v.controllers[0];
    assert_eq!(c.controller, "designed");
    assert_eq!((c.diverged, c.refused, c.violating_runs), (0, 0, 0), "{v}");
}

fn panda() -> Scenario {
    Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/panda.toml")).unwrap()
}

#[test]
fn a_reference_outside_the_urdf_limits_is_refused_naming_joint_time_and_limit() {
    let s = panda();
    // Joint 4 of the Panda: [−3.0718, −0.0698] rad; a constant of −0.05 with amplitude 0.3 leaves it.
    let mut r = toml::Table::new();
    r.insert("constant".into(), toml::Value::Float(-0.05));
    let e = s.with("reference[3]", toml::Value::Table(r.clone())).unwrap_err().to_string();
    assert!(e.contains("reference[3]") && e.contains("panda_joint4") && e.contains("t = 0.0000 s"), "{e}");
    assert!(e.contains("upper limit -0.0698") && e.contains("check_limits"), "{e}");
    // A speed above the URDF's 2.175 rad/s on joint 1.
    let mut fast = toml::Table::new();
    let mut h = toml::Table::new();
    h.insert("amplitude".into(), toml::Value::Float(1.0));
    h.insert("omega".into(), toml::Value::Float(3.0));
    fast.insert("sin".into(), toml::Value::Array(vec![toml::Value::Table(h)]));
    let e = s.with("reference[0]", toml::Value::Table(fast)).unwrap_err().to_string();
    assert!(e.contains("panda_joint1") && e.contains("velocity limit 2.1750"), "{e}");
    // The explicit opt-out runs it.
    let opted = s.with("plant.check_limits", false).unwrap();
    assert!(opted.with("reference[3]", toml::Value::Table(r)).is_ok());
}

#[test]
fn a_urdf_without_rotor_inertia_gets_a_warning_and_the_rows_that_cannot_hold() {
    let s =
        Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/design_kinova_bare.toml")).unwrap();
    let d = design(&s, &QUICK).unwrap();
    assert!(d.warnings.iter().any(|w| w.contains("no rotor inertia")), "{:?}", d.warnings);
    assert!(!d.keeps);
    // The light wrist joints (4–6) are where the sampling rows fail.
    let failing: Vec<(String, usize)> =
        d.rows.iter().filter(|r| !r.pass).filter_map(|r| r.joint.map(|j| (r.check.clone(), j))).collect();
    for j in [4, 6] {
        assert!(failing.contains(&("F4".into(), j)), "F4 joint {j}: {failing:?}");
    }
    // With the drives' rotor inertia stated, those rows hold.
    let dressed = design(
        &s.with("plant.armature", toml::Value::try_from([0.1, 0.1, 0.1, 0.02, 0.02, 0.02]).unwrap()).unwrap(),
        &QUICK,
    )
    .unwrap();
    assert!(dressed.rows.iter().filter(|r| r.check == "F4" && r.joint.is_some_and(|j| j >= 4)).all(|r| r.pass));
}

#[test]
fn a_run_that_leaves_the_joint_limits_ends_saying_so() {
    // Too little torque to hold the Panda against gravity: a joint falls through its limit.
    let s = panda().with("torque_limit", toml::Value::try_from([0.5; 7]).unwrap()).unwrap();
    let s = s.with("sim.duration", 3.0).unwrap();
    let r = s.run().unwrap();
    match r.outcome {
        ppsmc_sim::Outcome::Diverged { t, cause: ppsmc_sim::Divergence::OutsideLimits { joint, q, limit } } => {
            assert!(t > 0.0 && t < 3.0);
            assert!((q - limit).abs() < 0.1 && (q > limit) == (limit > 0.0), "joint {joint}: q = {q}, limit {limit}");
            assert!(r.metrics.diverged);
        }
        other => panic!("expected the limits to end the run, got {other:?}"),
    }
    // Opted out, the same run goes on past the limit.
    let free = s.with("plant.check_limits", false).unwrap().run().unwrap();
    assert!(!matches!(
        free.outcome,
        ppsmc_sim::Outcome::Diverged { cause: ppsmc_sim::Divergence::OutsideLimits { .. }, .. }
    ));
}

#[test]
fn the_enforced_funnel_lies_inside_the_prescribed_one_which_scores_the_runs() {
    let d = design(&paper(), &QUICK).unwrap();
    let f = |t: &toml::Table, k: &str| t[k].as_float().unwrap();
    let (pre, own) = (&d.funnel, &d.enforced);
    // Same μ0, μ, ε; a faster rate, at most ×4: ε ρ_{a'}(t) ≤ ε ρ_a(t) at every t.
    for k in ["mu0", "mu"] {
        assert_eq!(f(pre, k), f(own, k));
    }
    assert_eq!(pre["epsilon"], own["epsilon"]);
    assert!(f(own, "a") >= f(pre, "a") && f(own, "a") <= 4.0 * f(pre, "a"), "{own:?}");
    assert!(f(own, "a") > f(pre, "a"), "the paper's arm has torque left along the reference for a faster start");
    // The controller enforces its own; the file scores against the prescribed one.
    assert_eq!(d.controller["funnel"].as_table().unwrap(), own);
    assert_eq!(d.document["score"]["funnel"].as_table().unwrap(), pre);
}

fn twin() -> Scenario {
    Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/dual_motor_twin.toml")).unwrap()
}

#[test]
fn dual_motor_joints_get_the_designed_law_on_both_motor_groups() {
    let d = design(&twin(), &QUICK).unwrap();
    let c = &d.controller;
    assert_eq!(c["kind"].as_str(), Some("dual_motor"));
    assert_eq!(c["primary"], c["auxiliary"]);
    assert_eq!(c["primary"]["kind"].as_str(), Some("funnel_rd2"));
    assert_eq!(c["anti_backlash"]["kind"].as_str(), Some("apdmab"), "the file's strategy is kept");
    assert_eq!(d.ladrc["kind"].as_str(), Some("dual_motor"));
    assert_eq!(d.hardened["primary"]["kind"].as_str(), Some("ppsmc_hardened"));
    // A motor group's fastest acceleration is bounded through its own inertia, max|M⁻¹_ij| =
    // 1/√(J_i J_j): halving every rotor inertia doubles a_max, hence the acceleration limit ½ a_max.
    let limit = |d: &ppsmc_sim::design::Design| -> Vec<f64> {
        d.controller["primary"]["funnel_rd2"]["accel_limit"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_float().unwrap())
            .collect()
    };
    let gears =
        toml::Value::try_from(vec![toml::toml! { rotor_inertia = 0.335e-4 }, toml::toml! { rotor_inertia = 0.335e-4 }])
            .unwrap();
    let light = twin().with("plant.primary", gears.clone()).unwrap().with("plant.auxiliary", gears).unwrap();
    let (a, b) = (limit(&d), limit(&design(&light, &QUICK).unwrap()));
    for j in 0..2 {
        assert!((b[j] / a[j] - 2.0).abs() < 1e-9, "joint {}: {} → {}", j + 1, a[j], b[j]);
    }
    // The nominal run of each law reports the anti-backlash strategy's flank contact and preload.
    assert_eq!(d.why.iter().filter(|w| w.contains("flank contact")).count(), 3);
    // The verification runs the dual-motor plant: the designed law keeps the motors' funnel.
    let v = d.verify(Some(2)).unwrap();
    assert_eq!(v.controllers[0].diverged, 0);
    assert_eq!(v.controllers[0].violation_rate, 0.0);
}

#[test]
fn the_designed_law_keeps_the_twins_flanks_in_contact_where_the_papers_law_lost_them() {
    // Two cells of the twin's robustness grid where the paper's law fails the acceptance
    // (docs/dual_motor.md §5: 5 ms @ 25 rad/s, 15 ms @ 20 rad/s), on the vertical and the
    // horizontal arm: the designed law keeps ≥ 99 % flank contact and the preload within 10 %.
    let d = design(&twin(), &QUICK).unwrap();
    let designed = twin().replacing("controller", toml::Value::Table(d.controller)).unwrap();
    for (filter, omega_a) in [(0.005, 25.0), (0.015, 20.0)] {
        for gravity in [true, false] {
            let s = designed
                .with("controller.anti_backlash.rated", toml::toml! { omega_a = omega_a leak_ratio = 0.1 })
                .unwrap()
                .with(
                    "controller.anti_backlash.direction",
                    toml::toml! { net_torque = { filter = filter, band = 0.2 } },
                )
                .unwrap()
                .with("plant.load.gravity", gravity)
                .unwrap();
            let r = s.run().unwrap();
            let get = |k: &str| -> Vec<f64> {
                r.record.extra[k].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect()
            };
            let (contact, preload, target) =
                (get("flank_contact_fraction"), get("preload_mean"), get("preload_target"));
            let cell = format!("{} ms @ {omega_a}, gravity {gravity}", filter * 1e3);
            assert!(!r.metrics.diverged && r.metrics.bound_violations.iter().all(|v| *v == 0), "{cell}");
            for j in 0..2 {
                assert!(contact[j] >= 0.99, "{cell}: joint {} contact {}", j + 1, contact[j]);
                assert!(
                    (preload[j] - target[j]).abs() <= 0.1 * target[j],
                    "{cell}: joint {} preload {}",
                    j + 1,
                    preload[j]
                );
            }
        }
    }
}

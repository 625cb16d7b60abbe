//! The hardened paper law from a file (`[controller] kind = "ppsmc_hardened"`) and from a design
//! (docs/design.md §3.5).

use ppsmc::model::two_link::TwoLink;
use ppsmc::prelude::*;
use ppsmc::robust::{self, PlantBounds, Regime, RobustConfig, Sensor};
use ppsmc_sim::design::{DesignOptions, design};
use ppsmc_sim::scenario::Scenario;

const FILE: &str = r#"
[sim]
duration = 2.0
[controller]
kind = "ppsmc_hardened"
[controller.ppsmc_hardened]
bounds = { v_max = [4.0, 4.0], inertia_ratio = [0.85, 1.15], inertia_rate_error = 0.0, lumped_torque = [35.0, 21.5], lumped_torque_rate = [46.7, 14.9], lumped_torque_slope = [4.2, 3.4] }
regime = { operational = { accel = [100.0, 100.0] } }
resolution = [6e-6, 6e-6]
samples = 64
"#;

fn plant() -> PlantBounds<f64, 2> {
    PlantBounds {
        v_max: [4.0; 2],
        inertia_ratio: [0.85, 1.15],
        inertia_rate_error: 0.0,
        lumped_torque: [35.0, 21.5],
        lumped_torque_rate: [46.7, 14.9],
        lumped_torque_slope: [4.2, 3.4],
    }
}

/// The box's centre and Halton points of `[-π, π]²`, as the file's default box.
fn configurations(n: usize) -> Vec<[f64; 2]> {
    let pi = core::f64::consts::PI;
    let mut v = vec![[0.0, 0.0]];
    for k in 1..n as u64 {
        let h: [f64; 2] = ppsmc_dynamics::bounds::halton_point(k);
        v.push(core::array::from_fn(|i| -pi + h[i] * 2.0 * pi));
    }
    v
}

#[test]
fn the_file_kind_is_the_rust_profile_torque_for_torque() {
    let s = Scenario::from_toml_str(FILE).unwrap_or_else(|e| panic!("{e}"));
    let mut from_file = s.typed_controller::<2>().unwrap();
    // The same profile in Rust: the smoothed ASMDO started at the bound, Table 2 otherwise.
    let paper = PaperConfig { observer: AsmdoParams::smoothed(), ..PaperConfig::default() };
    let sensor = Sensor { resolution: [6e-6; 2], noise_std: [0.0; 2] };
    let regime = Regime::Operational { accel: [100.0; 2] };
    let mut cfg =
        RobustConfig::derive(paper, &TwoLink::<f64>::paper(), configurations(64), &plant(), &regime, &sensor).unwrap();
    cfg.hardening.start_at_bound = true;
    let mut rust = robust::paper(TwoLink::<f64>::paper(), &cfg).unwrap();
    let ts = 1e-3;
    let at = |k: usize| {
        let t = k as f64 * ts;
        let r =
            Reference { q: [t.sin(), 0.5 * t.cos()], dq: [t.cos(), -0.5 * t.sin()], ddq: [-t.sin(), -0.5 * t.cos()] };
        let y = JointState { q: [r.q[0] + 0.01 * (7.0 * t).sin(), r.q[1] - 0.01], dq: [r.dq[0] + 0.05, r.dq[1]] };
        (t, r, y)
    };
    let (t0, r0, y0) = at(0);
    from_file.start(t0, &r0, &y0).unwrap();
    rust.start(t0, &r0, &y0).unwrap();
    let mut last = [0.0; 2];
    for k in 0..1500 {
        let (t, r, mut y) = at(k);
        // One implausible sample (a 50 rad/s velocity jump): the gate holds the last torque.
        let glitch = k == 700;
        if glitch {
            y.dq[0] += 50.0;
        }
        let a = from_file.update(t, &r, &y).unwrap();
        let b = rust.update(t, &r, &y).unwrap();
        for i in 0..2 {
            assert!((a[i] - b[i]).abs() <= 1e-12 * (1.0 + b[i].abs()), "k = {k}: {a:?} vs {b:?}");
        }
        if glitch {
            assert_eq!(a, last, "the gate holds the torque through an implausible sample");
        }
        last = a;
    }
    // The hardening is in force: the observer's gain is capped at 1.9 η/Ts − c.
    let ppsmc::math::Switching::BoundaryLayer(eta) = AsmdoParams::<f64>::smoothed().switching else { unreachable!() };
    let cap = 1.9 * eta / ts - AsmdoParams::<f64>::smoothed().c;
    assert!(cfg.hardening.bounds.unwrap().phi_dot_max.iter().all(|g| *g <= cap * (1.0 + 1e-12)));
}

#[test]
fn the_file_kind_names_what_is_wrong() {
    let err =
        |text: &str| Scenario::from_toml_str(text).and_then(|s| s.typed_controller::<2>().map(|_| ())).unwrap_err();
    let e = err("[controller]\nkind = \"ppsmc_hardened\"\n");
    assert_eq!(e.field.as_deref(), Some("controller.ppsmc_hardened"), "{e}");
    let e = err(
        &FILE.replace("[controller.ppsmc_hardened]", "observer = { kind = \"none\" }\n[controller.ppsmc_hardened]")
    );
    assert_eq!(e.field.as_deref(), Some("controller.observer.kind"), "{e}");
    let e = err(&FILE.replace("inertia_ratio = [0.85, 1.15]", "inertia_ratio = [1.2, 1.15]"));
    assert!(e.to_string().contains("inertia_ratio"), "{e}");
    let e = err(&FILE.replace("samples = 64", "samples = 0"));
    assert_eq!(e.field.as_deref(), Some("controller.ppsmc_hardened.samples"), "{e}");
    let e = err(&FILE.replace("samples = 64", "lower = [1.0, 0.0]\nupper = [0.0, 1.0]"));
    assert!(e.to_string().contains("lower <= upper"), "{e}");
}

fn paper() -> Scenario {
    Scenario::from_toml_str("[sim]\nduration = 2.0\n[design]\npayload_mass = [0.0, 0.5]\n").unwrap()
}

fn bounds_of(d: &ppsmc_sim::design::Design, key: &str) -> Vec<f64> {
    d.hardened["ppsmc_hardened"]["bounds"][key].as_array().unwrap().iter().map(|v| v.as_float().unwrap()).collect()
}

#[test]
fn the_design_derives_the_hardened_bounds_from_the_statement() {
    let quick = DesignOptions { search: false };
    let base = design(&paper(), &quick).unwrap();
    assert_eq!(base.hardened["kind"].as_str(), Some("ppsmc_hardened"));
    // One more N·m of stated disturbance on joint 1: n̄₁ up by exactly 1, ṅ0₁ by ω_d = 2 (1/s);
    // joint 2 unchanged.
    let d0 = base.hardened["ppsmc_hardened"]["bounds"].clone();
    let stated = base.statement.iter().find(|l| l.starts_with("disturbance")).unwrap().clone();
    let dist: Vec<f64> = stated
        .trim_start_matches("disturbance = [")
        .split(']')
        .next()
        .unwrap()
        .split(", ")
        .map(|x| x.parse().unwrap())
        .collect();
    let more = paper().with("design.disturbance", toml::Value::try_from([dist[0] + 1.0, dist[1]]).unwrap()).unwrap();
    let d = design(&more, &quick).unwrap();
    let (n0, n1) = (bounds_of(&base, "lumped_torque"), bounds_of(&d, "lumped_torque"));
    let (r0, r1) = (bounds_of(&base, "lumped_torque_rate"), bounds_of(&d, "lumped_torque_rate"));
    // (The statement is printed to 4 digits: the restated bounds differ from the defaults by < 1e-4.)
    assert!((n1[0] - n0[0] - 1.0).abs() < 1e-3 && (n1[1] - n0[1]).abs() < 1e-3, "{n0:?} → {n1:?} ({d0})");
    assert!((r1[0] - r0[0] - 2.0).abs() < 2e-3 && (r1[1] - r0[1]).abs() < 2e-3, "{r0:?} → {r1:?}");
    // The payload range is in the inertia ratio: a heavier payload widens it.
    let heavy =
        design(&paper().with("design.payload_mass", toml::Value::try_from([0.0, 1.0]).unwrap()).unwrap(), &quick)
            .unwrap();
    let (a, b) = (bounds_of(&base, "inertia_ratio"), bounds_of(&heavy, "inertia_ratio"));
    assert!(a[0] <= 1.0 && a[1] > 1.0 && b[1] > a[1], "{a:?} vs {b:?}");
    // The table runs as written, and the verification has it as its third contender.
    let s = Scenario::from_toml_str(&base.hardened_toml().unwrap()).unwrap();
    let run = s.run().unwrap();
    assert!(!run.metrics.diverged);
    let v = base.verify(Some(2)).unwrap();
    assert_eq!(
        v.controllers.iter().map(|c| c.controller.as_str()).collect::<Vec<_>>(),
        ["designed", "ladrc", "hardened"]
    );
}

#[test]
fn the_design_adopts_the_law_the_verification_confirms() {
    let mut d = design(&paper(), &DesignOptions { search: false }).unwrap();
    let v = d.verify(Some(2)).unwrap();
    let funnel_law = d.controller.clone();
    // As measured: the funnel law keeps the bound, and stays.
    assert_eq!(v.kept("designed"), Some(true));
    assert_eq!(d.clone().adopt(&v), "designed");
    // Had only the hardened paper law kept it, the designed file would carry that law.
    let mut only_hardened = v.clone();
    only_hardened.controllers[0].violation_rate = 0.02;
    only_hardened.controllers[2].violation_rate = 0.0;
    only_hardened.controllers[2].diverged = 0;
    let mut e = d.clone();
    assert_eq!(e.adopt(&only_hardened), "hardened");
    assert_eq!(e.controller, e.hardened);
    assert_eq!(e.document["controller"], toml::Value::Table(e.hardened.clone()));
    assert!(e.scenario_toml().unwrap().contains("ppsmc_hardened"));
    assert!(e.why.last().unwrap().contains("2.0 %"));
    // Neither: the funnel law stays (unconfirmed; `ppsmc design` exits 5).
    let mut neither = only_hardened.clone();
    neither.controllers[2].diverged = 1;
    assert_eq!(d.adopt(&neither), "designed");
    assert_eq!(d.controller, funnel_law);
    // One diverged run is not kept, whatever the rate.
    let mut diverged = v;
    diverged.controllers[0].diverged = 1;
    assert_eq!(diverged.kept("designed"), Some(false));
    assert_eq!(diverged.kept("nobody"), None);
}

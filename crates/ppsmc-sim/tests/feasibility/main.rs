//! The feasibility report (`ppsmc_sim::feasibility`, `docs/funnel_control.md` §4): every row of a
//! decoupled robot against the formulas by hand; on the paper's arm, the a-priori bounds against
//! simulated truth (the largest acceleration and one-sample error change of a saturated run, the
//! torque of ideal tracking), the relative inertia bound against the known one, and the Jacobi
//! eigenvalues against the 2×2 closed form.

use ppsmc::InertiaModel;
use ppsmc::PpfParams;
use ppsmc::controller::Drive;
use ppsmc::linalg::{cholesky, cholesky_solve, mat_vec, sym_eigenvalues};
use ppsmc::model::DiagonalInertia;
use ppsmc::model::two_link::TwoLink;
use ppsmc::state::JointState;
use ppsmc_sim::feasibility::{ConfigGrid, FeasibilityInputs, InertiaFn, InertiaUncertainty, report};
use ppsmc_sim::plant::friction::StribeckFriction;
use ppsmc_sim::plant::two_link_arm::{ArmState, TwoLinkArm, TwoLinkArmParams};
use ppsmc_sim::plant::{NoDisturbance, Plant, rk4_step};

fn close(x: f64, y: f64) -> bool {
    (x - y).abs() <= 1e-9 * y.abs().max(1.0)
}

fn row<'a, const N: usize>(
    r: &'a ppsmc_sim::feasibility::FeasibilityReport<N>,
    check: &str,
    what: &str,
    joint: usize,
) -> &'a ppsmc_sim::feasibility::Row {
    r.rows
        .iter()
        .find(|x| x.check == check && x.what.starts_with(what) && x.joint == Some(joint))
        .unwrap_or_else(|| panic!("no row {check} {what} {joint}"))
}

#[test]
fn decoupled_robot_rows_match_the_formulas_by_hand() {
    let m0 = DiagonalInertia([0.3, 0.05]);
    let m_true = [0.33, 0.06];
    let truth = InertiaFn(move |_q: &[f64; 2]| [[m_true[0], 0.0], [0.0, m_true[1]]]);
    let tau = [50.0, 20.0];
    let drive = Drive::new(1e-3, tau).unwrap();
    let f = PpfParams::<f64, 2>::default();
    let mut inp = FeasibilityInputs::new(&m0, ConfigGrid::single([0.0; 2]), drive, f);
    inp.inertia = InertiaUncertainty::Known(&truth);
    let fr = StribeckFriction {
        coulomb: 1.0,
        stiction: 1.5,
        viscous: 0.5,
        stribeck_velocity: 10.0,
        ..StribeckFriction::default()
    };
    inp.loads.velocity_max = [4.0; 2];
    inp.loads.gravity = [2.0, 1.0];
    inp.loads.coriolis = [0.5, 0.2];
    inp.loads.friction = [fr; 2];
    inp.loads.disturbance = [3.0, 1.0];
    inp.loads.disturbance_step = [2.0, 1.0];
    inp.reference.acceleration = [5.0, 8.0];
    inp.initial_error = [0.1, -0.05];
    inp.initial_error_rate = [-1.0, 0.5];
    let r = report(&inp);
    let d = &r.derived;
    let friction = 1.0 + 0.5 * (-0.4f64).exp() + 0.5 * 4.0; // F(v_max) > F_s here
    let load = [2.0 + friction + 0.5 + 3.0, 1.0 + friction + 0.2 + 1.0];
    let (psi0, psi_inf, psi_dot0) = (0.9 * 0.35, 0.9 * 0.01, 5.0 * 0.9 * 0.34);
    let room = 0.5 * psi_inf;
    for i in 0..2 {
        let (m, m0i) = (m_true[i], [0.3, 0.05][i]);
        assert!(close(d.load[i], load[i]), "n̄ {i}");
        assert!(close(d.phi_max[i], (1.0 / m - 1.0 / m0i).abs() * tau[i] + load[i] / m), "Φ̄ {i}");
        let a_max = (tau[i] + load[i]) / m;
        assert!(close(d.accel_max[i], a_max), "a_max {i}");
        assert!(close(
            row(&r, "F1", "torque along the reference, worst", i).lhs,
            m * inp.reference.acceleration[i] + load[i]
        ));
        // F2: the closing side of the funnel's start
        let (e0, de0) = (inp.initial_error[i], inp.initial_error_rate[i]);
        let mut a_req = 0.0f64;
        for (gap, rate) in [(psi0 - e0, -psi_dot0 - de0), (psi0 + e0, -psi_dot0 + de0)] {
            if rate < 0.0 {
                a_req = a_req.max(rate * rate / (2.0 * gap));
            }
        }
        a_req += 5.0 * psi_dot0;
        assert!(close(d.demand[i], a_req), "A_req {i}: {} vs {a_req}", d.demand[i]);
        let f2 = row(&r, "F2", "torque for the funnel", i);
        assert!(close(f2.lhs, m * (inp.reference.acceleration[i] + a_req) + load[i]) && f2.pass == (f2.lhs <= tau[i]));
        let f3 = row(&r, "F3", "inter-sample", i);
        assert!(close(f3.lhs, 0.5 * (a_max + inp.reference.acceleration[i]) * 1e-6) && close(f3.rhs, room));
        // F5: a Coulomb reversal is a jump 2 F_s / M, seen 2 samples late, pushed back by the torque margin
        let dphi = 2.0 * 1.5 / m;
        let a_pb = (tau[i] - (m * inp.reference.acceleration[i] + load[i])) / m;
        assert!(close(d.coulomb_jump[i], dphi) && close(d.push_back[i][0], a_pb));
        let td = 2e-3;
        let x = 0.5 * dphi * td * td + (dphi * td).powi(2) / (2.0 * (a_pb - dphi));
        assert!(close(row(&r, "F5", "Coulomb reversal excursion, worst", i).lhs, x));
        assert!(close(d.disturbance_jump[i], inp.loads.disturbance_step[i] / m));
    }
    assert!(close(d.eigen[0], 0.05) && close(d.eigen[1], 0.3) && close(d.eigen[2], 6.0));
    assert!(close(d.high_gain, 0.05 / 0.06), "sym(M⁻¹M0) of a diagonal robot is diag(M0/M)");
    // the binding row is the one with the smallest relative margin
    let b = r.binding().unwrap();
    assert!(r.rows.iter().filter(|x| x.check != "F0").all(|x| x.relative_margin() >= b.relative_margin()));
    assert!(format!("{r}").contains("binding:"));
}

#[test]
fn family_bounds_and_a_clamped_law_enter_the_rows_as_written() {
    // A one-joint robot whose family's inertia reaches 0.4 and whose M⁻¹ reaches 1/0.25
    // (docs/design.md §2): the rows use those, not the grid's M0 = 0.3.
    let m0 = DiagonalInertia([0.3]);
    let drive = Drive::new(1e-3, [50.0]).unwrap();
    let mut inp = FeasibilityInputs::new(&m0, ConfigGrid::single([0.0]), drive, PpfParams::<f64, 1>::default());
    let fr = StribeckFriction { coulomb: 2.0, stiction: 2.0, viscous: 0.0, ..StribeckFriction::default() };
    inp.loads.velocity_max = [1.0];
    inp.loads.gravity = [3.0];
    inp.loads.friction = [fr];
    inp.loads.disturbance_step = [1.5];
    inp.reference.acceleration = [10.0];
    let (m_hi, minv_hi) = (0.4, 1.0 / 0.25);
    inp.inertia_bounds =
        Some(ppsmc_sim::feasibility::InertiaBounds { max_abs: [[m_hi]], inverse_max_abs: [[minv_hi]] });
    let r = report(&inp);
    let d = &r.derived;
    let load = d.load[0];
    assert!(close(load, 3.0 + 2.0), "n̄ = gravity + Coulomb");
    assert!(close(row(&r, "F1", "torque along the reference, worst", 0).lhs, m_hi * 10.0 + load));
    let a_max = minv_hi * (50.0 + load);
    assert!(close(d.accel_max[0], a_max));
    assert!(close(d.coulomb_jump[0], 2.0 * 2.0 * minv_hi) && close(d.disturbance_jump[0], 1.5 * minv_hi));
    // F3 without a law: the error can grow at a_max between samples.
    let ts2 = 1e-6;
    assert!(close(row(&r, "F3", "inter-sample", 0).lhs, 0.5 * (a_max + 10.0) * ts2));
    // A funnel law clamping its command at 100 rad/s², with an observer error of 20: at most 120.
    inp.laws.funnel = Some(ppsmc::controller::funnel::FunnelParams { accel_limit: [100.0], ..Default::default() });
    inp.observer.error = [20.0];
    let r = report(&inp);
    assert!(close(row(&r, "F3", "inter-sample", 0).lhs, 0.5 * (100.0 + 20.0 + 10.0) * ts2));
    // A clamp above a_max changes nothing.
    inp.laws.funnel = Some(ppsmc::controller::funnel::FunnelParams { accel_limit: [1e6], ..Default::default() });
    let r = report(&inp);
    assert!(close(row(&r, "F3", "inter-sample", 0).lhs, 0.5 * (a_max + 10.0) * ts2));
}

fn arm() -> TwoLinkArm<NoDisturbance> {
    TwoLinkArm::new(TwoLinkArmParams::default(), NoDisturbance).unwrap()
}

/// The paper's arm with its gravity, Coriolis and friction bounds at `v_max` (no disturbance).
fn arm_inputs<'a>(links: &'a TwoLink<f64>, truth: &'a dyn InertiaModel<f64, 2>, v: f64) -> FeasibilityInputs<'a, 2> {
    let grid = ConfigGrid::tensor([(0.0, 0.0), (-core::f64::consts::PI, core::f64::consts::PI)], [1, 721]);
    let mut inp = FeasibilityInputs::new(links, grid, Drive::default(), PpfParams::default());
    inp.inertia = InertiaUncertainty::Known(truth);
    inp.loads.velocity_max = [v; 2];
    inp.loads.gravity = [(links.p4 + links.p5) * links.g, links.p5 * links.g];
    inp.loads.coriolis = [3.0 * links.p3 * v * v, links.p3 * v * v];
    inp.loads.friction = [StribeckFriction::default(); 2];
    inp
}

#[test]
fn a_max_and_f3_bound_a_saturated_run_of_the_arm() {
    let plant = arm();
    let links = plant.links();
    let truth = InertiaFn(|q: &[f64; 2]| plant.true_inertia(q));
    let v_max = 8.0;
    let r = report(&arm_inputs(&links, &truth, v_max));
    let a_max = r.derived.accel_max;
    // Bang-bang torque ±50 N·m on both joints, driving each velocity towards ±1 rad/s (targets
    // toggled at different rates): saturated at every sample, |q̇| stays below v_max.
    let ts = 1e-3;
    let mut x: ArmState = JointState { q: [0.3, -0.7], dq: [0.0; 2] }.into();
    let (mut acc, mut step) = ([0.0f64; 2], [0.0f64; 2]);
    let (mut q_prev, mut dq_prev) = (x.q, x.dq);
    for k in 0..4000 {
        let xk = plant.measure(&x);
        let target = [if (k / 70) % 2 == 0 { 1.0 } else { -1.0 }, if (k / 110) % 2 == 0 { -1.0 } else { 1.0 }];
        let tau: [f64; 2] = core::array::from_fn(|i| if xk.dq[i] < target[i] { 50.0 } else { -50.0 });
        let a = plant.acceleration(k as f64 * ts, &xk, &tau);
        for i in 0..2 {
            assert!(xk.dq[i].abs() <= v_max, "the run left the velocity bound: {xk:?}");
            acc[i] = acc[i].max(a[i].abs());
        }
        for j in 0..10 {
            x = rk4_step(&plant, k as f64 * ts + j as f64 * 1e-4, 1e-4, &x, &tau);
        }
        // the one-sample change of e (reference held) beyond its linear part
        for i in 0..2 {
            step[i] = step[i].max((x.q[i] - q_prev[i] - ts * dq_prev[i]).abs());
        }
        (q_prev, dq_prev) = (x.q, x.dq);
    }
    for i in 0..2 {
        assert!(acc[i] <= a_max[i], "joint {i}: |q̈| = {} > a_max = {}", acc[i], a_max[i]);
        let f3 = row(&r, "F3", "inter-sample", i);
        assert!(step[i] <= f3.lhs, "joint {i}: one-sample change {} > F3's {}", step[i], f3.lhs);
    }
}

#[test]
fn f1_bounds_the_torque_of_ideal_tracking() {
    let plant = arm();
    let links = plant.links();
    let truth = InertiaFn(|q: &[f64; 2]| plant.true_inertia(q));
    let mut inp = arm_inputs(&links, &truth, 4.0);
    // q_d = (sin t + cos 2t, sin 2t + cos t): |q̈_d| ≤ 5, |q̇_d| ≤ 3
    inp.reference.acceleration = [5.0; 2];
    let r = report(&inp);
    let mut worst = [0.0f64; 2];
    for k in 0..20_000 {
        let t = k as f64 * 1e-3;
        let q = [t.sin() + (2.0 * t).cos(), (2.0 * t).sin() + t.cos()];
        let dq = [t.cos() - 2.0 * (2.0 * t).sin(), 2.0 * (2.0 * t).cos() - t.sin()];
        let ddq = [-t.sin() - 4.0 * (2.0 * t).cos(), -4.0 * (2.0 * t).sin() - t.cos()];
        let mq = mat_vec(&plant.true_inertia(&q), &ddq);
        let c = mat_vec(&links.coriolis(&q, &dq), &dq);
        let g = links.gravity(&q);
        let tf = plant.friction_torque(&dq);
        for i in 0..2 {
            worst[i] = worst[i].max((mq[i] + c[i] + g[i] - tf[i]).abs());
        }
    }
    for i in 0..2 {
        let f1 = row(&r, "F1", "torque along the reference, worst", i);
        assert!(worst[i] <= f1.lhs, "joint {i}: ideal tracking needs {} > F1's bound {}", worst[i], f1.lhs);
    }
}

#[test]
fn the_relative_inertia_bound_covers_the_known_one() {
    let plant = arm();
    let links = plant.links();
    let truth = InertiaFn(|q: &[f64; 2]| plant.true_inertia(q));
    let known = report(&arm_inputs(&links, &truth, 4.0));
    // δ_M = max_q ‖L⁻¹ (M − M0) L⁻ᵀ‖ with M0 = L Lᵀ
    let mut delta = 0.0f64;
    for q in &ConfigGrid::tensor([(0.0, 0.0), (-3.2, 3.2)], [1, 721]).0 {
        let m0 = links.inertia(q);
        let m = plant.true_inertia(q);
        let l = cholesky(&m0).unwrap();
        let mut s = [[0.0; 2]; 2];
        for j in 0..2 {
            let col = cholesky_solve(&l, &[m[0][j] - m0[0][j], m[1][j] - m0[1][j]]);
            s[0][j] = col[0];
            s[1][j] = col[1];
        }
        // L⁻¹ΔM L⁻ᵀ has the spectrum of M0⁻¹ΔM
        let tr = s[0][0] + s[1][1];
        let det = s[0][0] * s[1][1] - s[0][1] * s[1][0];
        let lam = 0.5 * tr + (0.25 * tr * tr - det).max(0.0).sqrt();
        delta = delta.max(lam.abs());
    }
    let mut rel_inp = arm_inputs(&links, &truth, 4.0);
    rel_inp.inertia = InertiaUncertainty::Relative(delta);
    let relative = report(&rel_inp);
    for i in 0..2 {
        assert!(relative.derived.phi_max[i] >= known.derived.phi_max[i], "Φ̄ {i}");
        assert!(relative.derived.accel_max[i] >= known.derived.accel_max[i], "a_max {i}");
        for j in 0..2 {
            assert!(relative.derived.true_abs_max[i][j] >= known.derived.true_abs_max[i][j], "|M_{i}{j}|");
        }
    }
}

#[test]
fn jacobi_eigenvalues_of_the_arm_match_the_closed_form() {
    let links = TwoLink::<f64>::paper();
    for q in &ConfigGrid::tensor([(0.0, 0.0), (-3.2, 3.2)], [1, 3600]).0 {
        let m = links.inertia(q);
        let (tr, det) = (m[0][0] + m[1][1], m[0][0] * m[1][1] - m[0][1] * m[1][0]);
        let disc = (0.25 * tr * tr - det).sqrt();
        let ev = sym_eigenvalues(&m);
        assert!(close(ev[0], 0.5 * tr - disc) && close(ev[1], 0.5 * tr + disc), "{q:?}: {ev:?}");
    }
}

/// `ppsmc check --feasibility FILE`: the report of a scenario file is the report of the same
/// inputs built by hand (the file's arm, reference, initial state, period, torque limit and
/// funnel), a torque limit written in the file reaches F1–F2, a funnel controller brings its own
/// F6 rows, and a plant that is not the two-link arm is refused by name.
#[cfg(feature = "scenario")]
#[test]
fn the_report_of_a_scenario_file_is_built_from_the_file() {
    use ppsmc_sim::feasibility::{ObserverBounds, TwoLinkBounds};
    use ppsmc_sim::scenario::{Scenario, feasibility_report as scenario_report};
    use ppsmc_sim::signal::JointSignals;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper_rmse_match.toml");
    let s = Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let r = scenario_report(&s, 4.0, 20.0).unwrap();

    let spec = s.spec::<2>().unwrap();
    let plant = s.two_link_arm().unwrap();
    let links = plant.links();
    let truth = InertiaFn(|q: &[f64; 2]| plant.true_inertia(q));
    let reference = JointSignals(spec.reference.clone());
    let b = TwoLinkBounds::of(&plant, &reference, ([1.2, 0.8], [0.0; 2]), 20.0, 1e-3, 4.0);
    let grid = ConfigGrid::tensor([(0.0, 0.0), (-core::f64::consts::PI, core::f64::consts::PI)], [1, 721]);
    let mut inp = FeasibilityInputs::new(&links, grid, Drive::new(1e-3, [50.0; 2]).unwrap(), PpfParams::default());
    inp.inertia = InertiaUncertainty::Known(&truth);
    b.apply(&mut inp);
    inp.observer = ObserverBounds { error: [20.0; 2], rate: None, bandwidth: None };
    let by_hand = report(&inp);
    assert_eq!(format!("{r}"), format!("{by_hand}"));
    assert!(r.rows.iter().all(|x| x.check != "F6"), "the paper's controller has no F6 law");
    // the initial error of the file (q(0) − q_d(0) = (1.2 − 1, 0.8 − 1)) is what F2 starts from
    assert!(close(b.initial_error[0], 0.2) && close(b.initial_error[1], -0.2));

    // 20 N·m in the file: F2 of joint 1 (44 N·m needed at 50) fails against the file's limit
    let tight = s.with("torque_limit", toml::Value::Array(vec![20.0.into(), 20.0.into()])).unwrap();
    let rt = scenario_report(&tight, 4.0, 20.0).unwrap();
    let f2 = row(&rt, "F2", "torque for the funnel", 0);
    assert!(f2.rhs == 20.0 && !f2.pass && row(&r, "F2", "torque for the funnel", 0).pass);
    assert!(!rt.guaranteed());

    // a funnel controller: its own conditions appear as F6
    let mut doc = s.document().clone();
    doc.insert("controller".into(), toml::Value::Table(toml::toml! { kind = "funnel_rd2" }));
    let f = s.rebuild(doc).unwrap_or_else(|e| panic!("{e}"));
    assert!(scenario_report(&f, 4.0, 20.0).unwrap().rows.iter().any(|x| x.check == "F6"));

    // bad arguments and other plants are named errors
    assert!(scenario_report(&s, f64::NAN, 20.0).unwrap_err().to_string().contains("--velocity-max"));
    assert!(scenario_report(&s, 4.0, -1.0).unwrap_err().to_string().contains("--observer-error"));
    let panda = Scenario::load(&path.with_file_name("panda.toml")).unwrap_or_else(|e| panic!("{e}"));
    assert!(scenario_report(&panda, 4.0, 20.0).unwrap_err().to_string().contains("plant.kind"));
}

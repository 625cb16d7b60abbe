//! The pre-run feasibility report (`docs/funnel_control.md` §4): given the torque limit, the
//! period, the funnel and bounds on the model error, friction, disturbance and velocity, can the
//! prescribed bound `|e_i| < ε_i ρ(t)` be kept, and which assumption binds?
//!
//! ```
//! use ppsmc::model::DiagonalInertia;
//! use ppsmc::{Drive, PpfParams};
//! use ppsmc_sim::feasibility::{ConfigGrid, FeasibilityInputs, InertiaUncertainty, report};
//!
//! // A decoupled 2-joint robot with a 10 % inertia error, Table 2's funnel at 1 kHz, ±50 N·m.
//! let m0 = DiagonalInertia([0.3, 0.05]);
//! let mut inputs = FeasibilityInputs::new(&m0, ConfigGrid::single([0.0; 2]), Drive::default(), PpfParams::default());
//! inputs.inertia = InertiaUncertainty::Relative(0.1);
//! inputs.reference.acceleration = [5.0, 0.0];
//! let r = report(&inputs);
//! println!("{r}");                                  // the table
//! let f1 = r.rows.iter().find(|row| row.check == "F1" && row.joint == Some(0)).unwrap();
//! assert!(f1.pass && (f1.lhs - 0.3 * 1.1 * 5.0).abs() < 1e-9); // max|M_11|·|q̈_d| (no loads given)
//! assert!(r.binding().is_some());
//! ```
//!
//! The analysis runs over a grid of configurations (`M0(q)`, `M(q)`, their inverses and the
//! eigenvalues of `M0` at each point, fixed-size linear algebra on the stack: for `N ≤ 7` the
//! Jacobi eigenvalues of `ppsmc::linalg::sym_eigenvalues` beat a general dense library by an order
//! of magnitude, `docs/funnel_control.md` §4.3). The rows:
//!
//! | row | inequality | binds on |
//! |---|---|---|
//! | F0 | `Φ̄`, `a_max`, `λ(M0)`, `λ_min(sym(M⁻¹M0)) > 0` | information; the high-gain property |
//! | F1 | `Σ_j max|M_ij||q̈_d,j| + n̄_i ≤ τ_max,i` (and along the reference, if given) | torque limit vs reference and loads |
//! | F2 | `Σ_j max|M_ij|(|q̈_d,j| + A_req,j) + n̄_i ≤ τ_max,i` | torque limit vs the funnel's start |
//! | F3 | `Ts v̄_e + ½ a_e Ts² ≤ (1 − w̄) ψ_∞` | sampling period vs funnel width |
//! | F4 | observer rate, catch-up `≤ 1/a`, stiffness `√(ΔΦ/((1 − w̄)ψ_∞)) ≤ 0.3/Ts` | observer; Coulomb reversals |
//! | F5 | `½ΔΦT_d² + (ΔΦT_d)²/(2(A_pb − ΔΦ)) ≤ (1 − w̄)ψ_∞` for reversals and disturbance steps | torque margin at jumps of Φ |
//! | F6 | the laws' own conditions: §1.5 window, §2.3 S0–S4, §3.3 C0–C3 | per law |

use ppsmc::controller::funnel::{FunnelParams, stiffness_window};
use ppsmc::controller::funnel_constrained::{ConstrainedBounds, ConstrainedFunnelParams, feasibility};
use ppsmc::controller::funnel_sampled::{SampledFunnelParams, SamplingBounds, sampling_condition};
use ppsmc::linalg::{Matrix, cholesky, cholesky_solve, sym_eigenvalues};
use ppsmc::{Drive, InertiaModel, PpfParams};
use std::fmt;

use crate::plant::Disturbance;
use crate::plant::friction::StribeckFriction;
use crate::plant::two_link_arm::TwoLinkArm;
use crate::trajectory::Trajectory;
use ppsmc::linalg::{mat_vec, spd_solve};

/// A closure as an [`InertiaModel`] (e.g. a plant's true inertia for [`InertiaUncertainty::Known`]).
pub struct InertiaFn<F>(pub F);

impl<const N: usize, F: Fn(&[f64; N]) -> Matrix<f64, N>> InertiaModel<f64, N> for InertiaFn<F> {
    fn inertia(&self, q: &[f64; N]) -> Matrix<f64, N> {
        (self.0)(q)
    }
}

/// What is known of the true inertia `M(q)`.
pub enum InertiaUncertainty<'a, const N: usize> {
    /// `M = M0` (no inertia error).
    None,
    /// `M0^{−1/2} M M0^{−1/2} ∈ [1 − δ_M, 1 + δ_M]`, `0 ≤ δ_M < 1`.
    Relative(f64),
    /// The true `M(q)` itself (a simulated plant).
    Known(&'a dyn InertiaModel<f64, N>),
}

/// Bounds of the true inertia computed elsewhere (e.g. by `ppsmc_dynamics::bounds::chain_bounds`
/// over a model family): when given, they replace the grid's `max|M_ij|` and `max|(M⁻¹)_ij|`.
///
/// ```
/// use ppsmc::model::DiagonalInertia;
/// use ppsmc::{Drive, PpfParams};
/// use ppsmc_sim::feasibility::{ConfigGrid, FeasibilityInputs, InertiaBounds, report};
///
/// let m0 = DiagonalInertia([0.3]);
/// let mut inputs = FeasibilityInputs::new(&m0, ConfigGrid::single([0.0]), Drive::<f64, 1>::default(), PpfParams::default());
/// inputs.reference.acceleration = [10.0];
/// // A family whose inertia reaches 0.5 kg·m²: F1 needs 0.5 · 10 N·m.
/// inputs.inertia_bounds = Some(InertiaBounds { max_abs: [[0.5]], inverse_max_abs: [[1.0 / 0.25]] });
/// let r = report(&inputs);
/// let f1 = r.rows.iter().find(|row| row.check == "F1").unwrap();
/// assert!((f1.lhs - 5.0).abs() < 1e-12);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InertiaBounds<const N: usize> {
    /// `max |M_ij|` over the configurations and the family.
    pub max_abs: Matrix<f64, N>,
    /// `max |(M⁻¹)_ij|` over the configurations and the family.
    pub inverse_max_abs: Matrix<f64, N>,
}

/// The configurations the inertia is evaluated at.
#[derive(Clone, Debug, PartialEq)]
pub struct ConfigGrid<const N: usize>(pub Vec<[f64; N]>);

impl<const N: usize> ConfigGrid<N> {
    /// One configuration (a model that does not depend on `q`).
    pub fn single(q: [f64; N]) -> Self {
        Self(vec![q])
    }

    /// The tensor grid of `points[i]` evenly spaced values in `[lo_i, hi_i]` per joint (a joint
    /// with 1 point sits at `lo_i`): e.g. for a serial arm whose `M0` does not depend on the base
    /// joint, one point for joint 1. At most 10⁶ points (the count is clamped joint by joint).
    pub fn tensor(ranges: [(f64, f64); N], points: [usize; N]) -> Self {
        let mut pts = points.map(|p| p.max(1));
        while pts.iter().product::<usize>() > 1_000_000 {
            let i = (0..N).max_by_key(|&i| pts[i]).unwrap_or(0);
            pts[i] = (pts[i] / 2).max(1);
        }
        let total: usize = pts.iter().product();
        let grid = (0..total)
            .map(|mut k| {
                core::array::from_fn(|i| {
                    let (lo, hi) = ranges[i];
                    let j = k % pts[i];
                    k /= pts[i];
                    if pts[i] == 1 { lo } else { lo + (hi - lo) * j as f64 / (pts[i] - 1) as f64 }
                })
            })
            .collect();
        Self(grid)
    }
}

/// Bounds on the desired trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceBounds<const N: usize> {
    /// `max |q̇_d,i|` (rad/s).
    pub velocity: [f64; N],
    /// `max |q̈_d,i|` (rad/s²).
    pub acceleration: [f64; N],
    /// `max |q⃛_d,i|` (rad/s³).
    pub jerk: [f64; N],
}

/// Bounds on everything but `M q̈ = τ` (eq 9), each a torque per joint (N·m) at `|q̇| ≤ v_max`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadBounds<const N: usize> {
    /// Velocity bound `v_max` (rad/s) of the workspace.
    pub velocity_max: [f64; N],
    /// `max |G_i(q)|`.
    pub gravity: [f64; N],
    /// `max |[C(q, q̇) q̇]_i|` for `|q̇_j| ≤ v_max,j`.
    pub coriolis: [f64; N],
    /// Friction per joint (its magnitude is maximised over `|v| ≤ v_max`).
    pub friction: [StribeckFriction; N],
    /// `max |τ_d,i|`.
    pub disturbance: [f64; N],
    /// The largest step of `τ_d,i` (a pulse edge), for F5.
    pub disturbance_step: [f64; N],
}

/// What the controller's estimate of Φ can do.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObserverBounds<const N: usize> {
    /// `D_i ≥ |Φ_i − Φ̂_i|` between jumps of Φ (rad/s²); for a model-free law use F0's `Φ̄`.
    pub error: [f64; N],
    /// A rate-limited (sliding-mode) observer's gain `g_i` (rad/s³): it follows a jump `ΔΦ` in `ΔΦ/g`.
    pub rate: Option<[f64; N]>,
    /// A linear observer's bandwidth `L_i` (1/s): it follows a jump in `3/L` (95 %).
    pub bandwidth: Option<[f64; N]>,
}

/// Quantities of a nominal run along the reference, if the caller has them (e.g. from the plant's
/// inverse dynamics along `q_d`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AlongReference<const N: usize> {
    /// `max |M q̈_d + C q̇_d + G + F(q̇_d) − τ_d|` (N·m).
    pub torque: [f64; N],
    /// `max |Φ|` (rad/s²).
    pub phi: [f64; N],
    /// `max |Φ̇|` away from jumps (rad/s³).
    pub phi_rate: [f64; N],
}

/// The laws whose own conditions F6 evaluates.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Laws<const N: usize> {
    /// [`ppsmc::controller::FunnelRd2`]: §1.5's stiffness window.
    pub funnel: Option<FunnelParams<f64, N>>,
    /// [`ppsmc::controller::SampledFunnel`]: §2.3's S0–S4.
    pub sampled: Option<SampledFunnelParams<f64, N>>,
    /// [`ppsmc::controller::ConstrainedFunnel`]: §3.3's C0–C3.
    pub constrained: Option<ConstrainedFunnelParams<f64, N>>,
}

/// Everything [`report`] needs (`docs/funnel_control.md` §4 inputs).
pub struct FeasibilityInputs<'a, const N: usize> {
    /// The controller's nominal `M0(q)`.
    pub model: &'a dyn InertiaModel<f64, N>,
    /// What is known of the true `M(q)`.
    pub inertia: InertiaUncertainty<'a, N>,
    /// Entrywise bounds of `M` and `M⁻¹` over a family (`None`: from `inertia` on the grid).
    pub inertia_bounds: Option<InertiaBounds<N>>,
    /// Where `M0` and `M` are evaluated.
    pub grid: ConfigGrid<N>,
    /// Period and torque limit.
    pub drive: Drive<f64, N>,
    /// The prescribed funnel.
    pub funnel: PpfParams<f64, N>,
    /// `e(0) = q(0) − q_d(0)`.
    pub initial_error: [f64; N],
    /// `ė(0)`.
    pub initial_error_rate: [f64; N],
    /// The desired trajectory.
    pub reference: ReferenceBounds<N>,
    /// Loads.
    pub loads: LoadBounds<N>,
    /// Encoder resolution `Δ` (rad; 0: none).
    pub encoder_resolution: f64,
    /// Position noise bound (rad).
    pub position_noise: f64,
    /// Error velocity at a sample near the boundary, `v̄_e` of F3 (rad/s).
    pub error_rate_at_sample: [f64; N],
    /// The observer.
    pub observer: ObserverBounds<N>,
    /// The largest fill `w̄ = |e|/ψ` the law keeps at samples (F3–F5).
    pub fill: f64,
    /// Samples of actuation delay (0: the torque of `t_k` acts on `[t_k, t_{k+1})`).
    pub delay: usize,
    /// Along the reference, if known.
    pub along_reference: Option<AlongReference<N>>,
    /// Laws for F6.
    pub laws: Laws<N>,
}

impl<'a, const N: usize> FeasibilityInputs<'a, N> {
    /// Inputs with no inertia error, no loads, no reference motion, no initial error, an ideal
    /// observer, fill 0.5 and no delay; set what is known with struct updates.
    pub fn new(
        model: &'a dyn InertiaModel<f64, N>,
        grid: ConfigGrid<N>,
        drive: Drive<f64, N>,
        funnel: PpfParams<f64, N>,
    ) -> Self {
        let z = [0.0; N];
        Self {
            model,
            inertia: InertiaUncertainty::None,
            inertia_bounds: None,
            grid,
            drive,
            funnel,
            initial_error: z,
            initial_error_rate: z,
            reference: ReferenceBounds { velocity: z, acceleration: z, jerk: z },
            loads: LoadBounds {
                velocity_max: z,
                gravity: z,
                coriolis: z,
                friction: [StribeckFriction::none(); N],
                disturbance: z,
                disturbance_step: z,
            },
            encoder_resolution: 0.0,
            position_noise: 0.0,
            error_rate_at_sample: z,
            observer: ObserverBounds { error: z, rate: None, bandwidth: None },
            fill: 0.5,
            delay: 0,
            along_reference: None,
            laws: Laws::default(),
        }
    }
}

/// One inequality of the report.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// `"F0"` … `"F6"`.
    pub check: &'static str,
    /// What is compared.
    pub what: String,
    /// 0-based joint, if per joint.
    pub joint: Option<usize>,
    /// Left-hand side (needed).
    pub lhs: f64,
    /// Right-hand side (available).
    pub rhs: f64,
    /// Unit of both sides.
    pub unit: &'static str,
    /// The inequality holds.
    pub pass: bool,
    /// Where it is worst (a time or a configuration).
    pub worst: String,
    /// The assumption this row rests on (what binds if it fails).
    pub assumption: &'static str,
    /// Part of a sufficient condition for the guarantee (F1–F3 and the laws' conditions).
    pub guarantee: bool,
}

impl Row {
    /// `rhs − lhs`.
    pub fn margin(&self) -> f64 {
        self.rhs - self.lhs
    }
    /// `(rhs − lhs)/|rhs|`, `−∞` for a non-finite failing row.
    pub fn relative_margin(&self) -> f64 {
        let m = (self.rhs - self.lhs) / self.rhs.abs().max(f64::MIN_POSITIVE);
        if m.is_finite() {
            m
        } else if self.pass {
            f64::INFINITY
        } else {
            f64::NEG_INFINITY
        }
    }
}

/// Per-joint quantities derived on the grid (F0 and the inputs of the other rows).
#[derive(Clone, Debug, PartialEq)]
pub struct Derived<const N: usize> {
    /// Lumped torque bound `n̄_i = Ḡ + max|F| + C̄ + d̄` (N·m).
    pub load: [f64; N],
    /// `Φ̄_i`, the a-priori bound on Φ with `|τ| ≤ τ_max` (rad/s²).
    pub phi_max: [f64; N],
    /// `a_max,i = max_q Σ_j |M⁻¹_ij|(τ_max,j + n̄_j)` (rad/s²).
    pub accel_max: [f64; N],
    /// `min_q λ_min(M0)`, `max_q λ_max(M0)` and the largest condition number.
    pub eigen: [f64; 3],
    /// `min_q λ_min(sym(M⁻¹ M0))` (the high-gain property; known `M` only, else NaN).
    pub high_gain: f64,
    /// `max_q |M0_ij|`.
    pub nominal_abs_max: Matrix<f64, N>,
    /// `max_q |M_ij|`.
    pub true_abs_max: Matrix<f64, N>,
    /// `A_req,i` of F2 (rad/s²).
    pub demand: [f64; N],
    /// `A_pb,i`: torque-margin acceleration, worst case and along the reference (rad/s²).
    pub push_back: [[f64; 2]; N],
    /// Jump of `Φ_i` at a Coulomb reversal (worst joint reversing) (rad/s²).
    pub coulomb_jump: [f64; N],
    /// Jump of `Φ_i` at the largest disturbance step (rad/s²).
    pub disturbance_jump: [f64; N],
}

/// The result of [`report`].
#[derive(Clone, Debug, PartialEq)]
pub struct FeasibilityReport<const N: usize> {
    /// One row per inequality and joint.
    pub rows: Vec<Row>,
    /// What the rows are computed from.
    pub derived: Derived<N>,
}

impl<const N: usize> FeasibilityReport<N> {
    /// The row with the smallest relative margin: the most violated one if any fails, else the
    /// tightest one (F0 excluded).
    pub fn binding(&self) -> Option<&Row> {
        self.rows.iter().filter(|r| r.check != "F0").min_by(|a, b| a.relative_margin().total_cmp(&b.relative_margin()))
    }

    /// The bound is guaranteed: F1–F3 pass and every condition of at least one law of F6 passes.
    pub fn guaranteed(&self) -> bool {
        let base = self.rows.iter().filter(|r| matches!(r.check, "F1" | "F2" | "F3")).all(|r| r.pass);
        let law = |prefix: &str| {
            let rows: Vec<&Row> = self.rows.iter().filter(|r| r.check == "F6" && r.what.starts_with(prefix)).collect();
            !rows.is_empty() && rows.iter().filter(|r| r.guarantee).all(|r| r.pass)
        };
        base && (law("§2.3") || law("§3.3"))
    }

    /// Every row but F0 passes: no worst-case guarantee, but no check predicts a violation.
    pub fn practical(&self) -> bool {
        self.rows.iter().filter(|r| r.check != "F0").all(|r| r.pass)
    }
}

impl<const N: usize> fmt::Display for FeasibilityReport<N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let d = &self.derived;
        writeln!(f, "| check | joint | what | needed | available | margin | pass | worst at | binds on |")?;
        writeln!(f, "|---|---|---|---|---|---|---|---|---|")?;
        for r in &self.rows {
            let joint = r.joint.map_or("—".to_string(), |j| (j + 1).to_string());
            let pass = if r.check == "F0" {
                "—"
            } else if r.pass {
                "pass"
            } else {
                "**fail**"
            };
            writeln!(
                f,
                "| {} | {joint} | {} | {} {} | {} | {} | {pass} | {} | {} |",
                r.check,
                r.what,
                num(r.lhs),
                r.unit,
                num(r.rhs),
                num(r.margin()),
                r.worst,
                r.assumption
            )?;
        }
        writeln!(f)?;
        writeln!(
            f,
            "n̄ = {:?} N·m, Φ̄ = {:?} rad/s², a_max = {:?} rad/s², λ(M0) ∈ [{}, {}] (cond ≤ {}), A_req = {:?}, A_pb = {:?} rad/s²",
            d.load.map(round3),
            d.phi_max.map(round3),
            d.accel_max.map(round3),
            num(d.eigen[0]),
            num(d.eigen[1]),
            num(d.eigen[2]),
            d.demand.map(round3),
            d.push_back.map(|p| p.map(round3))
        )?;
        match self.binding() {
            Some(b) => writeln!(
                f,
                "binding: {} {} (joint {}): {} — margin {}",
                b.check,
                b.what,
                b.joint.map_or("—".to_string(), |j| (j + 1).to_string()),
                b.assumption,
                num(b.margin())
            )?,
            None => writeln!(f, "binding: —")?,
        }
        writeln!(
            f,
            "guaranteed: {}; no check predicts a violation: {}",
            if self.guaranteed() { "yes" } else { "no" },
            if self.practical() { "yes" } else { "no" }
        )
    }
}

fn round3(x: f64) -> f64 {
    if x.is_finite() && x != 0.0 {
        let p = 10f64.powi(2 - x.abs().log10().floor() as i32);
        (x * p).round() / p
    } else {
        x
    }
}

fn num(x: f64) -> String {
    if x.is_nan() {
        "—".into()
    } else if x.is_infinite() {
        if x > 0.0 { "∞".into() } else { "−∞".into() }
    } else if x != 0.0 && (x.abs() >= 1e5 || x.abs() < 1e-3) {
        format!("{x:.3e}")
    } else {
        format!("{}", round3(x))
    }
}

/// `A⁻¹` of an SPD matrix by Cholesky (NaN if not SPD).
fn spd_inverse<const N: usize>(a: &Matrix<f64, N>) -> Matrix<f64, N> {
    match cholesky(a) {
        Some(l) => {
            let mut inv = [[0.0; N]; N];
            for j in 0..N {
                let col = cholesky_solve(&l, &core::array::from_fn(|i| f64::from(u8::from(i == j))));
                for i in 0..N {
                    inv[i][j] = col[i];
                }
            }
            inv
        }
        None => [[f64::NAN; N]; N],
    }
}

fn fmt_q<const N: usize>(q: &[f64; N]) -> String {
    let parts: Vec<String> = q.iter().map(|v| format!("{v:.2}")).collect();
    format!("q = ({})", parts.join(", "))
}

/// The largest `|F(v)|` of a Stribeck friction over `|v| ≤ v_max` (including the breakaway limit).
fn friction_max(f: &StribeckFriction, v_max: f64) -> f64 {
    let mut m = f.stiction.max(f.coulomb);
    for k in 1..=200 {
        m = m.max(f.magnitude(v_max * k as f64 / 200.0).abs());
    }
    m
}

/// Inter-sample excursion after a jump `dphi` detected `td` later with push-back `a_pb` (§2.5 P2).
fn jump_excursion(dphi: f64, td: f64, a_pb: f64) -> f64 {
    if dphi <= 0.0 {
        0.0
    } else if a_pb > dphi {
        0.5 * dphi * td * td + (dphi * td).powi(2) / (2.0 * (a_pb - dphi))
    } else {
        f64::INFINITY
    }
}

/// Evaluates F0–F6 of `docs/funnel_control.md` §4 (see the module documentation).
pub fn report<const N: usize>(inp: &FeasibilityInputs<'_, N>) -> FeasibilityReport<N> {
    let ts = inp.drive.ts;
    let tau_max = inp.drive.torque_limit;
    let f = &inp.funnel;
    let psi0: [f64; N] = core::array::from_fn(|i| f.epsilon[i] * f.mu0);
    let psi_inf: [f64; N] = core::array::from_fn(|i| f.epsilon[i] * f.mu);
    let psi_dot0: [f64; N] = core::array::from_fn(|i| f.a * f.epsilon[i] * (f.mu0 - f.mu));
    let psi_ddot_max: [f64; N] = core::array::from_fn(|i| f.a * psi_dot0[i]);
    let l = &inp.loads;
    let load: [f64; N] = core::array::from_fn(|i| {
        l.gravity[i] + friction_max(&l.friction[i], l.velocity_max[i]) + l.coriolis[i] + l.disturbance[i]
    });
    let tau_norm = tau_max.iter().map(|t| t * t).sum::<f64>().sqrt();
    let load_norm = load.iter().map(|t| t * t).sum::<f64>().sqrt();

    // --- the grid ---
    let mut nominal_abs = [[0.0f64; N]; N];
    let mut true_abs = [[0.0f64; N]; N];
    let mut phi_max = [0.0f64; N];
    let mut accel_max = [0.0f64; N];
    let mut coulomb_jump = [0.0f64; N];
    let mut disturbance_jump = [0.0f64; N];
    let (mut lmin, mut lmax, mut cond) = (f64::INFINITY, 0.0f64, 0.0f64);
    let mut high_gain = f64::INFINITY;
    let mut worst_lmin = String::new();
    for q in &inp.grid.0 {
        let m0 = inp.model.inertia(q);
        let ev = sym_eigenvalues(&m0);
        let (lo, hi) = (ev[0], ev[N - 1]);
        if lo < lmin {
            worst_lmin = fmt_q(q);
        }
        lmin = lmin.min(lo);
        lmax = lmax.max(hi);
        cond = cond.max(hi / lo);
        let m0_inv = spd_inverse(&m0);
        let (m, m_inv, delta) = match &inp.inertia {
            InertiaUncertainty::None => (m0, m0_inv, None),
            InertiaUncertainty::Known(model) => {
                let m = model.inertia(q);
                (m, spd_inverse(&m), None)
            }
            InertiaUncertainty::Relative(d) => (m0, m0_inv, Some(*d)),
        };
        for i in 0..N {
            let mut phi = 0.0;
            let mut acc = 0.0;
            let mut cj = 0.0f64;
            let mut dj = 0.0;
            for j in 0..N {
                nominal_abs[i][j] = nominal_abs[i][j].max(m0[i][j].abs());
                let (m_ij, minv_ij) = match delta {
                    None => (m[i][j].abs(), m_inv[i][j].abs()),
                    // |M − M0| ≤ δ λ_max(M0), |M⁻¹ − M0⁻¹| ≤ δ/((1 − δ) λ_min(M0)) entrywise (spectral bounds)
                    Some(d) => (m[i][j].abs() + d * hi, m_inv[i][j].abs() + d / ((1.0 - d) * lo)),
                };
                true_abs[i][j] = true_abs[i][j].max(m_ij);
                if delta.is_none() {
                    phi += (m_inv[i][j] - m0_inv[i][j]).abs() * tau_max[j] + minv_ij * load[j];
                }
                acc += minv_ij * (tau_max[j] + load[j]);
                cj = cj.max(2.0 * l.friction[j].stiction.max(l.friction[j].coulomb) * minv_ij);
                dj += minv_ij * l.disturbance_step[j];
            }
            if let Some(d) = delta {
                let nominal: f64 = (0..N).map(|j| m0_inv[i][j].abs() * load[j]).sum();
                phi = d * (tau_norm + load_norm) / ((1.0 - d) * lo) + nominal;
            }
            phi_max[i] = phi_max[i].max(phi);
            accel_max[i] = accel_max[i].max(acc);
            coulomb_jump[i] = coulomb_jump[i].max(cj);
            disturbance_jump[i] = disturbance_jump[i].max(dj);
        }
        if let InertiaUncertainty::Known(_) = inp.inertia {
            // sym(M⁻¹ M0)
            let mut g = [[0.0; N]; N];
            for i in 0..N {
                for j in 0..N {
                    g[i][j] = (0..N).map(|k| m_inv[i][k] * m0[k][j]).sum();
                }
            }
            let s: Matrix<f64, N> = core::array::from_fn(|i| core::array::from_fn(|j| 0.5 * (g[i][j] + g[j][i])));
            high_gain = high_gain.min(sym_eigenvalues(&s)[0]);
        }
    }
    if !matches!(inp.inertia, InertiaUncertainty::Known(_)) {
        high_gain = f64::NAN;
    }
    if let Some(b) = &inp.inertia_bounds {
        true_abs = b.max_abs;
        for i in 0..N {
            let minv = &b.inverse_max_abs[i];
            accel_max[i] = (0..N).map(|j| minv[j] * (tau_max[j] + load[j])).sum();
            coulomb_jump[i] =
                (0..N).map(|j| 2.0 * l.friction[j].stiction.max(l.friction[j].coulomb) * minv[j]).fold(0.0, f64::max);
            disturbance_jump[i] = (0..N).map(|j| minv[j] * l.disturbance_step[j]).sum();
        }
    }

    let mut rows = Vec::new();
    let mut push =
        |check, what: String, joint, lhs: f64, rhs: f64, unit, pass: bool, worst: String, assumption, guarantee| {
            rows.push(Row { check, what, joint, lhs, rhs, unit, pass, worst, assumption, guarantee })
        };

    // --- F0 ---
    for i in 0..N {
        push(
            "F0",
            "Φ̄ a priori, |τ| ≤ τ_max".into(),
            Some(i),
            phi_max[i],
            f64::NAN,
            "rad/s²",
            true,
            String::new(),
            "inertia error, loads",
            false,
        );
        push(
            "F0",
            "a_max, fastest physical acceleration".into(),
            Some(i),
            accel_max[i],
            f64::NAN,
            "rad/s²",
            true,
            String::new(),
            "torque limit, inertia",
            false,
        );
    }
    push("F0", "λ_min(M0)".into(), None, lmin, f64::NAN, "kg·m²", true, worst_lmin, "nominal model", false);
    if high_gain.is_finite() {
        push(
            "F0",
            "λ_min(sym(M⁻¹M0)) > 0 (high-gain property)".into(),
            None,
            0.0,
            high_gain,
            "",
            high_gain > 0.0,
            String::new(),
            "inertia error",
            false,
        );
    }

    // --- F1 ---
    let spent: [f64; N] =
        core::array::from_fn(|i| (0..N).map(|j| true_abs[i][j] * inp.reference.acceleration[j]).sum::<f64>() + load[i]);
    for i in 0..N {
        push(
            "F1",
            "torque along the reference, worst case".into(),
            Some(i),
            spent[i],
            tau_max[i],
            "N·m",
            spent[i] <= tau_max[i],
            "any q".into(),
            "torque limit vs reference and loads",
            true,
        );
    }
    if let Some(a) = &inp.along_reference {
        for i in 0..N {
            push(
                "F1",
                "torque along the reference, actual".into(),
                Some(i),
                a.torque[i],
                tau_max[i],
                "N·m",
                a.torque[i] <= tau_max[i],
                "along q_d".into(),
                "torque limit vs reference and loads",
                false,
            );
        }
    }

    // --- F2 ---
    let demand: [f64; N] = core::array::from_fn(|i| {
        let (e0, de0) = (inp.initial_error[i], inp.initial_error_rate[i]);
        let mut a = 0.0f64;
        for (gap, gap_rate) in [(psi0[i] - e0, -psi_dot0[i] - de0), (psi0[i] + e0, -psi_dot0[i] + de0)] {
            if gap_rate < 0.0 && gap > 0.0 {
                a = a.max(gap_rate * gap_rate / (2.0 * gap));
            } else if gap <= 0.0 {
                a = f64::INFINITY;
            }
        }
        a + psi_ddot_max[i]
    });
    for i in 0..N {
        let need: f64 =
            (0..N).map(|j| true_abs[i][j] * (inp.reference.acceleration[j] + demand[j])).sum::<f64>() + load[i];
        push(
            "F2",
            "torque for the funnel's start (A_req)".into(),
            Some(i),
            need,
            tau_max[i],
            "N·m",
            need <= tau_max[i],
            "t = 0".into(),
            "torque limit vs funnel transient",
            true,
        );
    }
    let realistic = inp.along_reference.map(|a| a.torque);
    let push_back: [[f64; 2]; N] = core::array::from_fn(|i| {
        let pb = |spent: &[f64; N]| {
            (0..N)
                .map(|r| (tau_max[r] - spent[r]).max(0.0) / true_abs[r][i].max(f64::MIN_POSITIVE))
                .fold(f64::INFINITY, f64::min)
        };
        [pb(&spent), realistic.as_ref().map_or(f64::NAN, pb)]
    });

    // --- F3 ---
    let room: [f64; N] = core::array::from_fn(|i| (1.0 - inp.fill) * psi_inf[i]);
    for i in 0..N {
        // A law that clamps its commanded acceleration moves the error at most by that clamp
        // plus what its estimate of Φ misses (`observer.error`), if that is below a_max.
        let clamp = inp.laws.funnel.map_or(f64::INFINITY, |p| p.accel_limit[i] + inp.observer.error[i]);
        let a_e = accel_max[i].min(clamp) + inp.reference.acceleration[i];
        let lhs = ts * inp.error_rate_at_sample[i] + 0.5 * a_e * ts * ts;
        push(
            "F3",
            format!("inter-sample growth at fill {}", inp.fill),
            Some(i),
            lhs,
            room[i],
            "rad",
            lhs <= room[i],
            "a = a_max".into(),
            "sampling period vs funnel width",
            true,
        );
    }

    // --- F4 ---
    let omega_s = 0.3 / ts;
    for i in 0..N {
        if let (Some(g), Some(a)) = (inp.observer.rate, &inp.along_reference) {
            push(
                "F4",
                "observer rate vs smooth |Φ̇| along q_d".into(),
                Some(i),
                a.phi_rate[i],
                g[i],
                "rad/s³",
                a.phi_rate[i] <= g[i],
                "along q_d".into(),
                "observer",
                false,
            );
        }
        let dphi = coulomb_jump[i];
        let catch_up = match (inp.observer.rate, inp.observer.bandwidth) {
            (Some(g), _) => Some(dphi / g[i]),
            (None, Some(b)) => Some(3.0 / b[i]),
            _ => None,
        };
        if let Some(tc) = catch_up {
            push(
                "F4",
                "observer catch-up after a reversal vs 1/a".into(),
                Some(i),
                tc,
                1.0 / f.a,
                "s",
                tc <= 1.0 / f.a,
                "Coulomb reversal".into(),
                "observer",
                false,
            );
        }
        if dphi > 0.0 {
            let w = (dphi / room[i]).sqrt();
            push(
                "F4",
                "loop stiffness a reversal needs vs 0.3/Ts".into(),
                Some(i),
                w,
                omega_s,
                "rad/s",
                w <= omega_s,
                "Coulomb reversal".into(),
                "Coulomb friction (bounded Φ̇) and sampling",
                false,
            );
        }
    }

    // --- F5 ---
    let td = (2 + inp.delay) as f64 * ts;
    for i in 0..N {
        for (name, dphi) in [("Coulomb reversal", coulomb_jump[i]), ("disturbance step", disturbance_jump[i])] {
            if dphi <= 0.0 {
                continue;
            }
            for (k, label) in [(0, "worst-case"), (1, "along q_d")] {
                let a_pb = push_back[i][k];
                if a_pb.is_nan() {
                    continue;
                }
                let x = jump_excursion(dphi, td, a_pb);
                push(
                    "F5",
                    format!("{name} excursion, {label} push-back"),
                    Some(i),
                    x,
                    room[i],
                    "rad",
                    x <= room[i],
                    format!("ΔΦ = {}", num(dphi)),
                    "torque margin at jumps of Φ",
                    false,
                );
            }
        }
    }

    // --- F6 ---
    if let Some(p) = &inp.laws.funnel {
        let win = stiffness_window(p, f, &inp.drive, &inp.observer.error, inp.delay > 0);
        for (i, w) in win.iter().enumerate() {
            let c = w.loop_gain;
            let range = w.gamma_range.map_or("none".to_string(), |[a, b]| format!("γ ∈ [{}, {}]", num(a), num(b)));
            push(
                "F6",
                "§1.5 stiffness window (sampled barrier loop)".into(),
                Some(i),
                c.lhs,
                c.rhs,
                "",
                c.pass,
                range,
                "sampling period vs barrier gain",
                false,
            );
        }
    }
    // The torque the laws' feedforward `−Φ̂` spends: the actual along the reference if known,
    // else the worst-case load.
    let feedforward = inp.along_reference.map_or(load, |a| a.torque);
    if let Some(p) = &inp.laws.sampled {
        let b = SamplingBounds {
            phi_error: inp.observer.error,
            position_error: [0.5 * inp.encoder_resolution + inp.position_noise; N],
            ddq_d_max: inp.reference.acceleration,
            dddq_d_max: inp.reference.jerk,
            inertia_abs_max: nominal_abs,
            feedforward_torque: feedforward,
        };
        let r = sampling_condition(p, f, &inp.drive, &b);
        for (i, j) in r.joints.iter().enumerate() {
            for (c, k) in j.checks() {
                let assumption = match c {
                    ppsmc::controller::funnel_sampled::SamplingCondition::S4 => "torque limit (worst-case push)",
                    ppsmc::controller::funnel_sampled::SamplingCondition::S1 => "observer error D (push)",
                    _ => "sampling period",
                };
                let worst =
                    j.period_range.map_or("no period".into(), |[a, b]| format!("Ts ∈ [{}, {}] s", num(a), num(b)));
                push("F6", format!("§2.3 {c:?}"), Some(i), k.lhs, k.rhs, "", k.pass, worst, assumption, true);
            }
        }
    }
    if let Some(p) = &inp.laws.constrained {
        let b = ConstrainedBounds {
            phi_error: inp.observer.error,
            velocity_error: [0.0; N],
            ddq_d_max: inp.reference.acceleration,
            inertia_abs_max: nominal_abs,
            feedforward_torque: feedforward,
            initial: Some((inp.initial_error, inp.initial_error_rate)),
        };
        let r = feasibility(p, f, &inp.drive, &b);
        for (i, j) in r.joints.iter().enumerate() {
            for (c, k) in j.checks() {
                let assumption = match c {
                    ppsmc::controller::funnel_constrained::ConstrainedCondition::C2 => "observer error D (push k2)",
                    ppsmc::controller::funnel_constrained::ConstrainedCondition::C0 => "initial state",
                    _ => "torque limit",
                };
                let worst = format!("k2 ∈ [{}, {}]", num(j.k2_window[0]), num(j.k2_window[1]));
                push("F6", format!("§3.3 {c:?}"), Some(i), k.lhs, k.rhs, "", k.pass, worst, assumption, true);
            }
        }
    }

    let derived = Derived {
        load,
        phi_max,
        accel_max,
        eigen: [lmin, lmax, cond],
        high_gain,
        nominal_abs_max: nominal_abs,
        true_abs_max: true_abs,
        demand,
        push_back,
        coulomb_jump,
        disturbance_jump,
    };
    FeasibilityReport { rows, derived }
}

/// What [`FeasibilityInputs`] needs of a simulated two-link arm along a reference: the reference's
/// bounds, the loads at `|q̇| ≤ v_max`, the initial errors, and ideal tracking's torque, `Φ` and smooth
/// `Φ̇` (from the plant's own dynamics). For the CLI (`ppsmc check --feasibility`) and the studies.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoLinkBounds {
    /// `max |q̇_d|`, `max |q̈_d|`, `max |q⃛_d|` (the jerk by differences of `q̈_d`).
    pub reference: ReferenceBounds<2>,
    /// Gravity, Coriolis (`h = p3 sin q2 ≤ p3`), friction, disturbance and its largest step.
    pub loads: LoadBounds<2>,
    /// Along the reference with ideal tracking.
    pub along_reference: AlongReference<2>,
    /// `e(0) = q(0) − q_d(0)`.
    pub initial_error: [f64; 2],
    /// `ė(0) = q̇(0) − q̇_d(0)`.
    pub initial_error_rate: [f64; 2],
}

impl TwoLinkBounds {
    /// Samples `reference` on `[0, duration]` at `ts`; `q0`, `dq0` is the initial state.
    pub fn of<D: Disturbance<2>, R: Trajectory<2>>(
        plant: &TwoLinkArm<D>,
        reference: &R,
        (q0, dq0): ([f64; 2], [f64; 2]),
        duration: f64,
        ts: f64,
        v_max: f64,
    ) -> Self {
        let links = plant.links();
        let n = (duration / ts).round().max(1.0) as usize;
        let mut b = ReferenceBounds { velocity: [0.0; 2], acceleration: [0.0; 2], jerk: [0.0; 2] };
        let (mut tau_max, mut phi_max, mut phi_rate) = ([0.0f64; 2], [0.0f64; 2], [0.0f64; 2]);
        let (mut d_max, mut d_step) = ([0.0f64; 2], [0.0f64; 2]);
        let mut prev: Option<(ppsmc::Reference<f64, 2>, [f64; 2], [f64; 2])> = None;
        for k in 0..=n {
            let t = k as f64 * ts;
            let r = reference.sample(t);
            let td = plant.disturbance().torque(t);
            // τ = M q̈_d + C q̇_d + G − τ_f − τ_d (friction opposes motion), Φ = q̈_d − M0⁻¹τ.
            let mq = mat_vec(&plant.true_inertia(&r.q), &r.ddq);
            let c = mat_vec(&links.coriolis(&r.q, &r.dq), &r.dq);
            let g = if plant.params().gravity { links.gravity(&r.q) } else { [0.0; 2] };
            let tf = plant.friction_torque(&r.dq);
            let tau: [f64; 2] = core::array::from_fn(|i| mq[i] + c[i] + g[i] - tf[i] - td[i]);
            let a0 = spd_solve(&links.inertia(&r.q), &tau).unwrap_or([f64::NAN; 2]);
            let phi: [f64; 2] = core::array::from_fn(|i| r.ddq[i] - a0[i]);
            for i in 0..2 {
                b.velocity[i] = b.velocity[i].max(r.dq[i].abs());
                b.acceleration[i] = b.acceleration[i].max(r.ddq[i].abs());
                d_max[i] = d_max[i].max(td[i].abs());
                tau_max[i] = tau_max[i].max(tau[i].abs());
                phi_max[i] = phi_max[i].max(phi[i].abs());
            }
            if let Some((rp, pp, dp)) = &prev {
                // the smooth part of Φ̇: skip intervals where a friction sign or the disturbance jumps
                let smooth = (0..2).all(|j| rp.dq[j] * r.dq[j] > 0.0 && (td[j] - dp[j]).abs() < 1.0);
                for i in 0..2 {
                    b.jerk[i] = b.jerk[i].max(((r.ddq[i] - rp.ddq[i]) / ts).abs());
                    d_step[i] = d_step[i].max((td[i] - dp[i]).abs());
                    if smooth {
                        phi_rate[i] = phi_rate[i].max(((phi[i] - pp[i]) / ts).abs());
                    }
                }
            }
            prev = Some((r, phi, td));
        }
        let r0 = reference.sample(0.0);
        let (p3, p4, p5, g) = (links.p3, links.p4, links.p5, links.g);
        let gravity = if plant.params().gravity { [(p4 + p5) * g, p5 * g] } else { [0.0; 2] };
        Self {
            reference: b,
            loads: LoadBounds {
                velocity_max: [v_max; 2],
                gravity,
                coriolis: [3.0 * p3 * v_max * v_max, p3 * v_max * v_max],
                friction: plant.params().friction,
                disturbance: d_max,
                disturbance_step: d_step,
            },
            along_reference: AlongReference { torque: tau_max, phi: phi_max, phi_rate },
            initial_error: core::array::from_fn(|i| q0[i] - r0.q[i]),
            initial_error_rate: core::array::from_fn(|i| dq0[i] - r0.dq[i]),
        }
    }

    /// Writes these bounds into `inputs` (reference, loads, along-reference, initial errors).
    pub fn apply(&self, inputs: &mut FeasibilityInputs<'_, 2>) {
        inputs.reference = self.reference;
        inputs.loads = self.loads;
        inputs.along_reference = Some(self.along_reference);
        inputs.initial_error = self.initial_error;
        inputs.initial_error_rate = self.initial_error_rate;
    }
}

//! The bounds of the hardened paper controller, computed from the nominal model, the torque limit
//! and the physical limits the user states (`docs/funnel_control.md` §4 F0, §5.1–5.2), not tuned.
//!
//! The true inertia is unknown; what is stated is its distance from the model: the eigenvalues of
//! `S = M0^{−1/2} M M0^{−1/2}` (those of `M0⁻¹ M`) lie in `[λ_lo, λ_hi]` (`0 < λ_lo ≤ 1 ≤ λ_hi`; the
//! symmetric `[1 − δ, 1 + δ]` of `docs/funnel_control.md` §4 is a special case). Then
//! `M − M0 = M0^{1/2} (S − I) M0^{1/2}` with `‖S − I‖ ≤ κ_M = max(1 − λ_lo, λ_hi − 1)`, and
//! `M⁻¹ − M0⁻¹ = M0^{−1/2} (S⁻¹ − I) M0^{−1/2}` with `‖S⁻¹ − I‖ ≤ κ = max(1/λ_lo − 1, 1 − 1/λ_hi)`
//! (`= δ/(1 − δ)` for the symmetric range), so for any `x` with `|x_j| ≤ x̄_j`
//!
//! ```text
//! |[M⁻¹ x]_i| ≤ Σ_j |M0⁻¹_ij| x̄_j + κ √(M0⁻¹_ii) √(Σ_jk |M0⁻¹_jk| x̄_j x̄_k)         (B1)
//! |M_jk|      ≤ |M0_jk| + κ_M √(M0_jj M0_kk)                                        (B2)
//! ```
//!
//! (B1 from `|e_iᵀ M0^{−1/2} X M0^{−1/2} x| ≤ ‖X‖ ‖M0^{−1/2} e_i‖ ‖M0^{−1/2} x‖`.) With the lumped
//! torque `n = C q̇ + G + F(q̇) − τ_d`, `q̈ = M⁻¹(τ − n)` and `Φ = q̈ − M0⁻¹τ`, at each configuration:
//!
//! ```text
//! a_max,i = B1_i(τ̄ + n̄)                                      fastest acceleration (τ̄ = τ_max)
//! Φ̄_i     = Σ_j |M0⁻¹_ij| n̄_j + κ √(M0⁻¹_ii) √(Σ_jk |M0⁻¹_jk| v̄_j v̄_k),  v̄ = τ_max + n̄   (F0, §5.1)
//! Φ̇       = −M⁻¹ Ṁ q̈ − M⁻¹ ṅ + M0⁻¹ Ṁ0 M0⁻¹ τ                                            (§5.2)
//! G_i     = B1_i(D a + ε_Ṁ ‖a‖_∞) + B1_i(ṅ0 + s ‖a‖_∞) + Σ_j |M0⁻¹_ij| Σ_k D_jk Σ_l |M0⁻¹_kl| τ̄_l
//!           D_jk = Σ_l |∂M0_jk/∂q_l| v_max,l ≥ |Ṁ0_jk|
//! ```
//!
//! maximised over the configurations the user gives. `a` is the acceleration bound of the regime:
//! [`Regime::Saturated`] (the certified hard box, `a = a_max`, `τ̄ = τ_max`) or
//! [`Regime::Operational`] (`|q̈| ≤ a_op`, `τ̄_j = min(τ_max,j, Σ_k M̄_jk a_op,k + n̄_j)` with `M̄` from
//! B2). `∂M0/∂q` is taken by central differences of the model.

use crate::check;
use crate::controller::Drive;
use crate::error::ParamError;
use crate::linalg::{Matrix, cholesky, cholesky_solve};
use crate::math::Real;
use crate::model::InertiaModel;
use crate::observer::AsmdoBounds;

/// What the user states about the robot, beyond the nominal model and the drive: the physical
/// limits the bounds of `docs/funnel_control.md` §5 hold under (each per joint `j`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        deny_unknown_fields,
        bound(serialize = "T: serde::Serialize", deserialize = "T: Real + serde::Deserialize<'de>")
    )
)]
pub struct PlantBounds<T, const N: usize> {
    /// Speed limit `v_max,j > 0` (rad/s): no joint moves faster.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_arrays"))]
    pub v_max: [T; N],
    /// `[λ_lo, λ_hi]`, `0 < λ_lo ≤ 1 ≤ λ_hi`: the range of the eigenvalues of `M0(q)⁻¹ M(q)` for the
    /// true inertia `M` (e.g. `[0.7, 1.6]` for −30 % … +60 %; `[1 − δ, 1 + δ]` for a symmetric `δ`).
    pub inertia_ratio: [T; 2],
    /// `ε_Ṁ ≥ 0` (kg·m²/s): a bound on the row sums of `|Ṁ − Ṁ0|` (0 for an inertia error that does
    /// not change with `q`, e.g. an error of the links' own inertias).
    pub inertia_rate_error: T,
    /// `n̄_j ≥ 0` (N·m): `|n_j| = |C q̇ + G + F(q̇) − τ_d|_j` for `|q̇| ≤ v_max` (e.g. gravity + static
    /// friction + `F_v v_max` + Coriolis + disturbance).
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_arrays"))]
    pub lumped_torque: [T; N],
    /// `ṅ0_j ≥ 0` (N·m/s): the part of `|ṅ_j|` not proportional to `q̈`
    /// (`Ċ q̇`, `∂G/∂q q̇`, `τ̇_d`), away from friction reversals and disturbance steps.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_arrays"))]
    pub lumped_torque_rate: [T; N],
    /// `s_j ≥ 0` (N·m·s/rad): `|[(C + ∂F/∂q̇) q̈]_j| ≤ s_j max_k |q̈_k|` (viscous friction, the
    /// Stribeck slope `(F_s − F_c)/v_s`, Coriolis terms).
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_arrays"))]
    pub lumped_torque_slope: [T; N],
}

/// Which accelerations the `b̂` box is sized for (`docs/funnel_control.md` §5.2).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        rename_all = "snake_case",
        bound(serialize = "T: serde::Serialize", deserialize = "T: Real + serde::Deserialize<'de>")
    )
)]
#[non_exhaustive]
pub enum Regime<T, const N: usize> {
    /// Any state the torque limit allows (bang-bang torque, `|q̈| ≤ a_max`): the certified hard box.
    Saturated,
    /// The unsaturated operating regime `|q̈_j| ≤ a_op,j` (rad/s²), e.g. from the feasibility
    /// report's largest funnel demand: the operational box.
    Operational {
        /// `a_op,j > 0`.
        #[cfg_attr(feature = "serde", serde(with = "crate::serde_arrays"))]
        accel: [T; N],
    },
}

/// The model-derived numbers at the worst configuration (each maximised separately).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DerivedBounds<T, const N: usize> {
    /// `Φ̄` (rad/s², §5.1).
    pub phi_max: [T; N],
    /// `G` (rad/s³, §5.2) for the regime asked for.
    pub phi_dot_max: [T; N],
    /// `a_max` (rad/s²): the fastest acceleration the torque limit allows (the gate's bound).
    pub accel_max: [T; N],
}

impl<T: Real, const N: usize> PlantBounds<T, N> {
    /// Checks `v_max > 0`, `0 < λ_lo ≤ 1 ≤ λ_hi` (finite), every other entry `≥ 0` (all finite).
    pub fn validate(&self) -> Result<(), ParamError> {
        check::positive_each("v_max", &self.v_max)?;
        let [lo, hi] = self.inertia_ratio;
        check::that(lo > T::zero() && lo <= T::one(), "inertia_ratio", lo, "0 < inertia_ratio[0] <= 1")
            .map_err(|e| e.at_joint(0))?;
        check::that(hi >= T::one() && hi.is_finite(), "inertia_ratio", hi, "1 <= inertia_ratio[1] (finite)")
            .map_err(|e| e.at_joint(1))?;
        check::nonnegative("inertia_rate_error", self.inertia_rate_error)?;
        check::nonnegative_each("lumped_torque", &self.lumped_torque)?;
        check::nonnegative_each("lumped_torque_rate", &self.lumped_torque_rate)?;
        check::nonnegative_each("lumped_torque_slope", &self.lumped_torque_slope)
    }

    /// `Φ̄`, `G` and `a_max` (module docs), maximised over `configurations` (e.g. a grid over the
    /// joints `M0` depends on). Errors: a parameter out of range, an invalid drive, no
    /// configuration (`configurations`), `M0` not positive definite or not finite at one of them
    /// (`model`), an operational acceleration not `> 0` (`regime.accel`).
    pub fn derive<M, I>(
        &self,
        model: &M,
        configurations: I,
        drive: &Drive<T, N>,
        regime: &Regime<T, N>,
    ) -> Result<DerivedBounds<T, N>, ParamError>
    where
        M: InertiaModel<T, N>,
        I: IntoIterator<Item = [T; N]>,
    {
        self.validate()?;
        drive.validate()?;
        if let Regime::Operational { accel } = regime {
            check::positive_each("regime.accel", accel)?;
        }
        let [lo, hi] = self.inertia_ratio;
        let kappa = (T::one() / lo - T::one()).max(T::one() - T::one() / hi);
        let kappa_m = (T::one() - lo).max(hi - T::one());
        let n_bar = self.lumped_torque;
        let tau_max = drive.torque_limit;
        let mut out = DerivedBounds { phi_max: [T::zero(); N], phi_dot_max: [T::zero(); N], accel_max: [T::zero(); N] };
        let mut any = false;
        for q in configurations {
            any = true;
            let m0 = model.inertia(&q);
            let minv = inverse(&m0).ok_or_else(|| {
                ParamError::new("model", f64::NAN, "M0(q) finite and positive definite at every configuration")
            })?;
            let b1 = |x: &[T; N]| minv_bound(&minv, kappa, x);
            let v_bar: [T; N] = core::array::from_fn(|j| tau_max[j] + n_bar[j]);
            let a_max = b1(&v_bar);
            // Φ̄ = |M0⁻¹ n| + κ-term of (M⁻¹ − M0⁻¹)(τ − n).
            let nominal_n = abs_mat_vec(&minv, &n_bar);
            let phi: [T; N] = core::array::from_fn(|i| nominal_n[i] + kappa * minv[i][i].sqrt() * quad(&minv, &v_bar));
            // |Ṁ0| bound D from ∂M0/∂q.
            let d = inertia_rate_bound(model, &q, &self.v_max);
            let (a, tau_bar) = match regime {
                Regime::Saturated => (a_max, tau_max),
                Regime::Operational { accel } => {
                    let mut tb = [T::zero(); N];
                    for j in 0..N {
                        let mut s = n_bar[j];
                        for k in 0..N {
                            s = s + (m0[j][k].abs() + kappa_m * (m0[j][j] * m0[k][k]).sqrt()) * accel[k];
                        }
                        tb[j] = s.min(tau_max[j]);
                    }
                    (*accel, tb)
                }
            };
            let a_inf = a.iter().fold(T::zero(), |m, &v| m.max(v));
            let mut mdot_a = abs_mat_vec(&d, &a);
            for v in &mut mdot_a {
                *v = *v + self.inertia_rate_error * a_inf;
            }
            let t1 = b1(&mdot_a);
            let n_dot: [T; N] =
                core::array::from_fn(|j| self.lumped_torque_rate[j] + self.lumped_torque_slope[j] * a_inf);
            let t2 = b1(&n_dot);
            let t3 = abs_mat_vec(&minv, &abs_mat_vec(&d, &abs_mat_vec(&minv, &tau_bar)));
            for i in 0..N {
                out.phi_max[i] = out.phi_max[i].max(phi[i]);
                out.accel_max[i] = out.accel_max[i].max(a_max[i]);
                out.phi_dot_max[i] = out.phi_dot_max[i].max(t1[i] + t2[i] + t3[i]);
            }
        }
        if !any {
            return Err(ParamError::new("configurations", 0.0, "at least one configuration"));
        }
        for (name, v) in [("phi_max", &out.phi_max), ("phi_dot_max", &out.phi_dot_max), ("accel_max", &out.accel_max)] {
            check::each(v, |x| check::that(x.is_finite(), name, x, "a finite bound (check the model and the limits)"))?;
        }
        Ok(out)
    }

    /// The [`AsmdoBounds`] of the hardened observer: `Φ̄` and `G` of [`PlantBounds::derive`] and
    /// this `v_max`. Zero entries (a joint without load or friction) are raised to the smallest
    /// positive value, as the box needs `> 0`.
    pub fn asmdo_bounds<M, I>(
        &self,
        model: &M,
        configurations: I,
        drive: &Drive<T, N>,
        regime: &Regime<T, N>,
    ) -> Result<AsmdoBounds<T, N>, ParamError>
    where
        M: InertiaModel<T, N>,
        I: IntoIterator<Item = [T; N]>,
    {
        let d = self.derive(model, configurations, drive, regime)?;
        let tiny = T::min_positive_value();
        AsmdoBounds::new(d.phi_max.map(|v| v.max(tiny)), d.phi_dot_max.map(|v| v.max(tiny)), self.v_max)
    }
}

/// `M0⁻¹` by Cholesky (columns solved for the unit vectors), `None` if not SPD or not finite.
fn inverse<T: Real, const N: usize>(m: &Matrix<T, N>) -> Option<Matrix<T, N>> {
    let l = cholesky(m)?;
    let mut inv = [[T::zero(); N]; N];
    for c in 0..N {
        let mut e = [T::zero(); N];
        e[c] = T::one();
        let col = cholesky_solve(&l, &e);
        for r in 0..N {
            inv[r][c] = col[r];
        }
    }
    inv.iter().flatten().all(|v| v.is_finite()).then_some(inv)
}

/// `Σ_j |A_ij| x_j` for `x ≥ 0`.
fn abs_mat_vec<T: Real, const N: usize>(a: &Matrix<T, N>, x: &[T; N]) -> [T; N] {
    core::array::from_fn(|i| (0..N).fold(T::zero(), |s, j| s + a[i][j].abs() * x[j]))
}

/// `√(Σ_jk |A_jk| x_j x_k)` for `x ≥ 0`.
fn quad<T: Real, const N: usize>(a: &Matrix<T, N>, x: &[T; N]) -> T {
    let mut s = T::zero();
    for j in 0..N {
        for k in 0..N {
            s = s + a[j][k].abs() * x[j] * x[k];
        }
    }
    s.sqrt()
}

/// B1 of the module docs for `|x_j| ≤ x̄_j`.
fn minv_bound<T: Real, const N: usize>(minv: &Matrix<T, N>, kappa: T, x: &[T; N]) -> [T; N] {
    let nominal = abs_mat_vec(minv, x);
    let q = quad(minv, x);
    core::array::from_fn(|i| nominal[i] + kappa * minv[i][i].sqrt() * q)
}

/// `D_jk = Σ_l |∂M0_jk/∂q_l| v_l ≥ |Ṁ0_jk|` at `q` for `|q̇_l| ≤ v_l` (central differences of
/// the model; the `D` of the module docs).
///
/// ```
/// use ppsmc::model::two_link::TwoLink;
/// use ppsmc::robust::bounds::inertia_rate_bound;
///
/// // M0 of the two-link arm depends on q2 only: the column of q1 contributes nothing.
/// let d = inertia_rate_bound(&TwoLink::<f64>::paper(), &[0.0, 1.0], &[1.0, 0.0]);
/// assert!(d.iter().flatten().all(|x| x.abs() < 1e-9));
/// let d = inertia_rate_bound(&TwoLink::<f64>::paper(), &[0.0, 1.0], &[0.0, 1.0]);
/// assert!(d[0][0] > 0.0);
/// ```
pub fn inertia_rate_bound<T: Real, const N: usize, M: InertiaModel<T, N>>(
    model: &M,
    q: &[T; N],
    v: &[T; N],
) -> Matrix<T, N> {
    let mut d = [[T::zero(); N]; N];
    let step = T::epsilon().cbrt();
    for l in 0..N {
        let h = step * q[l].abs().max(T::one());
        let (mut qp, mut qm) = (*q, *q);
        qp[l] = q[l] + h;
        qm[l] = q[l] - h;
        let (mp, mm) = (model.inertia(&qp), model.inertia(&qm));
        let width = qp[l] - qm[l];
        for j in 0..N {
            for k in 0..N {
                d[j][k] = d[j][k] + ((mp[j][k] - mm[j][k]) / width).abs() * v[l];
            }
        }
    }
    d
}

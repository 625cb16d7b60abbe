//! Bounds of a serial chain's dynamics over an operating box and a model family: the
//! eigenvalue range of `M(q)` and of `M0(q)⁻¹M(q)`, `max |M_ij|`, `max |(M⁻¹)_ij|`, gravity,
//! Coriolis/centrifugal torque at the velocity limit, friction and its jump at a reversal, and
//! the accelerations the torque limit allows (the inputs F0–F6 of `docs/funnel_control.md` §4).
//! The method, what is guaranteed and what is sampled: `docs/chain_bounds.md`.
//!
//! Pinocchio style: the model is immutable, [`chain_bounds`] is a plain function, and each
//! configuration is one evaluation of the per-part terms (no allocation in the inner loops
//! beyond one workspace per configuration).
//!
//! ```
//! use ppsmc_dynamics::bounds::{BoundsOptions, Family, OperatingBox, chain_bounds};
//! use ppsmc_dynamics::spatial::Transform;
//! use ppsmc_dynamics::{JointSpec, LinkInertial, SerialChain};
//!
//! // A pendulum: 1 kg at 0.5 m, I_c = 0.01 kg·m², gravity in the plane of motion.
//! let joint = JointSpec::revolute(Transform::identity(), [0.0, 0.0, 1.0]);
//! let link = LinkInertial::new(1.0, [0.5, 0.0, 0.0], [[0.0; 3], [0.0; 3], [0.0, 0.0, 0.01]]);
//! let chain = SerialChain::new([joint], [link])?.with_gravity([0.0, -9.81, 0.0])?;
//!
//! // Continuous joint: the box is one turn; |q̇| ≤ 3 rad/s. Masses ±20 %, up to 0.2 kg at the tip.
//! let bx = OperatingBox::from_chain(&chain, [3.0])?;
//! let family = Family::nominal(&chain).with_scales([0.8, 1.2], [0.8, 1.2])?.with_payload([0.0, 0.2], [[0.5; 3], [0.5; 3]])?;
//! let b = chain_bounds(&chain, &bx, &family, &BoundsOptions::new([20.0])?)?;
//!
//! // M = I_c + m l² (+ m_p l_p²): 0.8·0.26 ≤ M ≤ 1.2·0.26 + 0.2·(0.5² + 0.5²), up to the 5 % margin.
//! assert!(b.lambda_min <= 0.8 * 0.26 && b.lambda_min >= 0.95 * 0.8 * 0.26 - 1e-12);
//! assert!(b.lambda_max >= 1.2 * 0.26 + 0.1 && b.lambda_max <= 1.05 * (1.2 * 0.26 + 0.1) + 1e-12);
//! // max |g| = g (1.2 m l + m_p |c_p|) and the torque left for acceleration.
//! let g = 9.81 * (1.2 * 0.5 + 0.2 * 0.5f64.hypot(0.5));
//! assert!(b.gravity[0] >= g && b.gravity[0] <= 1.05 * g + 1e-12);
//! assert!(b.accel_authority[0] > 0.0 && b.accel_authority[0] <= (20.0 - g) / b.max_abs[0][0] + 1e-9);
//! # Ok::<(), ppsmc::ParamError>(())
//! ```

mod halton;
mod terms;
#[cfg(feature = "urdf")]
mod urdf_limits;

pub use halton::point as halton_point;
#[cfg(feature = "urdf")]
pub use urdf_limits::{UrdfLimits, urdf_limits};

use crate::serial_chain::{JointKind, SerialChain};
use crate::spatial::Vec3;
use ppsmc::check::that as check;
use ppsmc::error::ParamError;
use terms::{Need, Point, Terms};

const TAU: f64 = 2.0 * core::f64::consts::PI;

/// Where the robot operates: joint position limits and joint speed limits.
///
/// ```
/// use ppsmc_dynamics::bounds::OperatingBox;
///
/// let bx = OperatingBox::new([-1.0, -2.0], [1.0, 2.0], [2.0, 3.0])?;
/// assert_eq!(bx.velocity, [2.0, 3.0]);
/// // A reversed range is refused, naming the joint.
/// let e = OperatingBox::new([-1.0, 2.0], [1.0, 1.0], [2.0, 3.0]).unwrap_err();
/// assert_eq!((e.name, e.joint), ("q_limits", Some(1)));
/// # Ok::<(), ppsmc::ParamError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OperatingBox<const N: usize> {
    /// Lower position limits (rad or m).
    pub lower: [f64; N],
    /// Upper position limits.
    pub upper: [f64; N],
    /// Speed limits `|q̇_i| ≤ velocity_i` (rad/s or m/s), `≥ 0`.
    pub velocity: [f64; N],
}

impl<const N: usize> OperatingBox<N> {
    /// A validated box: finite `lower ≤ upper`, finite `velocity ≥ 0`.
    pub fn new(lower: [f64; N], upper: [f64; N], velocity: [f64; N]) -> Result<Self, ParamError> {
        let b = Self { lower, upper, velocity };
        b.validate()?;
        Ok(b)
    }

    /// The chain's joint limits ([`crate::JointSpec::with_limits`]) and the given speed limits.
    /// A revolute joint without limits (continuous) gets `[−π, π]`: `M`, `C` and `g` depend on
    /// a revolute `q_i` only through `sin q_i`, `cos q_i`, so one turn holds every value. A
    /// prismatic joint without limits is refused (`q_limits`, naming the joint).
    ///
    /// ```
    /// use ppsmc_dynamics::bounds::OperatingBox;
    /// use ppsmc_dynamics::spatial::Transform;
    /// use ppsmc_dynamics::{JointSpec, LinkInertial, SerialChain};
    ///
    /// let z = [0.0, 0.0, 1.0];
    /// let j = [JointSpec::revolute(Transform::identity(), z), JointSpec::revolute(Transform::identity(), z).with_limits(-0.5, 1.0)];
    /// let l = LinkInertial::point_mass(1.0, [0.3, 0.0, 0.0]);
    /// let bx = OperatingBox::from_chain(&SerialChain::new(j, [l, l])?, [1.0, 2.0])?;
    /// assert_eq!((bx.lower[0], bx.upper[0]), (-std::f64::consts::PI, std::f64::consts::PI));
    /// assert_eq!((bx.lower[1], bx.upper[1]), (-0.5, 1.0));
    /// # Ok::<(), ppsmc::ParamError>(())
    /// ```
    pub fn from_chain(chain: &SerialChain<f64, N>, velocity: [f64; N]) -> Result<Self, ParamError> {
        let mut lower = [0.0; N];
        let mut upper = [0.0; N];
        for (i, j) in chain.joints().iter().enumerate() {
            let bounded = j.lower.is_finite() && j.upper.is_finite();
            match (j.kind, bounded) {
                (_, true) => (lower[i], upper[i]) = (j.lower, j.upper),
                (JointKind::Revolute, false) => (lower[i], upper[i]) = (-core::f64::consts::PI, core::f64::consts::PI),
                (JointKind::Prismatic, false) => {
                    return Err(ParamError::new("q_limits", j.upper - j.lower, "finite limits for a prismatic joint")
                        .at_joint(i));
                }
            }
        }
        Self::new(lower, upper, velocity)
    }

    fn validate(&self) -> Result<(), ParamError> {
        for i in 0..N {
            let (lo, hi) = (self.lower[i], self.upper[i]);
            check(lo.is_finite() && hi.is_finite() && lo <= hi, "q_limits", hi - lo, "finite lower <= upper")
                .map_err(|e| e.at_joint(i))?;
            let v = self.velocity[i];
            check(v.is_finite() && v >= 0.0, "velocity", v, "finite >= 0").map_err(|e| e.at_joint(i))?;
        }
        Ok(())
    }

    /// The box the samples cover: a revolute range wider than one turn is cut to one turn.
    fn sampled(&self, chain: &SerialChain<f64, N>) -> ([f64; N], [f64; N]) {
        let mut hi = self.upper;
        for (i, j) in chain.joints().iter().enumerate() {
            if j.kind == JointKind::Revolute && hi[i] - self.lower[i] > TAU {
                hi[i] = self.lower[i] + TAU;
            }
        }
        (self.lower, hi)
    }
}

/// The model family the bounds must cover: every chain obtained from the given one by
/// scaling link `i`'s mass by `mass_scale[i]` (centre of mass kept) and its rotational
/// inertia about the centre of mass by `inertia_scale[i]`, setting the rotor inertia and the
/// friction within their ranges, and adding a point-mass payload in the tip frame. Ranges are
/// `[lo, hi]`; a point `[x, x]` is allowed everywhere.
///
/// ```
/// use ppsmc_dynamics::bounds::Family;
/// use ppsmc_dynamics::spatial::Transform;
/// use ppsmc_dynamics::{Friction, JointSpec, LinkInertial, SerialChain};
///
/// let j = JointSpec::revolute(Transform::identity(), [0.0, 0.0, 1.0])
///     .with_armature(0.02)
///     .with_friction(Friction { viscous: 0.1, coulomb: 0.5, smoothing: 0.0 });
/// let chain = SerialChain::new([j], [LinkInertial::point_mass(1.0, [0.4, 0.0, 0.0])])?;
/// let f = Family::nominal(&chain).with_scales([0.9, 1.1], [0.5, 2.0])?;
/// assert_eq!((f.armature[0], f.coulomb[0], f.mass_scale[0]), ([0.02; 2], [0.5; 2], [0.9, 1.1]));
/// // Bad ranges are refused by name.
/// assert_eq!(f.with_scales([1.1, 0.9], [1.0, 1.0]).unwrap_err().name, "mass_scale");
/// # Ok::<(), ppsmc::ParamError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Family<const N: usize> {
    /// Payload mass range (kg), `0 ≤ lo ≤ hi`; `[0, 0]` is no payload.
    pub payload_mass: [f64; 2],
    /// Payload centre-of-mass box in the tip frame: `[lower corner, upper corner]` (m).
    pub payload_com: [Vec3<f64>; 2],
    /// Per-link mass scale range, `0 < lo ≤ hi`.
    pub mass_scale: [[f64; 2]; N],
    /// Per-link scale range of the rotational inertia about the centre of mass, `0 < lo ≤ hi`.
    pub inertia_scale: [[f64; 2]; N],
    /// Per-joint rotor (armature) inertia range, `0 ≤ lo ≤ hi` (replaces the chain's).
    pub armature: [[f64; 2]; N],
    /// Per-joint Coulomb-plus-stiction level range (N·m), `0 ≤ lo ≤ hi`: the largest static
    /// friction torque (replaces the chain's Coulomb level).
    pub coulomb: [[f64; 2]; N],
    /// Per-joint viscous coefficient range (N·m·s/rad), `0 ≤ lo ≤ hi`.
    pub viscous: [[f64; 2]; N],
    /// Per-joint disturbance bound (N·m), `≥ 0`.
    pub disturbance: [f64; N],
}

impl<const N: usize> Family<N> {
    /// The chain itself (every range a point): scales 1, its armature and friction, no payload
    /// beyond the chain's own, no disturbance.
    pub fn nominal(chain: &SerialChain<f64, N>) -> Self {
        let j = chain.joints();
        Self {
            payload_mass: [0.0; 2],
            payload_com: [[0.0; 3]; 2],
            mass_scale: [[1.0; 2]; N],
            inertia_scale: [[1.0; 2]; N],
            armature: core::array::from_fn(|i| [j[i].armature; 2]),
            coulomb: core::array::from_fn(|i| [j[i].friction.coulomb; 2]),
            viscous: core::array::from_fn(|i| [j[i].friction.viscous; 2]),
            disturbance: [0.0; N],
        }
    }

    /// With the same mass and inertia scale ranges on every link.
    pub fn with_scales(mut self, mass: [f64; 2], inertia: [f64; 2]) -> Result<Self, ParamError> {
        self.mass_scale = [mass; N];
        self.inertia_scale = [inertia; N];
        self.validate()?;
        Ok(self)
    }

    /// With a payload: mass range and centre-of-mass box `[lower corner, upper corner]` in the
    /// tip frame.
    pub fn with_payload(mut self, mass: [f64; 2], com: [Vec3<f64>; 2]) -> Result<Self, ParamError> {
        self.payload_mass = mass;
        self.payload_com = com;
        self.validate()?;
        Ok(self)
    }

    /// Checks every range (`lo ≤ hi`, finite, signs as documented on the fields); the error
    /// names the field and the joint.
    pub fn validate(&self) -> Result<(), ParamError> {
        let range = |r: [f64; 2], name: &'static str, positive: bool| {
            let ok =
                r[0].is_finite() && r[1].is_finite() && r[0] <= r[1] && if positive { r[0] > 0.0 } else { r[0] >= 0.0 };
            let expected = if positive { "finite 0 < lo <= hi" } else { "finite 0 <= lo <= hi" };
            check(ok, name, if r[0] <= r[1] { r[0] } else { r[1] - r[0] }, expected)
        };
        range(self.payload_mass, "payload_mass", false)?;
        for a in 0..3 {
            let (lo, hi) = (self.payload_com[0][a], self.payload_com[1][a]);
            check(
                lo.is_finite() && hi.is_finite() && lo <= hi,
                "payload_com",
                hi - lo,
                "finite lower <= upper corner",
            )?;
        }
        for i in 0..N {
            let at = |e: ParamError| e.at_joint(i);
            range(self.mass_scale[i], "mass_scale", true).map_err(at)?;
            range(self.inertia_scale[i], "inertia_scale", true).map_err(at)?;
            range(self.armature[i], "armature", false).map_err(at)?;
            range(self.coulomb[i], "coulomb", false).map_err(at)?;
            range(self.viscous[i], "viscous", false).map_err(at)?;
            let d = self.disturbance[i];
            check(d.is_finite() && d >= 0.0, "disturbance", d, "finite >= 0").map_err(at)?;
        }
        Ok(())
    }

    /// The distinct corners of the payload's centre-of-mass box (1 to 8).
    fn com_vertices(&self) -> Vec<Vec3<f64>> {
        let [lo, hi] = self.payload_com;
        let mut out: Vec<Vec3<f64>> = Vec::with_capacity(8);
        for k in 0..8 {
            let v = core::array::from_fn(|a| if k >> a & 1 == 1 { hi[a] } else { lo[a] });
            if !out.contains(&v) {
                out.push(v);
            }
        }
        out
    }
}

/// How [`chain_bounds`] samples and what it adds.
///
/// ```
/// use ppsmc_dynamics::bounds::BoundsOptions;
///
/// let o = BoundsOptions::<2>::new([50.0, 20.0])?;
/// assert_eq!((o.samples, o.margin), (1024, 0.05));
/// assert_eq!(BoundsOptions::<2>::new([50.0, 0.0]).unwrap_err().name, "torque_limit");
/// # Ok::<(), ppsmc::ParamError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundsOptions<const N: usize> {
    /// Per-joint torque limit (N·m or N), `> 0`: for the acceleration bounds.
    pub torque_limit: [f64; N],
    /// Halton points of the operating box, `≥ 1` (default 1024).
    pub samples: usize,
    /// Evaluations of each local search, per joint (default 12: `12 N` evaluations from each of
    /// the 3 best samples of each bound; 0 switches the search off).
    pub refine: usize,
    /// Relative safety margin on every sampled extreme, `≥ 0` (default 0.05: upper bounds × 1.05,
    /// lower bounds × 0.95); `docs/chain_bounds.md` gives the measured gaps it covers.
    pub margin: f64,
    /// The nominal model `M0` of the ratio bounds (`None`: the chain itself).
    pub nominal: Option<SerialChain<f64, N>>,
}

impl<const N: usize> BoundsOptions<N> {
    /// The defaults with this torque limit.
    pub fn new(torque_limit: [f64; N]) -> Result<Self, ParamError> {
        let o = Self { torque_limit, samples: 1024, refine: 12, margin: 0.05, nominal: None };
        o.validate()?;
        Ok(o)
    }

    fn validate(&self) -> Result<(), ParamError> {
        for (i, &t) in self.torque_limit.iter().enumerate() {
            check(t.is_finite() && t > 0.0, "torque_limit", t, "finite > 0").map_err(|e| e.at_joint(i))?;
        }
        check(self.samples >= 1, "samples", self.samples as f64, ">= 1")?;
        check(self.margin.is_finite() && self.margin >= 0.0, "margin", self.margin, "finite >= 0")?;
        check(N <= halton::MAX_DIM, "joints", N as f64, "at most 16 joints")
    }
}

/// The bounds over the operating box and the family (every value includes the margin of
/// [`BoundsOptions::margin`]). Definitions: `docs/chain_bounds.md`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChainBounds<const N: usize> {
    /// Lower bound on `λ_min(M(q))`.
    pub lambda_min: f64,
    /// Upper bound on `λ_max(M(q))`.
    pub lambda_max: f64,
    /// Upper bounds on `|M_ij(q)|`.
    pub max_abs: [[f64; N]; N],
    /// Lower bound on the eigenvalues of `M0(q)⁻¹ M(q)` (`M0` the nominal model at the same `q`).
    pub ratio_min: f64,
    /// Upper bound on the eigenvalues of `M0(q)⁻¹ M(q)`.
    pub ratio_max: f64,
    /// Upper bounds on `|(M(q)⁻¹)_ij|`.
    pub inverse_max_abs: [[f64; N]; N],
    /// Upper bounds on `|g_i(q)|`.
    pub gravity: [f64; N],
    /// Upper bounds on `|(C(q, q̇) q̇)_i|` for `|q̇_j| ≤ velocity_j`.
    pub coriolis: [f64; N],
    /// Largest friction torque at the speed limit: `coulomb_hi + viscous_hi · velocity`.
    pub friction: [f64; N],
    /// Friction torque jump at a reversal: `2 coulomb_hi` (from `+F_s` to `−F_s`).
    pub reversal_jump: [f64; N],
    /// Acceleration jump of joint `i` at its own reversal: `reversal_jump_i · inverse_max_abs_ii`.
    pub reversal_accel: [f64; N],
    /// Lumped load `n̄_i = gravity + coriolis + friction + disturbance` (`docs/funnel_control.md` §4.1).
    pub lumped: [f64; N],
    /// `a_max,i`: the acceleration of joint `i` alone (the others held at zero acceleration),
    /// in either direction, that the torque limit produces at every `q` in the box, `|q̇| ≤`
    /// the speed limit and every family member: `min_r (τ_max,r − n̄_r) / max|M_ri|`
    /// (§4.1's `A_pb`; `≤ 0` when the torque limit does not cover the load).
    pub accel_authority: [f64; N],
    /// Fastest acceleration any admissible torque can cause, `Σ_j max|(M⁻¹)_ij| (τ_max,j + n̄_j)`
    /// (§4.1's F0 `a_max`).
    pub accel_peak: [f64; N],
    /// The torque limit used.
    pub torque_limit: [f64; N],
    /// The margin included.
    pub margin: f64,
    /// Configurations evaluated (samples and local search).
    pub evaluations: usize,
}

/// Samples each bound's local search starts from.
const STARTS: usize = 3;

/// Compass search for a maximum of `f` from `(value, q)` within `[lo, hi]`: steps of ⅛ of each
/// range along each coordinate, halved when no move improves; at most `budget` evaluations.
/// Returns the best value and the evaluations used.
fn compass<const N: usize>(
    f: impl Fn(&[f64; N]) -> f64,
    mut value: f64,
    mut q: [f64; N],
    lo: &[f64; N],
    hi: &[f64; N],
    budget: usize,
) -> (f64, usize) {
    let mut step: [f64; N] = core::array::from_fn(|d| (hi[d] - lo[d]) / 8.0);
    let mut used = 0;
    while used < budget && (0..N).any(|d| step[d] > 1e-6 * (hi[d] - lo[d])) {
        let mut improved = false;
        'dims: for d in 0..N {
            for sign in [1.0, -1.0] {
                let mut t = q;
                t[d] = (q[d] + sign * step[d]).clamp(lo[d], hi[d]);
                if t[d] == q[d] {
                    continue;
                }
                let v = f(&t);
                used += 1;
                if v > value {
                    (value, q) = (v, t);
                    improved = true;
                    break 'dims;
                }
                if used >= budget {
                    break 'dims;
                }
            }
        }
        if !improved {
            step.iter_mut().for_each(|s| *s *= 0.5);
        }
    }
    (value, used)
}

/// A quantity to maximise over `q` (lower bounds are maximised negated).
#[derive(Clone, Copy)]
enum Objective {
    LamMax,
    LamMin,
    RatioMax,
    RatioMin,
    MAbs(usize, usize),
    InvDiag(usize),
    Grav(usize),
    Cor(usize),
}

impl Objective {
    fn of<const N: usize>(self, p: &Point<N>) -> f64 {
        match self {
            Objective::LamMax => p.lam_max,
            Objective::LamMin => -p.lam_min,
            Objective::RatioMax => p.ratio_max,
            Objective::RatioMin => -p.ratio_min,
            Objective::MAbs(i, j) => p.m_abs[i][j],
            Objective::InvDiag(i) => p.inv_diag[i],
            Objective::Grav(i) => p.grav[i],
            Objective::Cor(i) => p.cor[i],
        }
    }

    /// What its evaluation needs.
    fn need(self) -> Need {
        Need {
            eigen: matches!(self, Objective::LamMax | Objective::LamMin | Objective::RatioMax | Objective::RatioMin),
            inverse: matches!(self, Objective::InvDiag(_)),
            coriolis: matches!(self, Objective::Cor(_)),
        }
    }
}

/// The bounds of `chain`'s dynamics over `bx` and `family` (method and guarantees:
/// `docs/chain_bounds.md`). Errors name the bad parameter; every result is finite.
///
/// ```
/// use ppsmc_dynamics::bounds::{BoundsOptions, Family, OperatingBox, chain_bounds};
/// use ppsmc_dynamics::spatial::Transform;
/// use ppsmc_dynamics::{JointSpec, LinkInertial, SerialChain};
///
/// // Planar two-link arm, point masses 1 kg at 0.5 m and 1 m (q2 = 0): M11 = 0.75 + 0.5 cos q2.
/// let z = [0.0, 0.0, 1.0];
/// let joints = [JointSpec::revolute(Transform::identity(), z), JointSpec::revolute(Transform::translation([0.5, 0.0, 0.0]), z)];
/// let links = [LinkInertial::point_mass(1.0, [0.5, 0.0, 0.0]); 2];
/// let arm = SerialChain::new(joints, links)?;
/// let bx = OperatingBox::from_chain(&arm, [2.0, 2.0])?;
/// let b = chain_bounds(&arm, &bx, &Family::nominal(&arm), &BoundsOptions::new([10.0, 10.0])?)?;
/// // max M11 = 1.25 at q2 = 0; the ratio of the chain to itself is 1 (up to the margin).
/// assert!(b.max_abs[0][0] >= 1.25 && b.max_abs[0][0] <= 1.25 * 1.05 + 1e-9);
/// assert!(b.ratio_min <= 1.0 && b.ratio_min >= 0.95 - 1e-9 && b.ratio_max >= 1.0 && b.ratio_max <= 1.05 + 1e-9);
/// # Ok::<(), ppsmc::ParamError>(())
/// ```
pub fn chain_bounds<const N: usize>(
    chain: &SerialChain<f64, N>,
    bx: &OperatingBox<N>,
    family: &Family<N>,
    options: &BoundsOptions<N>,
) -> Result<ChainBounds<N>, ParamError> {
    bx.validate()?;
    family.validate()?;
    options.validate()?;
    let nominal = options.nominal.unwrap_or(*chain);
    let terms = Terms { chain, family, nominal: &nominal, vertices: family.com_vertices(), velocity: bx.velocity };
    let (lo, hi) = bx.sampled(chain);
    let at = |u: &[f64; N]| -> [f64; N] { core::array::from_fn(|d| lo[d] + u[d] * (hi[d] - lo[d])) };

    let mut objectives = vec![Objective::LamMax, Objective::LamMin, Objective::RatioMax, Objective::RatioMin];
    for i in 0..N {
        for j in 0..=i {
            objectives.push(Objective::MAbs(i, j));
        }
        objectives.push(Objective::InvDiag(i));
        objectives.push(Objective::Grav(i));
        objectives.push(Objective::Cor(i));
    }
    // Samples: the box centre, then Halton points; each objective keeps its best STARTS samples.
    let mut best: Vec<[(f64, [f64; N]); STARTS]> = vec![[(f64::NEG_INFINITY, [0.0; N]); STARTS]; objectives.len()];
    let mut evaluations = 0;
    for s in 0..options.samples {
        let q = if s == 0 { at(&[0.5; N]) } else { at(&halton::point::<N>(s as u64)) };
        let p = terms.eval(&q, Need::ALL);
        evaluations += 1;
        for (o, b) in objectives.iter().zip(best.iter_mut()) {
            let v = o.of(&p);
            if let Some(k) = b.iter().position(|x| v > x.0) {
                b[k..].rotate_right(1);
                b[k] = (v, q);
            }
        }
    }
    // Local search (compass search with halving steps) from each objective's best samples.
    let budget = options.refine * N;
    let mut value = vec![f64::NEG_INFINITY; objectives.len()];
    for ((o, b), out) in objectives.iter().zip(&best).zip(value.iter_mut()) {
        for &(v0, q0) in b.iter().filter(|x| x.0 > f64::NEG_INFINITY) {
            let (v, used) = compass(|q| o.of(&terms.eval(q, o.need())), v0, q0, &lo, &hi, budget);
            evaluations += used;
            *out = out.max(v);
        }
    }
    let up = 1.0 + options.margin;
    let down = 1.0 - options.margin;
    let mut out = ChainBounds {
        lambda_min: 0.0,
        lambda_max: 0.0,
        max_abs: [[0.0; N]; N],
        ratio_min: 0.0,
        ratio_max: 0.0,
        inverse_max_abs: [[0.0; N]; N],
        gravity: [0.0; N],
        coriolis: [0.0; N],
        friction: [0.0; N],
        reversal_jump: [0.0; N],
        reversal_accel: [0.0; N],
        lumped: [0.0; N],
        accel_authority: [0.0; N],
        accel_peak: [0.0; N],
        torque_limit: options.torque_limit,
        margin: options.margin,
        evaluations,
    };
    for (o, &v) in objectives.iter().zip(&value) {
        match *o {
            Objective::LamMax => out.lambda_max = v * up,
            Objective::LamMin => out.lambda_min = -v * down,
            Objective::RatioMax => out.ratio_max = v * up,
            Objective::RatioMin => out.ratio_min = -v * down,
            Objective::MAbs(i, j) => (out.max_abs[i][j], out.max_abs[j][i]) = (v * up, v * up),
            Objective::InvDiag(i) => out.inverse_max_abs[i][i] = v * up,
            Objective::Grav(i) => out.gravity[i] = v * up,
            Objective::Cor(i) => out.coriolis[i] = v * up,
        }
    }
    // Off the diagonal, Cauchy–Schwarz for a positive definite M⁻¹: |(M⁻¹)_ij| ≤ √((M⁻¹)_ii (M⁻¹)_jj).
    for i in 0..N {
        for j in 0..N {
            if i != j {
                out.inverse_max_abs[i][j] = (out.inverse_max_abs[i][i] * out.inverse_max_abs[j][j]).sqrt();
            }
        }
    }
    for i in 0..N {
        out.friction[i] = family.coulomb[i][1] + family.viscous[i][1] * bx.velocity[i];
        out.reversal_jump[i] = 2.0 * family.coulomb[i][1];
        out.reversal_accel[i] = out.reversal_jump[i] * out.inverse_max_abs[i][i];
        out.lumped[i] = out.gravity[i] + out.coriolis[i] + out.friction[i] + family.disturbance[i];
    }
    let tau = &options.torque_limit;
    for i in 0..N {
        out.accel_authority[i] = (0..N)
            .filter(|&r| out.max_abs[r][i] > 0.0)
            .map(|r| (tau[r] - out.lumped[r]) / out.max_abs[r][i])
            .fold(f64::INFINITY, f64::min);
        out.accel_peak[i] = (0..N).map(|j| out.inverse_max_abs[i][j] * (tau[j] + out.lumped[j])).sum();
    }
    let finite = out.lambda_min.is_finite()
        && out.lambda_max.is_finite()
        && out.ratio_min.is_finite()
        && out.ratio_max.is_finite()
        && out.accel_peak.iter().chain(&out.accel_authority).all(|x| x.is_finite());
    check(finite, "nominal", out.ratio_min, "a nominal model positive definite over the box")?;
    Ok(out)
}

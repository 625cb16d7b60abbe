//! A simulated arm of any joint count from a [`SerialChain`] model (e.g. loaded from URDF): the
//! full rigid-body dynamics with joint friction and rotor inertia, a payload that may change at
//! a given time (a pick-up), and an external disturbance torque. A controller knows only its
//! own nominal model, typically the same description with perturbed parameters.

use super::friction::StribeckFriction;
use super::{Disturbance, LinkDynamics, Plant};
use ppsmc::check;
use ppsmc::error::ParamError;
use ppsmc::state::JointState;
use ppsmc_dynamics::serial_chain::{LinkInertial, SerialChain};

/// The true arm `M(q) q̈ + C(q, q̇) q̇ + G(q) + τ_f(q̇) = τ + τ_d(t)` (eq 9).
#[derive(Clone, Debug)]
pub struct SerialChainArm<const N: usize, D> {
    truth: SerialChain<f64, N>,
    disturbance: D,
    // Stribeck friction on top of the chain's own (URDF) friction.
    friction: Option<[StribeckFriction; N]>,
    // From this time on the true model is the second one (payload changed).
    change: Option<(f64, SerialChain<f64, N>)>,
    // The joint position limits a run must stay within.
    limits: Option<[(f64, f64); N]>,
}

impl<const N: usize, D: Disturbance<N>> SerialChainArm<N, D> {
    /// The plant `truth` (with its friction, armature and payload) under the disturbance `disturbance`.
    pub fn new(truth: SerialChain<f64, N>, disturbance: D) -> Self {
        Self { truth, disturbance, friction: None, change: None, limits: None }
    }

    /// Ends a run that leaves the chain's joint position limits (a continuous joint's infinite
    /// limits never end it): [`crate::Divergence::OutsideLimits`].
    ///
    /// ```
    /// use ppsmc_dynamics::serial_chain::{JointSpec, LinkInertial, SerialChain};
    /// use ppsmc_dynamics::spatial::Transform;
    /// use ppsmc_sim::plant::{NoDisturbance, Plant};
    /// use ppsmc_sim::plant::serial_chain_arm::SerialChainArm;
    ///
    /// let mut j = JointSpec::revolute(Transform::identity(), [0.0, 0.0, 1.0]);
    /// (j.lower, j.upper) = (-1.0, 1.0);
    /// let chain = SerialChain::new([j], [LinkInertial::point_mass(1.0, [0.5, 0.0, 0.0])])?;
    /// let arm = SerialChainArm::new(chain, NoDisturbance).with_position_limits();
    /// assert_eq!(arm.position_limits(), Some([(-1.0, 1.0)]));
    /// # Ok::<(), ppsmc::ParamError>(())
    /// ```
    pub fn with_position_limits(mut self) -> Self {
        self.limits = Some(core::array::from_fn(|i| (self.truth.joints()[i].lower, self.truth.joints()[i].upper)));
        self
    }

    /// Adds Stribeck friction (eq 50) per joint, opposing motion, on top of the chain's own
    /// joint friction (from the URDF's `<dynamics>`).
    pub fn with_friction(mut self, friction: [StribeckFriction; N]) -> Result<Self, ParamError> {
        for (i, f) in friction.iter().enumerate() {
            f.validate().map_err(|e| e.renamed(super::two_link_arm::friction_name(e.name)).at_joint(i))?;
        }
        self.friction = Some(friction);
        Ok(self)
    }

    /// From time `t` on, the payload is `payload` (e.g. `Some(..)`: picked up, `None`: dropped).
    pub fn with_payload_change(mut self, t: f64, payload: Option<LinkInertial<f64>>) -> Result<Self, ParamError> {
        check::finite("payload_change.t", t)?;
        let mut after = self.truth;
        after.set_payload(payload)?;
        self.change = Some((t, after));
        Ok(self)
    }

    /// The true model at time `t`.
    pub fn model_at(&self, t: f64) -> &SerialChain<f64, N> {
        match &self.change {
            Some((tc, after)) if t >= *tc => after,
            _ => &self.truth,
        }
    }

    /// The disturbance.
    pub fn disturbance(&self) -> &D {
        &self.disturbance
    }

    /// `q̈` from the forward dynamics under `τ + τ_d(t)`; NaN if `M(q)` is not positive definite
    /// (non-finite state), which the simulator reports as divergence.
    pub fn acceleration(&self, t: f64, x: &JointState<f64, N>, tau: &[f64; N]) -> [f64; N] {
        self.acceleration_with(t, x, tau, &self.disturbance.torque(t))
    }

    /// [`SerialChainArm::acceleration`] with the disturbance `d = τ_d(t)` already evaluated.
    pub fn acceleration_with(&self, t: f64, x: &JointState<f64, N>, tau: &[f64; N], d: &[f64; N]) -> [f64; N] {
        let total: [f64; N] = match &self.friction {
            Some(f) => core::array::from_fn(|i| tau[i] + d[i] - f[i].magnitude(x.dq[i])),
            None => core::array::from_fn(|i| tau[i] + d[i]),
        };
        self.model_at(t).forward_dynamics(&x.q, &x.dq, &total).unwrap_or([f64::NAN; N])
    }
}

impl<const N: usize, D: Disturbance<N>> Plant<N> for SerialChainArm<N, D> {
    type State = JointState<f64, N>;

    fn derivative(&self, t: f64, x: &Self::State, tau: &[f64; N]) -> Self::State {
        JointState { q: x.dq, dq: self.acceleration(t, x, tau) }
    }

    /// `τ_d(t)`: evaluated by the integrator once per distinct stage time.
    fn exogenous(&self, t: f64) -> [f64; N] {
        self.disturbance.torque(t)
    }

    fn derivative_with(&self, t: f64, x: &Self::State, tau: &[f64; N], exo: &[f64; N]) -> Self::State {
        JointState { q: x.dq, dq: self.acceleration_with(t, x, tau, exo) }
    }

    fn measure(&self, x: &Self::State) -> JointState<f64, N> {
        *x
    }

    fn position_limits(&self) -> Option<[(f64, f64); N]> {
        self.limits
    }
}

impl<const N: usize, D: Disturbance<N>> LinkDynamics<N> for SerialChainArm<N, D> {
    /// The chain as the load of dual-motor joints.
    fn acceleration(&self, t: f64, q: &[f64; N], dq: &[f64; N], tau: &[f64; N]) -> [f64; N] {
        SerialChainArm::acceleration(self, t, &JointState { q: *q, dq: *dq }, tau)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::{DisturbanceFn, NoDisturbance};
    use ppsmc_dynamics::serial_chain::JointSpec;
    use ppsmc_dynamics::spatial::Transform;

    fn arm() -> SerialChain<f64, 2> {
        let z = [0.0, 0.0, 1.0];
        let l = LinkInertial::new(1.0, [0.2, 0.0, 0.0], [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.01]]);
        SerialChain::new(
            [
                JointSpec::revolute(Transform::identity(), z),
                JointSpec::revolute(Transform::translation([0.4, 0.0, 0.0]), z),
            ],
            [l, l],
        )
        .unwrap()
        .with_gravity([0.0, -9.81, 0.0])
        .unwrap()
    }

    #[test]
    fn disturbance_enters_like_a_torque() {
        let truth = arm();
        let plant = SerialChainArm::new(truth, DisturbanceFn(|t: f64| [t.sin(), 0.5]));
        let x = JointState { q: [0.4, -0.9], dq: [1.1, -0.3] };
        let tau = [3.0, -1.5];
        let a = plant.acceleration(0.7, &x, &tau);
        let quiet = SerialChainArm::new(truth, NoDisturbance);
        let shifted = quiet.acceleration(0.7, &x, &[tau[0] + 0.7f64.sin(), tau[1] + 0.5]);
        assert!((shifted[0] - a[0]).abs() < 1e-12 && (shifted[1] - a[1]).abs() < 1e-12);
    }

    #[test]
    fn payload_change_takes_effect_at_its_time() {
        let plant = SerialChainArm::new(arm(), NoDisturbance)
            .with_payload_change(1.0, Some(LinkInertial::point_mass(2.0, [0.3, 0.0, 0.0])))
            .unwrap();
        let x = JointState { q: [0.0, 0.0], dq: [0.0, 0.0] };
        let (before, after) = (plant.acceleration(0.99, &x, &[0.0; 2]), plant.acceleration(1.0, &x, &[0.0; 2]));
        // Held horizontal, the heavier arm does not fall faster but its tip torque balance changes.
        assert!((before[1] - after[1]).abs() > 1e-3);
        assert!(plant.with_payload_change(f64::NAN, None).is_err());
    }
}

//! The one stepping loop of the twin, shared by the scenario runner's plant
//! ([`super::plant`], lab-rate channels) and the design-force study's periodic runs
//! ([`super::periodic`], simulation-rate records).
//!
//! Per step `n = 1..=steps`: the caller's set-point for step `n` (slider positions reached at
//! the end of the step, velocity and acceleration feedforward for the servo), one twin step,
//! the feet's co-simulation (their contact forces of `t_n` act over `[t_n, t_{n+1}]`, see
//! [`super::payload`]), the chain check on its cadence, then the caller's observer (which may
//! stop the loop).
//!
//! Owns: the order of those actions and the broken-chain criterion ([`CHAIN_BROKEN_M`]).
//!
//! May use: [`super::Twin`], [`super::payload::FeetPayload`].

use super::payload::FeetPayload;
use super::{SimError, Twin};
use std::ops::ControlFlow;

/// Anchor separation beyond which the chain counts as broken, m (the twin's joints hold to
/// ~1e-9 m when it is healthy: a millimetre means the solver has lost the closed chain).
pub const CHAIN_BROKEN_M: f64 = 1e-3;

/// Slider set-points of one step: positions (slider-side cardan heights, the `q` of eq 2.7,
/// reached at the end of the step), m; velocity and acceleration feedforward, m/s and m/s².
/// The kinematic drive uses the positions only.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SliderSetpoint {
    pub q_m: [f64; 3],
    pub v_mps: [f64; 3],
    pub a_mps2: [f64; 3],
}

/// When the loop checks the chain: after steps `n` with `n % every_steps == phase_steps`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChainCheck {
    pub every_steps: usize,
    pub phase_steps: usize,
}

/// The feet standing on the platform, co-simulated after every step.
pub struct FeetCoupling<'a> {
    pub feet: &'a mut FeetPayload,
    /// The model link whose pose the feet stand on (the platform).
    pub platform_link: usize,
}

impl FeetCoupling<'_> {
    /// Apply the feet's forces at rest before the first step.
    fn start(&mut self, twin: &mut Twin) {
        let pose = twin.link_pose(self.platform_link);
        twin.apply_platform_forces(&self.feet.forces_on_platform(&pose));
    }

    /// Step the feet with the platform's pose after a twin step and apply their forces for the
    /// next step.
    fn couple(&mut self, twin: &mut Twin) {
        let pose = twin.link_pose(self.platform_link);
        self.feet.step(&pose);
        twin.apply_platform_forces(&self.feet.forces_on_platform(&pose));
    }
}

/// What the loop did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome {
    /// Steps taken.
    pub steps: usize,
    /// Largest anchor separation seen at the checks, m.
    pub max_anchor_error_m: f64,
    /// The observer stopped the loop early.
    pub interrupted: bool,
}

/// Run `steps` steps (see the module doc). Errors: the caller's set-point error, or
/// [`SimError::ChainBroken`] at a check.
pub fn step_loop(
    twin: &mut Twin,
    mut feet: Option<FeetCoupling<'_>>,
    steps: usize,
    check: ChainCheck,
    mut setpoint: impl FnMut(usize) -> Result<SliderSetpoint, SimError>,
    mut observe: impl FnMut(&Twin, Option<&FeetPayload>, usize) -> ControlFlow<()>,
) -> Result<StepOutcome, SimError> {
    if let Some(f) = feet.as_mut() {
        f.start(twin);
    }
    let mut outcome = StepOutcome {
        steps: 0,
        max_anchor_error_m: 0.0,
        interrupted: false,
    };
    for n in 1..=steps {
        let sp = setpoint(n)?;
        twin.step_with(&sp.q_m, &sp.v_mps, &sp.a_mps2);
        if let Some(f) = feet.as_mut() {
            f.couple(twin);
        }
        outcome.steps = n;
        if n % check.every_steps.max(1) == check.phase_steps {
            let (error_m, joint) = twin.max_anchor_error_m();
            outcome.max_anchor_error_m = outcome.max_anchor_error_m.max(error_m);
            if error_m > CHAIN_BROKEN_M {
                return Err(SimError::ChainBroken {
                    joint,
                    error_m,
                    limit_m: CHAIN_BROKEN_M,
                    step: twin.steps(),
                });
            }
        }
        if observe(twin, feet.as_ref().map(|f| &*f.feet), n).is_break() {
            outcome.interrupted = true;
            break;
        }
    }
    Ok(outcome)
}

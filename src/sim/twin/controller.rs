//! The servo cascade as a digital controller (issue 14 item 1, "the servo as PI velocity + P
//! position at a controller rate"): the model file's `servo.controller_rate_hz` above 0.
//!
//! Owns: the samples (every `1/rate` s of twin time, at the first step that starts at or after
//! the sample time), the force computed at each sample and the force held between samples.
//! May use: nothing of rapier; the twin (`super`) reads the nuts and applies the held force.
//!
//! The law at sample `n`: `F_n = k e_n + c (v_set − v)_n + g I_n` with `e` the position error,
//! `(k, c, g)` the cascade's spring, damper and integral gain (`ServoParams::loop_spring`,
//! `integral_gain`) and `I_n = I_{n−1} + T e_n` (the rectangle rule). `F_n` is applied from
//! sample `n + 1` to sample `n + 2` (one period of computation, then a zero-order hold): for
//! the in-band response a lag of `1.5 T`, which the linear model carries as a Padé(1,1) delay
//! (`sim::linear`). The acceleration feedforward is not sampled: a torque feedforward enters at
//! the drive's current loop, tens of kHz (an assumption, as the rate itself: the thesis gives no
//! drive data).
//!
//! What the linear model's single lag leaves out (small at 1/32000 s, where the twin and the
//! model agree within 0.05 % on z; not measured at the runner's 1/8192 s): the velocity error
//! is read at `t − h/2` (the twin's velocities are the step before's means), so the damper's
//! path lags `1.5 T + h/2`; the rectangle rule's integral leads by `T/2`; and the hold's
//! magnitude droop (`sinc(ωT/2)`, 0.999 at 100 Hz and 4 kHz) is not in the all-pass Padé form.

/// The digital cascade's state for the three nuts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct DigitalLoop {
    /// The sample period `T`, s.
    pub(crate) period_s: f64,
    /// Samples taken: the next is at `samples · T` (a count, so that the schedule does not
    /// drift by rounding as a running sum of periods would).
    samples: u64,
    /// The force computed at the last sample, applied from the next one, N.
    pending_n: [f64; 3],
    /// The force applied now, N.
    held_n: [f64; 3],
    /// `∫ e dt` by the rectangle rule over the samples, m·s.
    integral_m_s: [f64; 3],
    /// The set-point velocity of the step before, m/s: the command's velocity at the instant
    /// the nut's velocity is read (see [`Self::sample_velocity_set_point`]).
    previous_velocity_set_point_mps: [f64; 3],
}

/// What the controller reads of nut `i` at a sample: the position error and the velocity error
/// (set-point less nut, relative to the base), m and m/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LoopSample {
    pub(crate) error_m: f64,
    pub(crate) velocity_error_mps: f64,
}

impl DigitalLoop {
    /// A controller sampling at `rate_hz`, its first sample at time 0, holding no force.
    pub(crate) fn new(rate_hz: f64) -> Self {
        Self {
            period_s: 1.0 / rate_hz,
            samples: 0,
            pending_n: [0.0; 3],
            held_n: [0.0; 3],
            integral_m_s: [0.0; 3],
            previous_velocity_set_point_mps: [0.0; 3],
        }
    }

    /// The set-point velocity to pair with the nut's velocity read at a step's start, and the
    /// step's own, `v_mps`, kept for the next step. Why the step before's: the twin's velocities
    /// at a step's start are the step before's mean velocities (symplectic Euler: `t − h/2`),
    /// and the runner's velocity set-point of a step is its mean (`t + h/2`); pairing the two
    /// of one step gave the command a lead of one step over the measurement (+0.020 rad on the
    /// z drive FRF at 100 Hz at 1/32000 s, against the linear model, whatever the rate).
    pub(crate) fn sample_velocity_set_point(&mut self, v_mps: [f64; 3]) -> [f64; 3] {
        std::mem::replace(&mut self.previous_velocity_set_point_mps, v_mps)
    }

    /// Whether the step starting at `t_s` (of length `h_s`) takes a sample: the first step
    /// that starts at or after the sample time (within a millionth of a step, so that a period
    /// of whole steps samples on the same step every time).
    pub(crate) fn due(&self, t_s: f64, h_s: f64) -> bool {
        t_s >= self.samples as f64 * self.period_s - 1e-6 * h_s
    }

    /// Take a sample: the pending force becomes the held one, `samples` and the gains
    /// `(k, c, g)` give the new pending force; the integral advances by one period, except on a
    /// nut whose drive is at its torque limit (`saturated`: conditional anti-windup, as the
    /// continuous loop's).
    pub(crate) fn sample(
        &mut self,
        samples: [LoopSample; 3],
        saturated: [bool; 3],
        (k, c, g): (f64, f64, f64),
    ) {
        self.held_n = self.pending_n;
        for (i, s) in samples.iter().enumerate() {
            if !saturated[i] {
                self.integral_m_s[i] += self.period_s * s.error_m;
            }
            self.pending_n[i] = k * s.error_m + c * s.velocity_error_mps + g * self.integral_m_s[i];
        }
        self.samples += 1;
    }

    /// The force the controller applies to nut `i` now, N.
    pub(crate) fn held_n(&self, i: usize) -> f64 {
        self.held_n[i]
    }
}

//! Payload models carried by the shaker's platform.
//!
//! Owns: [`standing`], the rigid and 2-DOF standing-body payloads and the `GroundContact`
//! interface; [`foot_ankle`], the 7-DOF planar foot-ankle model of thesis Ch. IV (linearised
//! Lagrangian, transmissibility and apparent mass, parameter identification, sensitivity,
//! insoles, and a discrete-time stepper for coupling with the platform simulation).
//!
//! May use: nalgebra, serde, thiserror, rand/rand_chacha. Pure math: nothing of rapier or rerun
//! (the coupling with the platform lives in `sim` and talks to this module through plain
//! numbers: ground motion in, contact force out).

pub mod foot_ankle;
pub mod standing;

//! Tests of `deltatwin::body` (the foot-ankle model of Ch. IV).

mod foot_ankle;
mod foot_ankle_fit;
mod foot_ankle_stepper;
mod foot_ankle_thesis;
mod fuzz;
mod standing;

//! Tests of `deltatwin::sim`, the rapier twin.

mod bushing;
mod compliant_runner;
mod design_forces;
mod feet;
mod friction;
mod hysteretic;
mod inverse_dynamics;
mod linear;
mod linear_plant;
mod modal;
mod payload;
mod peer;
mod plant;
mod pose;
mod precheck;
mod rapier_contract;
mod sensors;
mod servo;
mod standing;
mod statics;
mod step_convergence;
mod tracking;

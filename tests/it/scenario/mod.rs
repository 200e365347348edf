//! Tests of `deltatwin::scenario`: the shipped files and the runner.

mod exposure;
mod files;
mod fuzz;
pub(crate) mod run;

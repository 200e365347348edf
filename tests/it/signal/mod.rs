//! Tests of `deltatwin::signal`.

mod analytic;
mod drive;
mod integrate;
mod multisine;
mod noise;
mod properties;
mod resample;
mod rng;
mod sine;

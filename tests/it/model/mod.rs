//! Tests of `deltatwin::model`.

mod fuzz;
mod named;
mod params;

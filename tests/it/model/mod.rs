//! Tests of `deltatwin::model`.

mod fuzz;
mod params;

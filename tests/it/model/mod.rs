//! Tests of `deltatwin::model`.

mod named;
mod params;

//! Tests of `deltatwin::model`.

mod params;

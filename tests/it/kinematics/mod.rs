//! Tests of `deltatwin::kinematics`.

mod geometry;

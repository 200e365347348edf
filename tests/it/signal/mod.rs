//! Tests of `deltatwin::signal`.

mod properties;

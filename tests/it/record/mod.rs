//! Tests of `deltatwin::record`.

mod readback;

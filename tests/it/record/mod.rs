//! Tests of `deltatwin::record`.

mod layout;
mod readback;

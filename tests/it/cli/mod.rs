//! The `deltatwin` binary end to end.

mod foot;
mod foundation;

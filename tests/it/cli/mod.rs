//! The `deltatwin` binary end to end.

mod exposure_run;
mod foot;
mod foundation;
mod modal_fit;

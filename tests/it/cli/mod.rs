//! The `deltatwin` binary end to end.

mod bench;
mod exposure_run;
mod foot;
mod foundation;
mod hostile;
mod modal;
mod modal_fit;
mod study;
mod whatif;

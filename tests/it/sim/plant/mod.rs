//! Tests of `src/sim/plant/` (`deltatwin::sim::plant`).
mod channels;

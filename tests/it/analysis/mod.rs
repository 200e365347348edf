//! Tests of `deltatwin::analysis`.

mod exposure;
mod oracles;
mod scipy;

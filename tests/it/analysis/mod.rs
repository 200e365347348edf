//! Tests of `deltatwin::analysis`.

mod oracles;
mod scipy;

//! Tests of `deltatwin::analysis`.

mod exposure;
mod modal_fit;
mod oracles;
mod scipy;
mod spectrum;
mod window;

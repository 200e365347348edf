//! Tests of `deltatwin::exchange`: the `.npz` state space in scipy, UFF 58/55 in pyuff, the UFF
//! 58 reader.

mod npz;
mod uff;

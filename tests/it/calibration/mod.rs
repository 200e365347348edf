//! Tests of `deltatwin::calibration`: the bounded least-squares solver against problems with
//! a known minimum, the MAC pairing, the targets file's refusals, and the calibration of the
//! shipped model (its targets met, reproducible bit for bit).

mod lsq;
mod run;
mod targets;

//! File formats other tools read (issue 12 item 7): the state-space model as a NumPy `.npz`
//! (scipy.signal, Sandia Rattlesnake's state-space virtual hardware), FRFs as Universal File
//! Format dataset 58 and modes as dataset 55 (pyuff, modal software), and a UFF 58 reader for
//! imported FRFs.
//!
//! Owns: the bytes and text of those formats. Uses [`crate::linear`] for the state-space type
//! and nalgebra's complex numbers; writes no files itself (the binary writes the bytes
//! atomically through `report::write_atomic`), so it stays testable in memory.

pub mod npz;
pub mod uff;

pub use npz::{NpzError, state_space_npz};
pub use uff::{Frf, ModeShape, UffError, read_uff58, uff55, uff58};

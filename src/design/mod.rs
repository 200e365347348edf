//! design (to be written)

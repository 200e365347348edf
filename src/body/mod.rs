//! body (to be written)
pub mod standing;

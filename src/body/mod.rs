//! body (to be written)

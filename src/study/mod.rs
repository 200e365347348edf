//! study (to be written)

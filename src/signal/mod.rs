//! signal (to be written)

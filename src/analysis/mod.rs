//! analysis (to be written)

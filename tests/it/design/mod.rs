//! Tests of `deltatwin::design` (the atlas of 2.1.2).

mod atlas;
mod atlas_laws;
mod bearing;
mod drive;
mod synthesis;

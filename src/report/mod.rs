//! Results as files for people: PNG plots ([`plot`]). (JSON and CSV are written by the commands
//! themselves with serde.)

pub mod plot;

//! VES validation suite (cases are added module by module).
#![forbid(unsafe_code)]
pub mod analytic;

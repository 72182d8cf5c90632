//! FMI 2.0 modelDescription types (work in progress).
pub mod table;

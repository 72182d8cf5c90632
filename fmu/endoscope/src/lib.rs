//! VesEndoscope FMU (in progress).

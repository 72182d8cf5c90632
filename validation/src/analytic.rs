//! Analytic validation cases.

//! Tests: montecarlo (being built).

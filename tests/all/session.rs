//! Tests: session (being built).

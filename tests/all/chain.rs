//! Tests: chain (being built).

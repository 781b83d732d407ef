//! Tests: lifemod (being built).

//! Thelen 2003: reference, parity and bad-input tests.

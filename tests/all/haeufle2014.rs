//! Haeufle et al. 2014: reference, parity and bad-input tests.

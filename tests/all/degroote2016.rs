//! DeGroote-Fregly 2016: reference, parity and bad-input tests.

//! MuJoCo muscle: reference, parity and bad-input tests.

//! Spec files (TOML): a population and a protocol in one file.

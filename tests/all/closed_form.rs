//! closed_form tests

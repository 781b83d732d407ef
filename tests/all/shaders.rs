//! shaders tests

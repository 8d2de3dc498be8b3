//! skin-shaders

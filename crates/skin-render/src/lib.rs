//! skin-render

//! skin-profile

//! skin-graph

//! skin-vk

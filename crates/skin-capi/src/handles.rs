//! Handles: what a `skin_context *` or `skin_renderer *` really is. The pointer is never
//! dereferenced: its value encodes a kind tag, a slot of a process-wide registry and the slot's
//! generation. Destroying an object bumps its slot's generation, so a destroyed handle (or a
//! handle of the other kind, or one this library never made) is looked up, not trusted, and gives
//! `SKIN_ERROR_INVALID_HANDLE` instead of undefined behaviour.
//!
//! Layout of a handle on 64-bit targets: bits 56..64 the kind, 32..56 the generation (24 bits),
//! 0..32 the slot index + 1 (never 0, so no handle is NULL). On 32-bit targets: 28..32 kind,
//! 16..28 generation, 0..16 index + 1. A slot's generation wraps after 2^24 (2^12) reuses; freed
//! slots are reused oldest first, so a stale handle would need that many create/destroy cycles
//! of other objects to alias a live one.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};

#[cfg(target_pointer_width = "64")]
mod bits {
    pub const KIND_SHIFT: u32 = 56;
    pub const GENERATION_SHIFT: u32 = 32;
    pub const GENERATION_MASK: usize = (1 << 24) - 1;
    pub const INDEX_MASK: usize = (1 << 32) - 1;
}
#[cfg(target_pointer_width = "32")]
mod bits {
    pub const KIND_SHIFT: u32 = 28;
    pub const GENERATION_SHIFT: u32 = 16;
    pub const GENERATION_MASK: usize = (1 << 12) - 1;
    pub const INDEX_MASK: usize = (1 << 16) - 1;
}

/// Which registry a handle belongs to (its top bits).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    Context = 0xC,
    Renderer = 0xE,
}

impl Kind {
    pub(crate) fn c_name(self) -> &'static str {
        match self {
            Kind::Context => "skin_context",
            Kind::Renderer => "skin_renderer",
        }
    }
}

struct Slot<T> {
    generation: usize,
    value: Option<Arc<T>>,
}

/// Live objects of one kind.
pub(crate) struct Registry<T> {
    kind: Kind,
    slots: Vec<Slot<T>>,
    free: VecDeque<usize>,
}

impl<T> Registry<T> {
    pub(crate) const fn new(kind: Kind) -> Self {
        Registry {
            kind,
            slots: Vec::new(),
            free: VecDeque::new(),
        }
    }

    fn encode(&self, index: usize, generation: usize) -> usize {
        ((self.kind as usize) << bits::KIND_SHIFT)
            | ((generation & bits::GENERATION_MASK) << bits::GENERATION_SHIFT)
            | (index + 1)
    }

    /// `(index, generation)` of a handle of this kind (not yet checked against the slots).
    fn decode(&self, handle: usize) -> Option<(usize, usize)> {
        let kind = handle >> bits::KIND_SHIFT;
        let index = (handle & bits::INDEX_MASK).checked_sub(1)?;
        let generation = (handle >> bits::GENERATION_SHIFT) & bits::GENERATION_MASK;
        (kind == self.kind as usize).then_some((index, generation))
    }

    /// Stores `value`; returns its handle. `None` when every index is taken.
    pub(crate) fn insert(&mut self, value: Arc<T>) -> Option<usize> {
        let index = match self.free.pop_front() {
            Some(i) => i,
            None if self.slots.len() < bits::INDEX_MASK => {
                self.slots.push(Slot {
                    generation: 0,
                    value: None,
                });
                self.slots.len() - 1
            }
            None => return None,
        };
        let slot = &mut self.slots[index];
        slot.value = Some(value);
        let generation = slot.generation;
        Some(self.encode(index, generation))
    }

    /// The live object a handle names.
    pub(crate) fn get(&self, handle: usize) -> Option<Arc<T>> {
        let (index, generation) = self.decode(handle)?;
        let slot = self.slots.get(index)?;
        (slot.generation == generation)
            .then(|| slot.value.clone())
            .flatten()
    }

    /// Forgets the object (its handle and every copy of it become invalid).
    pub(crate) fn remove(&mut self, handle: usize) -> Option<Arc<T>> {
        let (index, generation) = self.decode(handle)?;
        let slot = self.slots.get_mut(index)?;
        if slot.generation != generation {
            return None;
        }
        let value = slot.value.take()?;
        slot.generation = (slot.generation + 1) & bits::GENERATION_MASK;
        self.free.push_back(index);
        Some(value)
    }
}

/// Locks a registry even after a panic elsewhere (its state is always consistent: each method
/// completes its few assignments or does nothing).
pub(crate) fn lock<T>(registry: &Mutex<Registry<T>>) -> std::sync::MutexGuard<'_, Registry<T>> {
    registry.lock().unwrap_or_else(|e| e.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn destroyed_handles_and_handles_of_the_other_kind_are_not_found() {
        let mut contexts = Registry::new(Kind::Context);
        let mut renderers = Registry::<u32>::new(Kind::Renderer);
        let a = contexts.insert(Arc::new(1u32)).unwrap();
        assert_ne!(a, 0, "no handle is NULL");
        assert_eq!(contexts.get(a).as_deref(), Some(&1));
        assert!(
            renderers.get(a).is_none(),
            "a context handle is no renderer"
        );
        assert_eq!(contexts.remove(a).as_deref(), Some(&1));
        assert!(contexts.get(a).is_none(), "destroyed");
        assert!(contexts.remove(a).is_none(), "destroyed twice");
        // The slot is reused with a new generation: the old handle still names nothing.
        let b = contexts.insert(Arc::new(2u32)).unwrap();
        assert_ne!(a, b);
        assert!(contexts.get(a).is_none());
        assert_eq!(contexts.get(b).as_deref(), Some(&2));
        // Garbage: index 0 (NULL), an index past the slots, a pointer-looking value.
        for bad in [0usize, a + 1000, 0x7fff_1234_5670] {
            assert!(contexts.get(bad).is_none(), "{bad:#x}");
        }
        let r = renderers.insert(Arc::new(7)).unwrap();
        assert!(contexts.get(r).is_none());
    }
}

//! Reusing a compiled plan across frames while the graph's structure does not change.

use std::collections::HashMap;
use std::sync::Arc;

use crate::compile::{compile, Plan};
use crate::decl::{GraphDecl, Structure};
use crate::error::GraphError;

/// Plans keyed by [`GraphDecl::structural_hash`]. A hit also compares the full structure, so a
/// hash collision can only cost a recompile, never a wrong plan.
#[derive(Default)]
pub struct GraphCache {
    entries: HashMap<u64, (Structure, Arc<Plan>)>,
    /// Keep at most this many plans (a renderer alternates between a few graph shapes).
    capacity: usize,
    hits: u64,
    misses: u64,
    last_hit: bool,
}

impl GraphCache {
    /// A cache keeping up to 8 plans.
    pub fn new() -> Self {
        Self::with_capacity(8)
    }

    pub fn with_capacity(capacity: usize) -> Self {
        GraphCache {
            capacity: capacity.max(1),
            ..Default::default()
        }
    }

    /// The plan for `decl`: reused when an identical structure was compiled before.
    pub fn compile(&mut self, decl: &GraphDecl) -> Result<Arc<Plan>, GraphError> {
        let hash = decl.structural_hash();
        if let Some((structure, plan)) = self.entries.get(&hash) {
            if *structure == decl.structure {
                self.hits += 1;
                self.last_hit = true;
                return Ok(Arc::clone(plan));
            }
        }
        self.misses += 1;
        self.last_hit = false;
        let plan = Arc::new(compile(decl)?);
        if self.entries.len() >= self.capacity {
            self.entries.clear();
        }
        self.entries
            .insert(hash, (decl.structure.clone(), Arc::clone(&plan)));
        Ok(plan)
    }

    /// Did the last `compile` reuse a cached plan?
    pub fn last_was_hit(&self) -> bool {
        self.last_hit
    }
    pub fn hits(&self) -> u64 {
        self.hits
    }
    pub fn misses(&self) -> u64 {
        self.misses
    }
}

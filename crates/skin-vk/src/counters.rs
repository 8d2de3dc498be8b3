//! What a frame costs the CPU beyond recording: device memory allocations and calls that block
//! until the GPU finishes something, counted by kind. A steady-state frame should add nothing to
//! either, except [`BlockingWait::SlotReuseFence`]: waiting for the frame that last used a
//! frame-in-flight slot (frame N - frames_in_flight) is the normal contract, counted apart.

use std::fmt;
use std::sync::atomic::{AtomicU64, Ordering};

use crate::context::Context;

/// A call that blocks the CPU until the GPU has done something.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BlockingWait {
    /// `vkDeviceWaitIdle`.
    DeviceWaitIdle,
    /// `vkQueueWaitIdle`.
    QueueWaitIdle,
    /// The fence of a one-shot submission ([`Context::submit_and_wait`]: uploads, readbacks).
    OneShotFence,
    /// The fence of the frame just submitted (a frame that is read back, or a final drain).
    FrameFence,
    /// The fence of the frame that last used a frame slot, waited on before reusing the slot.
    /// Only counted when the fence was not signalled yet (when the CPU really waited).
    SlotReuseFence,
    /// Query results read with `VK_QUERY_RESULT_WAIT_BIT`.
    QueryResults,
}

impl BlockingWait {
    const ALL: [BlockingWait; 6] = [
        BlockingWait::DeviceWaitIdle,
        BlockingWait::QueueWaitIdle,
        BlockingWait::OneShotFence,
        BlockingWait::FrameFence,
        BlockingWait::SlotReuseFence,
        BlockingWait::QueryResults,
    ];

    fn index(self) -> usize {
        self as usize
    }
}

/// A snapshot of [`Context::counters`]. Subtract two with [`Counters::since`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    /// Device memory allocations made through the context (`gpu-allocator` allocations).
    pub allocations: u64,
    /// Blocking calls by kind, indexed as [`BlockingWait`] is declared.
    waits: [u64; 6],
}

impl Counters {
    /// Blocking calls of one kind.
    pub fn waits(&self, kind: BlockingWait) -> u64 {
        self.waits[kind.index()]
    }

    /// Every blocking call except [`BlockingWait::SlotReuseFence`] (what a steady-state frame
    /// must not make).
    pub fn blocking_calls(&self) -> u64 {
        BlockingWait::ALL
            .iter()
            .filter(|&&k| k != BlockingWait::SlotReuseFence)
            .map(|&k| self.waits(k))
            .sum()
    }

    /// What happened between `earlier` and `self`.
    pub fn since(&self, earlier: &Counters) -> Counters {
        let mut waits = [0; 6];
        for (i, w) in waits.iter_mut().enumerate() {
            *w = self.waits[i].saturating_sub(earlier.waits[i]);
        }
        Counters {
            allocations: self.allocations.saturating_sub(earlier.allocations),
            waits,
        }
    }
}

impl fmt::Display for Counters {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} allocation(s), {} blocking call(s)",
            self.allocations,
            self.blocking_calls()
        )?;
        let kinds: Vec<String> = BlockingWait::ALL
            .iter()
            .filter(|&&k| self.waits(k) > 0)
            .map(|&k| format!("{k:?} {}", self.waits(k)))
            .collect();
        if !kinds.is_empty() {
            write!(f, " ({})", kinds.join(", "))?;
        }
        Ok(())
    }
}

/// The context's counters (atomics: recorded from any thread).
#[derive(Default)]
pub(crate) struct WaitCounters {
    waits: [AtomicU64; 6],
}

impl Context {
    /// Device memory allocations and blocking calls so far.
    pub fn counters(&self) -> Counters {
        let mut waits = [0; 6];
        for (i, w) in waits.iter_mut().enumerate() {
            *w = self.wait_counters.waits[i].load(Ordering::Relaxed);
        }
        Counters {
            allocations: self.allocation_count(),
            waits,
        }
    }

    /// Count one blocking call (called next to every blocking Vulkan call in this crate).
    pub(crate) fn count_wait(&self, kind: BlockingWait) {
        self.wait_counters.waits[kind.index()].fetch_add(1, Ordering::Relaxed);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn since_subtracts_and_slot_reuse_is_counted_apart() {
        let mut a = Counters::default();
        let mut b = Counters {
            allocations: 3,
            ..Default::default()
        };
        a.waits[BlockingWait::OneShotFence.index()] = 2;
        b.waits[BlockingWait::OneShotFence.index()] = 5;
        b.waits[BlockingWait::SlotReuseFence.index()] = 7;
        let d = b.since(&a);
        assert_eq!(d.allocations, 3);
        assert_eq!(d.waits(BlockingWait::OneShotFence), 3);
        assert_eq!(d.waits(BlockingWait::SlotReuseFence), 7);
        assert_eq!(
            d.blocking_calls(),
            3,
            "slot-reuse waits are not blocking calls"
        );
        assert_eq!(
            d.to_string(),
            "3 allocation(s), 3 blocking call(s) (OneShotFence 3, SlotReuseFence 7)"
        );
    }
}

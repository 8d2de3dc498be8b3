//! Fault injection, for tests of error paths: make the Nth device memory allocation, object
//! creation or queue submission fail as the driver would report running out of memory, and
//! record every such call so that a test can fail each one in turn.
//!
//! Every fallible call of this crate that creates something or submits work passes through
//! [`Context::fault_point`] first: one relaxed atomic load when no plan is armed. The failure
//! looks exactly like the real one: an allocation returns [`crate::VkError::Alloc`] with
//! `AllocationError::OutOfMemory` (what `gpu-allocator` returns when `vkAllocateMemory` runs out),
//! every other call its `VK_ERROR_OUT_OF_DEVICE_MEMORY` (a result each of them may return).
//!
//! ```no_run
//! # fn make_everything(ctx: &skin_vk::Context) -> Result<(), skin_vk::VkError> { Ok(()) }
//! use skin_vk::{FaultPlan, testing::test_context};
//! let ctx = test_context("faults");
//! ctx.arm_faults(FaultPlan::record());
//! make_everything(&ctx).unwrap();
//! let calls = ctx.disarm_faults().points.len();
//! for n in 1..=calls {
//!     ctx.arm_faults(FaultPlan::fail_nth(n));
//!     assert!(make_everything(&ctx).is_err());
//!     let log = ctx.disarm_faults();
//!     println!("failed {:?}", log.failed);
//! }
//! ctx.finish().unwrap();
//! ```

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, MutexGuard};

use ash::vk;

use crate::context::Context;

/// What a fault point does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FaultKind {
    /// A device memory allocation (`gpu-allocator`; `vkAllocateMemory` when it needs a block).
    Allocation,
    /// An object creation: `vkCreateImage`, `vkCreateImageView`, `vkCreateBuffer`,
    /// `vkCreateSampler`, `vkCreateShaderModule`, `vkCreateDescriptorSetLayout`,
    /// `vkCreatePipelineLayout`, `vkCreate{Graphics,Compute}Pipelines`, `vkCreateQueryPool`,
    /// `vkCreateEvent`, `vkCreateFence`, `vkCreateCommandPool`, `vkAllocateCommandBuffers`.
    Object,
    /// A queue submission (`vkQueueSubmit2`).
    Submit,
}

impl FaultKind {
    pub const ALL: [FaultKind; 3] = [FaultKind::Allocation, FaultKind::Object, FaultKind::Submit];
}

/// Which fault points an armed plan counts, and which one of them fails.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FaultPlan {
    /// The kinds counted; the others pass untouched.
    pub kinds: Vec<FaultKind>,
    /// The 1-based index, among the counted points, of the one that fails; `None` fails none
    /// (the plan only records).
    pub fail_at: Option<usize>,
}

impl FaultPlan {
    /// Record every fault point, fail none.
    pub fn record() -> FaultPlan {
        FaultPlan {
            kinds: FaultKind::ALL.to_vec(),
            fail_at: None,
        }
    }

    /// Fail the `n`-th fault point (1-based) of any kind, and only it.
    pub fn fail_nth(n: usize) -> FaultPlan {
        FaultPlan {
            fail_at: Some(n),
            ..FaultPlan::record()
        }
    }

    /// Count only points of `kinds`.
    pub fn only(self, kinds: &[FaultKind]) -> FaultPlan {
        FaultPlan {
            kinds: kinds.to_vec(),
            ..self
        }
    }
}

/// One call that passed a fault point while a plan was armed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FaultPoint {
    pub kind: FaultKind,
    /// The Vulkan call (`"vkAllocateMemory"` for allocations).
    pub call: &'static str,
    /// The debug name of what it was creating or submitting.
    pub object: String,
}

impl std::fmt::Display for FaultPoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} ({:?})", self.call, self.object)
    }
}

/// What an armed plan saw: every counted point in order, and the one it failed.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct FaultLog {
    pub points: Vec<FaultPoint>,
    /// The failed point and its 1-based index.
    pub failed: Option<(usize, FaultPoint)>,
}

#[derive(Default)]
struct Armed {
    plan: Option<FaultPlan>,
    log: FaultLog,
}

/// The context's injector: off unless a test arms it.
#[derive(Default)]
pub(crate) struct Faults {
    armed: AtomicBool,
    state: Mutex<Armed>,
}

impl Faults {
    fn lock(&self) -> MutexGuard<'_, Armed> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }
}

impl Context {
    /// Arm `plan` (replacing any armed one and its log). For tests of error paths.
    pub fn arm_faults(&self, plan: FaultPlan) {
        let mut s = self.faults.lock();
        s.plan = Some(plan);
        s.log = FaultLog::default();
        self.faults.armed.store(true, Ordering::SeqCst);
    }

    /// Disarm the plan and return what it saw (empty if none was armed).
    pub fn disarm_faults(&self) -> FaultLog {
        let mut s = self.faults.lock();
        self.faults.armed.store(false, Ordering::SeqCst);
        s.plan = None;
        std::mem::take(&mut s.log)
    }

    /// Passed by every fallible creation and submission of this crate before it calls the
    /// driver: `Err(VK_ERROR_OUT_OF_DEVICE_MEMORY)` when the armed plan fails this point.
    pub(crate) fn fault_point(
        &self,
        kind: FaultKind,
        call: &'static str,
        object: &str,
    ) -> Result<(), vk::Result> {
        if !self.faults.armed.load(Ordering::Relaxed) {
            return Ok(());
        }
        let mut s = self.faults.lock();
        let Some(plan) = &s.plan else { return Ok(()) };
        if !plan.kinds.contains(&kind) {
            return Ok(());
        }
        let fail_at = plan.fail_at;
        let point = FaultPoint {
            kind,
            call,
            object: object.to_owned(),
        };
        s.log.points.push(point.clone());
        let index = s.log.points.len();
        if fail_at == Some(index) {
            s.log.failed = Some((index, point));
            return Err(vk::Result::ERROR_OUT_OF_DEVICE_MEMORY);
        }
        Ok(())
    }
}

impl Context {
    /// `make` (a `vkCreate*` or `vkAllocateCommandBuffers` call) behind its fault point; an error
    /// names the call and the object.
    pub(crate) fn create<T>(
        &self,
        call: &'static str,
        object: &str,
        make: impl FnOnce() -> Result<T, vk::Result>,
    ) -> Result<T, crate::VkError> {
        use crate::error::VkResultExt;
        self.fault_point(FaultKind::Object, call, object)
            .and_then(|()| make())
            .for_object(call, object)
    }
}

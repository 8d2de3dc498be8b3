//! Timestamp queries: one begin/end pair per named scope.

use ash::vk;

use crate::context::{Context, ObjectKind};
use crate::counters::BlockingWait;
use crate::error::{VkError, VkResultExt};

/// GPU scope timer. Per frame: `reset` (outside any render pass), then `begin`/`end` pairs
/// (nesting allowed), submit, wait for the fence, then `resolve`.
///
/// Without waiting (frames in flight): [`GpuTimer::try_resolve`] reads the scopes only once all of
/// them are available, so it also tells whether the frame that wrote them has finished; with
/// `hostQueryReset`, [`GpuTimer::reset_on_host`] replaces the recorded `reset`, so that queries of
/// a frame not executed yet read as unavailable (not as the previous frame's results).
pub struct GpuTimer {
    pool: vk::QueryPool,
    max_scopes: u32,
    /// `(name, begin query, end query)`; the end is `None` while open.
    scopes: Vec<(String, u32, Option<u32>)>,
    open: Vec<usize>,
    next_query: u32,
}

impl GpuTimer {
    pub fn new(ctx: &Context, max_scopes: u32) -> Result<GpuTimer, VkError> {
        if ctx.device_info().timestamp_valid_bits == 0 {
            return Err(VkError::TimestampsUnsupported);
        }
        if max_scopes == 0 {
            return Err(VkError::InvalidParameter {
                param: "max_scopes",
                reason: "must be at least 1".into(),
            });
        }
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::TIMESTAMP)
            .query_count(max_scopes * 2);
        // SAFETY: valid create info.
        let pool =
            unsafe { ctx.device().create_query_pool(&info, None) }.call("vkCreateQueryPool")?;
        ctx.track(ObjectKind::QueryPool, pool, "GpuTimer queries");
        Ok(GpuTimer {
            pool,
            max_scopes,
            scopes: Vec::new(),
            open: Vec::new(),
            next_query: 0,
        })
    }

    /// Reset all queries and forget last frame's scopes (record at frame start).
    pub fn reset(&mut self, ctx: &Context, cmd: vk::CommandBuffer) {
        // SAFETY: `cmd` is recording outside a render pass; the range is the whole pool.
        unsafe {
            ctx.device()
                .cmd_reset_query_pool(cmd, self.pool, 0, self.max_scopes * 2)
        };
        self.scopes.clear();
        self.open.clear();
        self.next_query = 0;
    }

    /// Reset all queries from the host (`vkResetQueryPool`) and forget the scopes, instead of
    /// [`GpuTimer::reset`] in the command buffer. Returns false (and does nothing) when the
    /// device's `hostQueryReset` feature is not enabled. The GPU must not be using the queries:
    /// call it once [`GpuTimer::try_resolve`] found them available, or before their first use.
    pub fn reset_on_host(&mut self, ctx: &Context) -> bool {
        if !ctx.device_info().host_query_reset {
            return false;
        }
        // SAFETY: hostQueryReset is enabled; no pending GPU work uses the pool (caller's contract).
        unsafe {
            ctx.device()
                .reset_query_pool(self.pool, 0, self.max_scopes * 2)
        };
        self.scopes.clear();
        self.open.clear();
        self.next_query = 0;
        true
    }

    /// Open a scope: timestamp at TOP_OF_PIPE. Scopes beyond `max_scopes` are silently not
    /// timed (they do not appear in `resolve`).
    pub fn begin(&mut self, ctx: &Context, cmd: vk::CommandBuffer, name: &str) {
        if self.next_query + 2 > self.max_scopes * 2 {
            self.open.push(usize::MAX);
            return;
        }
        let q = self.next_query;
        self.next_query += 2;
        // SAFETY: query `q` was reset by `reset` in this command buffer (caller's contract).
        unsafe {
            ctx.device().cmd_write_timestamp2(
                cmd,
                vk::PipelineStageFlags2::TOP_OF_PIPE,
                self.pool,
                q,
            )
        };
        self.open.push(self.scopes.len());
        self.scopes.push((name.to_owned(), q, None));
    }

    /// Close the innermost open scope: timestamp once ALL_COMMANDS before it are done.
    pub fn end(&mut self, ctx: &Context, cmd: vk::CommandBuffer) {
        let Some(i) = self.open.pop() else { return };
        if i == usize::MAX {
            return;
        }
        let q = self.scopes[i].1 + 1;
        // SAFETY: query `q` was reset and not yet written this frame.
        unsafe {
            ctx.device().cmd_write_timestamp2(
                cmd,
                vk::PipelineStageFlags2::ALL_COMMANDS,
                self.pool,
                q,
            )
        };
        self.scopes[i].2 = Some(q);
    }

    /// Durations in milliseconds of the closed scopes, in begin order. Call after the frame's
    /// fence was waited on (the read waits for the results: a [`BlockingWait::QueryResults`]).
    pub fn resolve(&mut self, ctx: &Context) -> Result<Vec<(String, f64)>, VkError> {
        if self.next_query == 0 {
            return Ok(Vec::new());
        }
        ctx.count_wait(BlockingWait::QueryResults);
        self.read(ctx, vk::QueryResultFlags::WAIT)?
            .ok_or(VkError::Vk {
                call: "vkGetQueryPoolResults",
                result: vk::Result::NOT_READY,
            })
    }

    /// Like [`GpuTimer::resolve`] but never blocks: `None` while any scope's queries are not
    /// available yet (the frame has not finished on the GPU, or was never submitted).
    pub fn try_resolve(&self, ctx: &Context) -> Result<Option<Vec<(String, f64)>>, VkError> {
        if self.next_query == 0 {
            return Ok(Some(Vec::new()));
        }
        self.read(ctx, vk::QueryResultFlags::empty())
    }

    /// Read every closed scope with `flags` (plus 64-bit results); `None` on `VK_NOT_READY`.
    fn read(
        &self,
        ctx: &Context,
        flags: vk::QueryResultFlags,
    ) -> Result<Option<Vec<(String, f64)>>, VkError> {
        let mut ticks = vec![0u64; self.next_query as usize];
        // Only closed scopes are read (an open scope's end query was never written, and waiting
        // on it would block forever). Ticks wrap at timestampValidBits.
        let bits = ctx.device_info().timestamp_valid_bits;
        let mask = if bits >= 64 {
            u64::MAX
        } else {
            (1u64 << bits) - 1
        };
        let period_ns = ctx.device_info().timestamp_period_ns;
        let mut out = Vec::new();
        for (name, begin, end) in &self.scopes {
            let Some(end) = end else { continue };
            let pair = &mut ticks[*begin as usize..=*end as usize];
            // SAFETY: both queries of a closed scope were reset and recorded; with WAIT the call
            // blocks until they are available, without it unavailable ones return NOT_READY.
            let got = unsafe {
                ctx.device().get_query_pool_results(
                    self.pool,
                    *begin,
                    pair,
                    vk::QueryResultFlags::TYPE_64 | flags,
                )
            };
            match got {
                Ok(()) => {}
                Err(vk::Result::NOT_READY) => return Ok(None),
                Err(result) => {
                    return Err(VkError::Vk {
                        call: "vkGetQueryPoolResults",
                        result,
                    })
                }
            }
            let dt = (pair[1] & mask).wrapping_sub(pair[0] & mask) & mask;
            out.push((name.clone(), dt as f64 * period_ns * 1e-6));
        }
        Ok(Some(out))
    }

    pub fn destroy(self, ctx: &Context) {
        ctx.untrack(ObjectKind::QueryPool, self.pool);
        // SAFETY: no pending GPU use (caller's contract).
        unsafe { ctx.device().destroy_query_pool(self.pool, None) };
    }
}

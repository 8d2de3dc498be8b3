//! Timestamp queries: one begin/end pair per named scope.

use ash::vk;

use crate::context::{Context, ObjectKind};
use crate::counters::BlockingWait;
use crate::error::{VkError, VkResultExt};

/// GPU scope timer. Per frame: `reset` (outside any render pass), then `begin`/`end` pairs
/// (nesting allowed), submit, wait for the fence, then `resolve`. Without a wait (frames in
/// flight): [`GpuTimer::copy_results`] at the end of the frame's commands, then
/// [`GpuTimer::timings_from`] on the copied ticks once the frame is known to have finished
/// (see [`crate::FrameEnd`]).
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
        let pool = ctx.create("vkCreateQueryPool", "GpuTimer queries", || {
            // SAFETY: valid create info.
            unsafe { ctx.device().create_query_pool(&info, None) }
        })?;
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

    /// Queries the pool holds (two per scope).
    pub fn query_capacity(&self) -> u32 {
        self.max_scopes * 2
    }

    /// Record, after the frame's last scope closed, a copy of this frame's query results (64-bit
    /// ticks, query `i` at byte `8 i`) into `dst`, which must hold [`GpuTimer::query_capacity`]
    /// of them and have `TRANSFER_DST` usage. The copy waits on the GPU for the queries
    /// (`VK_QUERY_RESULT_WAIT_BIT`), never on the CPU; the caller makes it visible to the host.
    pub fn copy_results(&self, ctx: &Context, cmd: vk::CommandBuffer, dst: &crate::Buffer) {
        if self.next_query == 0 {
            return;
        }
        // SAFETY: `cmd` is recording outside a render pass; queries 0..next_query were reset
        // and written (or closed) in this command buffer; `dst` is large enough (caller).
        unsafe {
            ctx.device().cmd_copy_query_pool_results(
                cmd,
                self.pool,
                0,
                self.next_query,
                dst.raw,
                0,
                8,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
            )
        };
    }

    /// Durations in ms of this frame's closed scopes, in begin order, from its ticks (as
    /// [`GpuTimer::copy_results`] wrote them: query `i` at index `i`).
    pub fn timings_from(&self, ctx: &Context, ticks: &[u64]) -> Vec<(String, f64)> {
        // Ticks wrap at timestampValidBits.
        let bits = ctx.device_info().timestamp_valid_bits;
        let mask = if bits >= 64 {
            u64::MAX
        } else {
            (1u64 << bits) - 1
        };
        let period_ns = ctx.device_info().timestamp_period_ns;
        self.scopes
            .iter()
            .filter_map(|(name, begin, end)| {
                let (b, e) = (*ticks.get(*begin as usize)?, *ticks.get((*end)? as usize)?);
                let dt = (e & mask).wrapping_sub(b & mask) & mask;
                Some((name.clone(), dt as f64 * period_ns * 1e-6))
            })
            .collect()
    }

    /// Durations in milliseconds of the closed scopes, in begin order. Call after the frame's
    /// fence was waited on (the read waits for the results: a [`BlockingWait::QueryResults`]).
    pub fn resolve(&mut self, ctx: &Context) -> Result<Vec<(String, f64)>, VkError> {
        if self.next_query == 0 {
            return Ok(Vec::new());
        }
        ctx.count_wait(BlockingWait::QueryResults);
        let mut ticks = vec![0u64; self.next_query as usize];
        // Only closed scopes are read: an open scope's end query was never written, and waiting
        // on it would block forever.
        for (_, begin, end) in &self.scopes {
            let Some(end) = end else { continue };
            let pair = &mut ticks[*begin as usize..=*end as usize];
            // SAFETY: both queries of a closed scope were written; WAIT blocks until available.
            unsafe {
                ctx.device().get_query_pool_results(
                    self.pool,
                    *begin,
                    pair,
                    vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
                )
            }
            .call("vkGetQueryPoolResults")?;
        }
        Ok(self.timings_from(ctx, &ticks))
    }

    pub fn destroy(self, ctx: &Context) {
        ctx.untrack(ObjectKind::QueryPool, self.pool);
        // SAFETY: no pending GPU use (caller's contract).
        unsafe { ctx.device().destroy_query_pool(self.pool, None) };
    }
}

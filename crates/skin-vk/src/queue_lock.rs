//! Who may use a `VkQueue` when. Vulkan requires `vkQueueSubmit2` and `vkQueueWaitIdle` on one
//! queue to be externally synchronised (never two at once, from any thread). A context takes its
//! queue's [`QueueLock`] around each of those calls and nowhere else, so it never holds it while
//! waiting on a fence.
//!
//! - By default the lock is shared by every context in the process that wraps the same `VkQueue`
//!   ([`shared_queue_lock`]), so two contexts on one engine queue never submit at once.
//! - An engine that submits to the same queue itself gives its own lock
//!   ([`crate::Context::from_external_with_queue_lock`]), so skin's submissions and the engine's
//!   are serialised by one lock.

use std::collections::HashMap;
use std::sync::{Arc, Condvar, Mutex, OnceLock, Weak};

use ash::vk::{self, Handle};

/// The lock of one `VkQueue`. `lock` blocks until the caller has the queue to itself; `unlock`
/// gives it back, once per `lock`, on the same thread.
pub trait QueueLock: Send + Sync {
    fn lock(&self);
    fn unlock(&self);
}

/// A lock that can be held across calls without a guard borrowed from it (an engine's lock
/// callbacks are this shape too).
#[derive(Default)]
struct SimpleLock {
    held: Mutex<bool>,
    released: Condvar,
}

impl QueueLock for SimpleLock {
    fn lock(&self) {
        let mut held = self.held.lock().unwrap_or_else(|e| e.into_inner());
        while *held {
            held = self.released.wait(held).unwrap_or_else(|e| e.into_inner());
        }
        *held = true;
    }

    fn unlock(&self) {
        *self.held.lock().unwrap_or_else(|e| e.into_inner()) = false;
        self.released.notify_one();
    }
}

/// The process-wide lock of `queue`: every context wrapping the same `VkQueue` gets the same
/// lock (kept while any of them lives).
pub fn shared_queue_lock(queue: vk::Queue) -> Arc<dyn QueueLock> {
    static LOCKS: OnceLock<Mutex<HashMap<u64, Weak<SimpleLock>>>> = OnceLock::new();
    let mut locks = LOCKS
        .get_or_init(Default::default)
        .lock()
        .unwrap_or_else(|e| e.into_inner());
    locks.retain(|_, weak| weak.strong_count() > 0);
    let key = queue.as_raw();
    if let Some(lock) = locks.get(&key).and_then(Weak::upgrade) {
        return lock;
    }
    let lock = Arc::new(SimpleLock::default());
    locks.insert(key, Arc::downgrade(&lock));
    lock
}

/// Holds a queue's lock until dropped.
pub(crate) struct QueueGuard<'a>(&'a dyn QueueLock);

impl<'a> QueueGuard<'a> {
    pub(crate) fn new(lock: &'a dyn QueueLock) -> Self {
        lock.lock();
        QueueGuard(lock)
    }
}

impl Drop for QueueGuard<'_> {
    fn drop(&mut self) {
        self.0.unlock();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contexts_on_one_queue_share_its_lock_and_other_queues_do_not() {
        let a = shared_queue_lock(vk::Queue::from_raw(0x1000));
        let b = shared_queue_lock(vk::Queue::from_raw(0x1000));
        let c = shared_queue_lock(vk::Queue::from_raw(0x2000));
        assert!(Arc::ptr_eq(&a, &b));
        assert!(!Arc::ptr_eq(&a, &c));
    }

    #[test]
    fn the_lock_excludes_a_second_holder_until_released() {
        let lock = shared_queue_lock(vk::Queue::from_raw(0x3000));
        let inside = Arc::new(std::sync::atomic::AtomicUsize::new(0));
        let threads: Vec<_> = (0..4)
            .map(|_| {
                let (lock, inside) = (lock.clone(), inside.clone());
                std::thread::spawn(move || {
                    for _ in 0..200 {
                        let _g = QueueGuard::new(&*lock);
                        let n = inside.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                        assert_eq!(n, 0, "two holders at once");
                        inside.fetch_sub(1, std::sync::atomic::Ordering::SeqCst);
                    }
                })
            })
            .collect();
        for t in threads {
            t.join().unwrap();
        }
    }
}

//! Artificial one-way link delay (the paper's `T_d`, section 5.1: 75 ms
//! each way in the delayed experiments).
//!
//! Items are stamped with their due time when they go in, so the delay is
//! exact whatever the packet rate: an item pushed at `t` is released by the
//! first [`DelayLine::pop_ready`] call with `now >= t + delay`.

use std::collections::VecDeque;

/// A FIFO that releases each item a fixed time after it went in.
#[derive(Debug, Clone)]
pub struct DelayLine<T> {
    delay_us: u64,
    queue: VecDeque<(u64, T)>,
}

impl<T> DelayLine<T> {
    /// A line that holds every item for `delay_us` microseconds.
    pub fn new(delay_us: u64) -> Self {
        Self {
            delay_us,
            queue: VecDeque::new(),
        }
    }

    /// The one-way delay, us.
    pub fn delay_us(&self) -> u64 {
        self.delay_us
    }

    /// Change the delay for items pushed from now on. Items already inside
    /// keep their due time, and order is always kept: after a decrease a
    /// new item waits behind older ones.
    pub fn set_delay_us(&mut self, delay_us: u64) {
        self.delay_us = delay_us;
    }

    /// Put `item` in at time `now_us`; it is due at `now_us + delay`.
    pub fn push(&mut self, now_us: u64, item: T) {
        self.queue
            .push_back((now_us.saturating_add(self.delay_us), item));
    }

    /// The oldest item whose due time has come, if any. Call repeatedly to
    /// drain everything that is due.
    pub fn pop_ready(&mut self, now_us: u64) -> Option<T> {
        self.pop_ready_due(now_us).map(|(_, item)| item)
    }

    /// As [`DelayLine::pop_ready`], with the time the item fell due, us.
    pub fn pop_ready_due(&mut self, now_us: u64) -> Option<(u64, T)> {
        match self.queue.front() {
            Some(&(due, _)) if due <= now_us => self.queue.pop_front(),
            _ => None,
        }
    }

    /// Due time of the oldest item still inside.
    pub fn next_due_us(&self) -> Option<u64> {
        self.queue.front().map(|&(due, _)| due)
    }

    /// Number of items in flight.
    pub fn len(&self) -> usize {
        self.queue.len()
    }

    pub fn is_empty(&self) -> bool {
        self.queue.is_empty()
    }

    /// Drop everything in flight (for example when a session restarts).
    pub fn clear(&mut self) {
        self.queue.clear();
    }
}

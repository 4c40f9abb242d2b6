//! A fixed-capacity queue of time-stamped messages waiting for their arrival time (a sensor's
//! latency): allocated once, in order, oldest dropped when full.

use alight_msgs::Time;

/// Messages in arrival order, each with the time it becomes available.
#[derive(Debug, Clone)]
pub struct DelayQueue<T: Copy> {
    items: Vec<(Time, T)>,
    head: usize,
    len: usize,
    /// Messages dropped because the queue was full.
    pub overflows: u64,
}

impl<T: Copy> DelayQueue<T> {
    /// A queue of `capacity` (≥ 1) messages, filled with `empty`.
    pub fn new(capacity: usize, empty: T) -> Self {
        DelayQueue {
            items: vec![(Time::ZERO, empty); capacity.max(1)],
            head: 0,
            len: 0,
            overflows: 0,
        }
    }

    /// Queue `item`, available at `at` (not before the last one queued).
    pub fn push(&mut self, at: Time, item: T) {
        let cap = self.items.len();
        if self.len == cap {
            self.head = (self.head + 1) % cap;
            self.len -= 1;
            self.overflows += 1;
        }
        let i = (self.head + self.len) % cap;
        self.items[i] = (at, item);
        self.len += 1;
    }

    /// The oldest message available by `now`.
    pub fn pop(&mut self, now: Time) -> Option<T> {
        if self.len == 0 {
            return None;
        }
        let (at, item) = self.items[self.head];
        if at > now {
            return None;
        }
        self.head = (self.head + 1) % self.items.len();
        self.len -= 1;
        Some(item)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_wait_for_their_time_and_keep_their_order() {
        let mut q = DelayQueue::new(3, 0u32);
        q.push(Time::from_millis(20), 1);
        q.push(Time::from_millis(30), 2);
        assert_eq!(q.pop(Time::from_millis(10)), None);
        assert_eq!(q.pop(Time::from_millis(30)), Some(1));
        assert_eq!(q.pop(Time::from_millis(30)), Some(2));
        assert_eq!(q.pop(Time::from_millis(99)), None);
        for k in 0..5 {
            q.push(Time::from_millis(40 + k), k as u32);
        }
        assert_eq!(q.overflows, 2);
        assert_eq!(q.pop(Time::from_millis(99)), Some(2));
    }
}

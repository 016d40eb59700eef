//! How many commands and explain requests the daemon takes on at once.
//!
//! Each one holds a planning thread or waits for one; past the limit a new one is refused at
//! once (`unavailable`) rather than queued, so that a flood of commands neither grows the
//! daemon's memory without bound nor makes every later command wait behind it, and the
//! sender learns it should try again. World gets, perception, feedback and cancels are not
//! counted: they need no planning thread.

use std::sync::atomic::{AtomicUsize, Ordering};

/// The count of requests being answered, and its limit.
#[derive(Debug)]
pub struct Admission {
    pending: AtomicUsize,
    limit: usize,
}

/// One admitted request: its slot is given back when this is dropped.
#[derive(Debug)]
pub struct Admitted<'a>(&'a AtomicUsize);

impl Admission {
    /// Takes at most `limit` requests at once.
    pub fn new(limit: usize) -> Self {
        Self { pending: AtomicUsize::new(0), limit }
    }

    /// The limit.
    pub fn limit(&self) -> usize {
        self.limit
    }

    /// A slot for one more request, or `None` when `limit` requests hold one.
    pub fn admit(&self) -> Option<Admitted<'_>> {
        let mut now = self.pending.load(Ordering::Relaxed);
        loop {
            if now >= self.limit {
                return None;
            }
            match self.pending.compare_exchange_weak(now, now + 1, Ordering::AcqRel, Ordering::Relaxed) {
                Ok(_) => return Some(Admitted(&self.pending)),
                Err(actual) => now = actual,
            }
        }
    }
}

impl Drop for Admitted<'_> {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::AcqRel);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn admits_up_to_the_limit_and_again_once_a_slot_is_given_back() {
        let admission = Admission::new(2);
        let first = admission.admit().unwrap();
        let second = admission.admit().unwrap();
        assert!(admission.admit().is_none());
        drop(first);
        let third = admission.admit().expect("a slot was given back");
        assert!(admission.admit().is_none());
        drop((second, third));
        assert!(admission.admit().is_some());
    }

    #[test]
    fn threads_never_take_more_than_the_limit() {
        let admission = Admission::new(3);
        let most = AtomicUsize::new(0);
        let held = AtomicUsize::new(0);
        std::thread::scope(|s| {
            for _ in 0..8 {
                s.spawn(|| {
                    for _ in 0..2000 {
                        if let Some(slot) = admission.admit() {
                            let now = held.fetch_add(1, Ordering::SeqCst) + 1;
                            most.fetch_max(now, Ordering::SeqCst);
                            held.fetch_sub(1, Ordering::SeqCst);
                            drop(slot);
                        }
                    }
                });
            }
        });
        assert!(most.load(Ordering::SeqCst) <= 3);
        assert_eq!(admission.pending.load(Ordering::SeqCst), 0);
    }
}

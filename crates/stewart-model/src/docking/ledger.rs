//! Which units of a job cut into pieces have been handed out and which have come back.

use std::ops::Range;

use crate::error::ModelError;

/// Which units of a job have been handed out and which have come back.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Ledger {
    next: usize,
    requeued: Vec<Range<usize>>,
    back: Vec<bool>,
    done: usize,
}

impl Ledger {
    /// A job of `total` units, none handed out.
    pub fn new(total: usize) -> Self {
        Self {
            next: 0,
            requeued: Vec::new(),
            back: vec![false; total],
            done: 0,
        }
    }

    /// Units back and in all.
    pub fn progress(&self) -> (usize, usize) {
        (self.done, self.back.len())
    }

    /// Every unit is back.
    pub fn complete(&self) -> bool {
        self.done == self.back.len()
    }

    /// Hands out up to `max` units (at least one): a piece given back first, else the next ones.
    pub fn take(&mut self, max: usize) -> Option<Range<usize>> {
        let max = max.max(1);
        if let Some(r) = self.requeued.pop() {
            if r.len() > max {
                self.requeued.push(r.start + max..r.end);
                return Some(r.start..r.start + max);
            }
            return Some(r);
        }
        if self.next >= self.back.len() {
            return None;
        }
        let end = (self.next + max).min(self.back.len());
        let r = self.next..end;
        self.next = end;
        Some(r)
    }

    /// Gives a piece back (its worker failed) so that it is handed out again.
    pub fn requeue(&mut self, range: Range<usize>) {
        let end = range.end.min(self.back.len());
        if range.start < end {
            self.requeued.push(range.start..end);
        }
    }

    /// Records `range` as back; the units that were not back before (a piece computed twice,
    /// after a worker was given up on, counts once). Refuses a range outside the job.
    pub fn mark(&mut self, range: Range<usize>) -> Result<Vec<usize>, ModelError> {
        if range.start > range.end || range.end > self.back.len() {
            return Err(ModelError::parse(
                "piece",
                format!(
                    "units {}..{} are not in this job of {} units",
                    range.start,
                    range.end,
                    self.back.len()
                ),
            ));
        }
        let fresh: Vec<usize> = range.filter(|&k| !self.back[k]).collect();
        for &k in &fresh {
            self.back[k] = true;
        }
        self.done += fresh.len();
        Ok(fresh)
    }
}

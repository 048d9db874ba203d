//! Which units of a job cut into pieces have been handed out and which have come back, and what
//! every such job does with it ([`Pieces`]: advance here, hand out, take back).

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

    /// Units not handed out yet (or given back to be handed out again).
    pub fn untaken(&self) -> usize {
        let fresh = self.back.len() - self.next.min(self.back.len());
        fresh
            + self
                .requeued
                .iter()
                .map(ExactSizeIterator::len)
                .sum::<usize>()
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
        let len = self.back.len();
        while self.next < len && self.back[self.next] {
            self.next += 1;
        }
        if self.next >= len {
            return None;
        }
        let start = self.next;
        let mut end = start;
        while end < len && end - start < max && !self.back[end] {
            end += 1;
        }
        self.next = end;
        Some(start..end)
    }

    /// Takes back every unit handed out and not back (their workers were replaced): they are
    /// handed out again.
    pub fn reclaim(&mut self) {
        self.requeued.clear();
        self.next = 0;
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

/// A job kept by a [`Ledger`] (a map's cells, a dispersion's runs): it computes units and puts
/// them in; advancing here, handing out and taking back follow from that.
pub trait Pieces {
    /// One unit's result.
    type Unit;
    /// Its ledger.
    fn ledger(&self) -> &Ledger;
    /// Its ledger, to hand out and mark.
    fn ledger_mut(&mut self) -> &mut Ledger;
    /// Computes the units in `range` without putting them in.
    fn compute(&mut self, range: Range<usize>) -> Result<Vec<Self::Unit>, ModelError>;
    /// Puts computed units in from index `start` (units already in are left as they are).
    fn accept(&mut self, start: usize, units: &[Self::Unit]) -> Result<(), ModelError>;

    /// Units done and in all.
    fn progress(&self) -> (usize, usize) {
        self.ledger().progress()
    }

    /// Computes up to `units` more units here; `Ok(true)` when all are in.
    fn advance(&mut self, units: usize) -> Result<bool, ModelError> {
        let mut left = units;
        while left > 0
            && let Some(r) = self.ledger_mut().take(left)
        {
            left -= r.len();
            let start = r.start;
            let done = self.compute(r)?;
            self.accept(start, &done)?;
        }
        Ok(self.ledger().complete())
    }

    /// Hands out up to `units` units to compute elsewhere (`compute` on a copy of the job, then
    /// `accept` here); None when every unit is out or back.
    fn take(&mut self, units: usize) -> Option<Range<usize>> {
        self.ledger_mut().take(units)
    }

    /// Gives units handed out back to be handed out again (their worker failed).
    fn requeue(&mut self, range: Range<usize>) {
        self.ledger_mut().requeue(range);
    }

    /// Units not handed out yet.
    fn untaken(&self) -> usize {
        self.ledger().untaken()
    }

    /// Takes back everything handed out and not back, to hand it out again.
    fn reclaim(&mut self) {
        self.ledger_mut().reclaim();
    }
}

//! A running map or dispersion handed out in pieces to workers (the browser's Web Workers):
//! what each worker has out, the replies put in as they come, a failed worker's pieces handed
//! out again; when no worker is ready the page computes the pieces itself (the same ledger).

use std::ops::Range;
use std::sync::atomic::{AtomicU64, Ordering};

use stewart_model::docking::{PieceReply, PieceRequest, PieceResult, WorkSpec};

/// Pieces a worker holds at once: one it computes and the rest waiting, so that it does not
/// idle while the page is busy drawing a frame and cannot hand out the next.
pub const PIECES_IN_FLIGHT: usize = 4;
/// A piece is this share of the units not yet handed out, per worker (guided self-scheduling:
/// large pieces first, small ones at the end, so the workers finish together).
const GUIDED_SHARE: usize = 6;
/// Most units in one piece (about 50 ms of dispersion runs in a browser).
const MAX_PIECE_UNITS: usize = 100;

/// A new job id (replies name the job they belong to; those of a dropped job are ignored).
pub fn next_job_id() -> u64 {
    static NEXT: AtomicU64 = AtomicU64::new(1);
    NEXT.fetch_add(1, Ordering::Relaxed)
}

/// Where pieces go: the browser's workers, or a test's stand-in.
pub trait Workers {
    /// The workers there are, ready or not.
    fn count(&self) -> usize;
    /// Whether worker `w` takes requests (started, and not failed).
    fn ready(&self, w: usize) -> bool;
    /// Sends a request's JSON to worker `w`.
    fn send(&mut self, w: usize, request: String);
    /// Wall time each worker has spent computing pieces so far [ms] (empty where unknown).
    fn busy_ms(&self) -> Vec<f64> {
        Vec::new()
    }
    /// What came back since the last call, per worker: a reply's JSON, or why the worker failed
    /// (it then takes no more requests).
    fn receive(&mut self) -> Vec<(usize, Result<String, String>)>;
}

/// A session that can be computed in pieces.
pub trait Pieced {
    /// Its job id.
    fn job_id(&self) -> u64;
    /// What it computes, as data a worker rebuilds it from.
    fn spec(&self) -> WorkSpec;
    /// Still running.
    fn running(&self) -> bool;
    /// Units not handed out yet.
    fn untaken(&self) -> usize;
    /// Hands out up to `units` units.
    fn take(&mut self, units: usize) -> Option<Range<usize>>;
    /// Gives a piece back to be handed out again.
    fn requeue(&mut self, range: Range<usize>);
    /// Puts a piece's results into the job: `Ok(true)` once every unit is in, or why they do
    /// not fit (another kind of job, units outside it).
    fn put(&mut self, start: usize, result: &PieceResult) -> Result<bool, String>;
    /// Marks the session done, with `error` if it stopped on one (a session already done keeps
    /// what it had), and does what completion does (the report, the wall time).
    fn settle(&mut self, error: Option<String>);
    /// Puts a piece's results in; the session is done once every unit is in.
    fn accept(&mut self, start: usize, result: &PieceResult) {
        match self.put(start, result) {
            Ok(true) => self.settle(None),
            Ok(false) => {}
            Err(e) => self.settle(Some(e)),
        }
    }
    /// Stops the session with an error.
    fn fail(&mut self, error: String) {
        self.settle(Some(error));
    }
}

#[derive(Debug, Clone)]
struct Out {
    worker: usize,
    job: u64,
    range: Range<usize>,
}

/// The workers and the pieces they have out.
pub struct Pool {
    workers: Box<dyn Workers>,
    out: Vec<Out>,
    /// Why workers failed (the app shows the first).
    pub failures: Vec<String>,
    /// A job just started: the frame that shows it is being drawn, so one worker is left
    /// without pieces (the page draws on its core) until the first reply comes.
    spare_one: bool,
}

impl std::fmt::Debug for Pool {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Pool")
            .field("workers", &self.workers.count())
            .field("out", &self.out)
            .finish_non_exhaustive()
    }
}

impl Pool {
    /// A pool over `workers`.
    pub fn new(workers: Box<dyn Workers>) -> Self {
        Self {
            workers,
            out: Vec::new(),
            failures: Vec::new(),
            spare_one: false,
        }
    }

    /// The workers there are.
    pub fn count(&self) -> usize {
        self.workers.count()
    }

    /// The workers ready to take pieces.
    pub fn ready(&self) -> usize {
        (0..self.workers.count())
            .filter(|&w| self.workers.ready(w))
            .count()
    }

    /// Wall time each worker has spent computing pieces so far [ms].
    pub fn busy_ms(&self) -> Vec<f64> {
        self.workers.busy_ms()
    }

    /// Pieces out with workers.
    pub fn pieces_out(&self) -> usize {
        self.out.len()
    }

    /// Leaves one worker (of two or more) without pieces until the next reply: a job starts
    /// and the page is about to draw the frame that shows it. Under a software renderer that
    /// frame takes a core for hundreds of milliseconds; the worker that would have shared it
    /// starts with the first reply, which the page takes once the frame is drawn.
    pub fn spare_one_for_the_frame(&mut self) {
        self.spare_one = true;
    }

    /// Puts the replies in, hands a failed worker's pieces out again, and gives every ready
    /// worker pieces of the first running job (all but the last while one is spared for a
    /// frame); false when no worker is ready (the page should compute itself: pieces out with
    /// workers still starting stay out).
    pub fn pump(&mut self, jobs: &mut [&mut dyn Pieced]) -> bool {
        let replies = self.workers.receive();
        if !replies.is_empty() {
            self.spare_one = false;
        }
        for (w, answer) in replies {
            let reply = answer.and_then(|text| {
                serde_json::from_str::<PieceReply>(&text)
                    .map_err(|e| format!("a worker's reply could not be read: {e}"))
            });
            match reply {
                Ok(reply) => {
                    self.out.retain(|o| {
                        !(o.worker == w
                            && o.job == reply.job
                            && o.range == (reply.start..reply.end))
                    });
                    if let Some(job) = jobs.iter_mut().find(|j| j.job_id() == reply.job) {
                        match &reply.result {
                            Ok(result) => job.accept(reply.start, result),
                            Err(e) => job.fail(e.clone()),
                        }
                    }
                }
                Err(e) => {
                    // The worker is gone (or speaks nonsense): its pieces go to the others.
                    self.failures.push(e);
                    let (lost, kept): (Vec<Out>, Vec<Out>) =
                        self.out.drain(..).partition(|o| o.worker == w);
                    self.out = kept;
                    for o in lost {
                        if let Some(job) = jobs.iter_mut().find(|j| j.job_id() == o.job) {
                            job.requeue(o.range);
                        }
                    }
                }
            }
        }
        let ready: Vec<usize> = (0..self.workers.count())
            .filter(|&w| self.workers.ready(w))
            .collect();
        if ready.is_empty() {
            return false;
        }
        let fed = if self.spare_one && ready.len() > 1 {
            &ready[..ready.len() - 1]
        } else {
            &ready[..]
        };
        for &w in fed {
            while self.out.iter().filter(|o| o.worker == w).count() < PIECES_IN_FLIGHT {
                let mut sent = false;
                for job in jobs.iter_mut().filter(|j| j.running()) {
                    let size =
                        (job.untaken() / (ready.len() * GUIDED_SHARE)).clamp(1, MAX_PIECE_UNITS);
                    let Some(range) = job.take(size) else {
                        continue;
                    };
                    let request = PieceRequest {
                        job: job.job_id(),
                        spec: job.spec(),
                        start: range.start,
                        end: range.end,
                    };
                    match serde_json::to_string(&request) {
                        Ok(text) => {
                            self.out.push(Out {
                                worker: w,
                                job: request.job,
                                range,
                            });
                            self.workers.send(w, text);
                            sent = true;
                        }
                        Err(e) => job.fail(format!("a piece could not be written: {e}")),
                    }
                    break;
                }
                if !sent {
                    break;
                }
            }
        }
        true
    }
}

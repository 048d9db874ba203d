//! The map and the dispersion handed to workers in pieces, as the browser's Web Workers get
//! them: stand-in workers that answer through the engine's JSON piece worker a frame late and
//! in reverse order, one starting late and one failing part-way. The page computes nothing and
//! the results are the all-at-once runs', exactly.

use std::cell::RefCell;
use std::rc::Rc;

use egui_kittest::Harness;
use stewart_app::StewartApp;
use stewart_app::command::AppCommand;
use stewart_app::sessions::pieces::{PIECES_IN_FLIGHT, Pool, Workers};
use stewart_app::state::{DispersionChoices, View};
use stewart_model::Parameters;
use stewart_model::docking::dispersion::{DispersionSettings, Sampling, presets, run_dispersion};
use stewart_model::docking::{DockingSettings, PieceWorker, docking_map};

use crate::common;

/// What the stand-ins did, for the test to read.
#[derive(Default)]
struct Log {
    sent: Vec<usize>,
}

/// Two stand-in workers: worker 0 ready from the start, worker 1 after `late` frames; worker 0
/// fails on its `fail_after`-th request (its pieces must be handed out again).
struct StandIns {
    late: usize,
    engines: Vec<PieceWorker>,
    waiting: Vec<(usize, String)>,
    frames: usize,
    failed: Vec<bool>,
    fail_after: usize,
    log: Rc<RefCell<Log>>,
}

impl Workers for StandIns {
    fn count(&self) -> usize {
        2
    }

    fn ready(&self, w: usize) -> bool {
        !self.failed[w] && (w == 0 || self.frames >= self.late)
    }

    fn send(&mut self, w: usize, request: String) {
        assert!(
            self.ready(w),
            "a request went to worker {w}, which is not ready"
        );
        self.log.borrow_mut().sent.push(w);
        self.waiting.push((w, request));
    }

    fn receive(&mut self) -> Vec<(usize, Result<String, String>)> {
        self.frames += 1;
        let mut out = Vec::new();
        for (w, request) in std::mem::take(&mut self.waiting).into_iter().rev() {
            let zeros = self.log.borrow().sent.iter().filter(|&&s| s == 0).count();
            if w == 0 && !self.failed[0] && zeros >= self.fail_after {
                self.failed[0] = true;
                out.push((0, Err("worker 1 of 2: it stopped".to_owned())));
            }
            if self.failed[w] {
                continue;
            }
            out.push((w, Ok(self.engines[w].answer(&request))));
        }
        out
    }
}

fn with_stand_ins(
    h: &mut Harness<'static, StewartApp>,
    late: usize,
    fail_after: usize,
) -> Rc<RefCell<Log>> {
    let log = Rc::new(RefCell::new(Log::default()));
    h.state_mut().pool = Some(Pool::new(Box::new(StandIns {
        late,
        engines: vec![PieceWorker::default(), PieceWorker::default()],
        waiting: Vec::new(),
        frames: 0,
        failed: vec![false; 2],
        fail_after,
        log: log.clone(),
    })));
    log
}

#[test]
fn a_map_on_two_workers_is_the_map_at_once_and_the_page_computes_none() {
    let mut h = common::view_harness(View::Docking, 1400.0, 2400.0);
    let log = with_stand_ins(&mut h, 2, 5);
    common::compute_map(&mut h, 9, 7);
    let state = h.state().sessions.docking_map.as_ref().unwrap();
    assert!(state.done && state.error.is_none(), "{:?}", state.error);
    assert_eq!(state.compute_ms, 0.0, "the page computed cells itself");
    let axes = h.state().persisted().docking_map;
    let at_once = docking_map(
        &Parameters::paper(),
        &DockingSettings::default(),
        &axes.x,
        &axes.y,
    )
    .unwrap();
    assert_eq!(state.map(), &at_once);
    let sent = &log.borrow().sent;
    assert!(sent.contains(&0) && sent.contains(&1), "{sent:?}");
    let pool = h.state().pool.as_ref().unwrap();
    assert_eq!(pool.failures.len(), 1, "{:?}", pool.failures);
    assert_eq!(pool.pieces_out(), 0);
}

/// The frame that shows a job starting gets a core: the pump that starts it feeds one worker
/// of two (and so does that frame's own pump), the other joins with the first reply.
#[test]
fn a_job_starts_on_all_workers_but_one_and_the_first_reply_brings_in_the_other() {
    let mut h = common::view_harness(View::Docking, 1400.0, 2400.0);
    let log = with_stand_ins(&mut h, 0, usize::MAX);
    let mut m = h.state().persisted().docking_map;
    m.x.points = 9;
    m.y.points = 7;
    h.state_mut().run_commands([
        AppCommand::SetDockingMap(m),
        AppCommand::RunDockingMap(true),
    ]);
    let sent_at_start = log.borrow().sent.clone();
    assert!(
        !sent_at_start.is_empty() && sent_at_start.iter().all(|&w| w == 0),
        "the start fed {sent_at_start:?}, not worker 0 alone"
    );
    assert_eq!(sent_at_start.len(), PIECES_IN_FLIGHT);
    // The first frame takes the replies (the stand-ins answer a frame late): worker 1 joins.
    h.run_steps(1);
    assert!(log.borrow().sent.contains(&1), "{:?}", log.borrow().sent);
    common::finish_map(&mut h);
    let state = h.state().sessions.docking_map.as_ref().unwrap();
    assert!(state.done && state.error.is_none(), "{:?}", state.error);
    assert_eq!(state.compute_ms, 0.0, "the page computed cells itself");
    let at_once = docking_map(
        &Parameters::paper(),
        &DockingSettings::default(),
        &m.x,
        &m.y,
    )
    .unwrap();
    assert_eq!(state.map(), &at_once);
}

#[test]
fn a_dispersion_on_two_workers_is_the_report_at_once() {
    let mut h = common::view_harness(View::Docking, 1400.0, 3400.0);
    let log = with_stand_ins(&mut h, 2, 3);
    let choices = DispersionChoices {
        samples: 60,
        ..DispersionChoices::default()
    };
    h.state_mut().run_commands([
        AppCommand::SetDispersion(choices),
        AppCommand::RunDispersion(true),
    ]);
    for _ in 0..200 {
        h.run_steps(1);
        if h.state()
            .sessions
            .dispersion
            .as_ref()
            .is_some_and(|d| d.done)
        {
            break;
        }
    }
    let state = h.state().sessions.dispersion.as_ref().unwrap();
    assert!(state.done && state.error.is_none(), "{:?}", state.error);
    assert_eq!(state.compute_ms, 0.0);
    let s = DockingSettings::default();
    let at_once = run_dispersion(
        &Parameters::paper(),
        &s,
        &DispersionSettings {
            inputs: presets(&s),
            samples: 60,
            sampling: Sampling::Sobol,
            seed: 1,
            ..DispersionSettings::default()
        },
        &|_, _| {},
    )
    .unwrap();
    assert_eq!(state.report.as_ref(), Some(&at_once));
    assert!(log.borrow().sent.contains(&1));
}

#[test]
fn with_no_worker_ready_the_page_computes_the_map_itself() {
    let mut h = common::view_harness(View::Docking, 1400.0, 2400.0);
    // Worker 0 fails on its first pieces and worker 1 never gets ready.
    let log = with_stand_ins(&mut h, usize::MAX, 1);
    common::compute_map(&mut h, 3, 2);
    let state = h.state().sessions.docking_map.as_ref().unwrap();
    assert!(state.done && state.error.is_none(), "{:?}", state.error);
    let axes = h.state().persisted().docking_map;
    let at_once = docking_map(
        &Parameters::paper(),
        &DockingSettings::default(),
        &axes.x,
        &axes.y,
    )
    .unwrap();
    assert_eq!(state.map(), &at_once);
    assert!(state.compute_ms > 0.0, "the page did not compute");
    assert_eq!(
        log.borrow().sent,
        vec![0; PIECES_IN_FLIGHT],
        "only worker 0's first pieces went out"
    );
}

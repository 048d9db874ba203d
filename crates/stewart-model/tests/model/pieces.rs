//! A map and a dispersion cut into pieces, sent as JSON to separate workers, answered out of
//! order, one piece lost and handed out again, one answered twice: the same map and report as
//! the all-at-once runs, exactly (every unit depends only on its index).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use stewart_model::Parameters;
use stewart_model::docking::Pieces as _;
use stewart_model::docking::dispersion::{
    DispersionSettings, Distribution, EnvelopeSpec, Sensitivity, VariedInput, run_dispersion,
};
use stewart_model::docking::{
    DockingSettings, Facility, MapAxis, PieceReply, PieceRequest, PieceWorker, PiecedJob, WorkSpec,
    docking_map,
};

/// Cuts `spec`'s job into pieces of `size` units, answers them with two workers (every third
/// piece lost once, the first answered twice) in reverse order, and returns the assembled job.
fn through_workers(spec: &WorkSpec, size: usize) -> PiecedJob {
    let mut job = spec.job().unwrap();
    let mut workers = [PieceWorker::default(), PieceWorker::default()];
    let take = |job: &mut PiecedJob| match job {
        PiecedJob::Map(j) => j.take(size),
        PiecedJob::Dispersion(j) => j.take(size),
    };
    let mut requests = Vec::new();
    let mut lost = 0;
    while let Some(r) = take(&mut job) {
        requests.push(r);
    }
    let mut replies = Vec::new();
    for (i, r) in requests.iter().enumerate() {
        if i % 3 == 1 {
            // This one's worker "fails": the piece goes back and is handed out again.
            lost += 1;
            match &mut job {
                PiecedJob::Map(j) => j.requeue(r.clone()),
                PiecedJob::Dispersion(j) => j.requeue(r.clone()),
            }
            continue;
        }
        let request = PieceRequest {
            job: 7,
            spec: spec.clone(),
            start: r.start,
            end: r.end,
        };
        let text = serde_json::to_string(&request).unwrap();
        replies.push(workers[i % 2].answer(&text));
    }
    assert!(lost > 0);
    while let Some(r) = take(&mut job) {
        let request = PieceRequest {
            job: 7,
            spec: spec.clone(),
            start: r.start,
            end: r.end,
        };
        replies.push(workers[0].answer(&serde_json::to_string(&request).unwrap()));
    }
    replies.push(replies[0].clone());
    for text in replies.iter().rev() {
        let reply: PieceReply = serde_json::from_str(text).unwrap();
        assert_eq!(reply.job, 7);
        let result = reply.result.unwrap();
        job.accept(reply.start, &result).unwrap();
    }
    job
}

#[test]
fn a_map_in_pieces_is_the_map_at_once() {
    let p = Parameters::paper();
    let s = DockingSettings {
        facility: Facility::Platform,
        ..DockingSettings::default()
    };
    let x = MapAxis::parse("delay_s=0:0.02:7").unwrap();
    let y = MapAxis::parse("contact_stiffness_n_per_m=1e4:1e6:5:log").unwrap();
    let at_once = docking_map(&p, &s, &x, &y).unwrap();
    let spec = WorkSpec::Map {
        parameters: p,
        settings: s,
        x,
        y,
    };
    let PiecedJob::Map(job) = through_workers(&spec, 4) else {
        panic!("not a map");
    };
    assert_eq!(job.progress(), (35, 35));
    assert_eq!(job.map(), &at_once);
}

#[test]
fn a_dispersion_in_pieces_is_the_report_at_once() {
    let p = Parameters::paper();
    let s = DockingSettings {
        facility: Facility::Delay,
        capture_stroke_m: 0.0035,
        ..DockingSettings::default()
    };
    let vary = |name: &str, distribution| VariedInput {
        name: name.to_owned(),
        distribution,
    };
    let disp = DispersionSettings {
        inputs: vec![
            vary(
                "closing_velocity_m_s",
                Distribution::Uniform { lo: 0.05, hi: 0.10 },
            ),
            vary(
                "contact_stiffness_n_per_m",
                Distribution::Normal { mean: 2e5, sd: 3e4 },
            ),
        ],
        samples: 24,
        sensitivity: Sensitivity::Sobol,
        envelope: Some(EnvelopeSpec {
            x: "closing_velocity_m_s".to_owned(),
            y: "contact_stiffness_n_per_m".to_owned(),
            points: 3,
        }),
        ..DispersionSettings::default()
    };
    let at_once = run_dispersion(&p, &s, &disp, &|_, _| {}).unwrap();
    let spec = WorkSpec::Dispersion {
        parameters: p,
        settings: s,
        dispersion: Box::new(disp),
    };
    let PiecedJob::Dispersion(job) = through_workers(&spec, 5) else {
        panic!("not a dispersion");
    };
    assert_eq!(job.progress(), (24 * 4 + 3, 24 * 4 + 3));
    assert_eq!(job.report().unwrap(), at_once);
}

#[test]
fn bad_pieces_are_refused_in_words() {
    let p = Parameters::paper();
    let spec = WorkSpec::Map {
        parameters: p,
        settings: DockingSettings::default(),
        x: MapAxis::parse("delay_s=0:0.02:3").unwrap(),
        y: MapAxis::parse("closing_velocity_m_s=0.05:0.1:2").unwrap(),
    };
    let mut worker = PieceWorker::default();
    // Not JSON.
    let reply: PieceReply = serde_json::from_str(&worker.answer("{oops")).unwrap();
    assert_eq!(reply.job, u64::MAX);
    assert!(reply.result.unwrap_err().contains("could not be read"));
    // Cells outside the map.
    let request = PieceRequest {
        job: 1,
        spec: spec.clone(),
        start: 4,
        end: 9,
    };
    let reply: PieceReply =
        serde_json::from_str(&worker.answer(&serde_json::to_string(&request).unwrap())).unwrap();
    let e = reply.result.unwrap_err();
    assert!(e.contains("4..9") && e.contains('6'), "{e}");
    // A reply of the wrong length or kind does not go in.
    let mut job = spec.job().unwrap();
    let PiecedJob::Map(j) = &mut job else {
        panic!("not a map")
    };
    let cells = j.compute(0..2).unwrap();
    assert!(j.accept(5, &cells).is_err());
    assert_eq!(j.progress(), (0, 6));
}

//! A job spread over frames: a few units a frame, for a wall-time budget.

/// Runs `step` (one unit of a job; `Ok(true)` once it is complete) for about `budget_ms` of wall
/// time, at least once, unless `done` already; sets `done` (and `error` if a step failed) and
/// adds the time spent to `compute_ms`. What the map and the dispersion share.
pub(super) fn advance_for(
    budget_ms: f64,
    done: &mut bool,
    error: &mut Option<String>,
    compute_ms: &mut f64,
    mut step: impl FnMut() -> Result<bool, String>,
) {
    if *done {
        return;
    }
    let start = web_time::Instant::now();
    loop {
        match step() {
            Ok(true) => {
                *done = true;
                break;
            }
            Ok(false) => {}
            Err(e) => {
                *error = Some(e);
                *done = true;
                break;
            }
        }
        if start.elapsed().as_secs_f64() * 1e3 >= budget_ms {
            break;
        }
    }
    *compute_ms += start.elapsed().as_secs_f64() * 1e3;
}

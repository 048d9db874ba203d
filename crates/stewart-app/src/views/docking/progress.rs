//! The progress bar of a job the docking view spreads over frames (the map, the dispersion).

/// `done` of `total` `what` (cells, runs) as a bar, with the wall time spent unless hidden.
pub(super) fn progress_bar(
    ui: &mut egui::Ui,
    (done, total): (usize, usize),
    what: &str,
    compute_ms: f64,
    hide_timing: bool,
) {
    #[allow(clippy::cast_precision_loss)]
    let share = done as f32 / total.max(1) as f32;
    let timing = if hide_timing {
        String::new()
    } else {
        format!(", {compute_ms:.0} ms")
    };
    ui.add(
        egui::ProgressBar::new(share)
            .desired_width(160.0)
            .text(format!("{done} / {total} {what}{timing}")),
    );
}

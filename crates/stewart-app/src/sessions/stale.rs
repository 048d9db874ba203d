//! What changed since a session was computed, in words: the parameters and docking settings that
//! differ, and the sentence a view shows.

use stewart_model::Parameters;
use stewart_model::docking::{DOCKING_SETTING_HELP, DockingSettings};

use crate::units::format_eng;

/// The parameters that differ between `then` and `now`, as "k4 50787 -> 60000 N/m".
pub fn parameter_changes(then: &Parameters, now: &Parameters) -> Vec<String> {
    stewart_model::ParamName::ALL
        .into_iter()
        .filter(|n| then.get(*n) != now.get(*n))
        .map(|n| {
            format!(
                "{} {} -> {} {}",
                n.as_str(),
                format_eng(then.get(n)),
                format_eng(now.get(n)),
                n.unit()
            )
        })
        .collect()
}

/// The docking settings that differ between `then` and `now`, by name, as "delay_s 0.005 -> 0.03".
pub fn docking_changes(then: &DockingSettings, now: &DockingSettings) -> Vec<String> {
    DOCKING_SETTING_HELP
        .iter()
        .filter_map(|(name, _)| {
            let (a, b) = (then.get(name)?, now.get(name)?);
            // A filter or a limit that is off reads as infinity.
            let shown = |v: f64| {
                if v.is_infinite() {
                    "none".to_owned()
                } else {
                    format_eng(v)
                }
            };
            (a != b).then(|| format!("{name} {} -> {}", shown(a), shown(b)))
        })
        .chain((then.facility != now.facility).then(|| {
            format!(
                "facility {} -> {}",
                then.facility.as_str(),
                now.facility.as_str()
            )
        }))
        .chain((then.compensator != now.compensator).then(|| {
            format!(
                "compensator {} -> {}",
                then.compensator.as_str(),
                now.compensator.as_str()
            )
        }))
        .collect()
}

/// One sentence saying what changed since a session was computed, or `None` if nothing did.
pub fn stale_sentence(what: &str, changes: &[String]) -> Option<String> {
    (!changes.is_empty()).then(|| {
        format!(
            "{what} was computed before these changes: {}.",
            changes.join(", ")
        )
    })
}

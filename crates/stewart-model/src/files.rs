//! What a loaded text holds (scenario, calibration or sysid data, time series, force history).
//!
//! The one classifier the engine's front ends share, from the first line that is not blank or a
//! `#` comment; built on the formats' own header tests ([`is_time_record_header`],
//! [`is_frequency_header`], [`csv_kind`]).

use crate::calibrate::data::{is_frequency_header, is_time_record_header};
use crate::sysid::chirp::{CsvKind, csv_kind};

/// What a text holds, as [`classify`] tells it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileKind {
    /// A scenario (JSON: the text starts with `{`).
    Scenario,
    /// Calibration data read as a time record (`t,Fa,<measured outputs>`); in the calibrate view,
    /// also any text that is neither a scenario nor a frequency response (its reading then says
    /// what is wrong).
    CalibrationRecord,
    /// Calibration data read as a frequency response (`frequency_hz,re,im` or
    /// `frequency_hz,magnitude,phase_deg`): only in the calibrate view.
    CalibrationResponse,
    /// Identification records `t,input,output`.
    SysidRecords,
    /// Identification response data (first column `f...`).
    SysidResponse,
    /// A simulated time series (`t_s,x1_m,...,fa_n,...` or an earlier version's `t,x1,...,fa`),
    /// whose force history is loaded.
    TimeSeries,
    /// Anything else: read as a force history (`t,Fa` or a headerless table).
    ForceHistory,
}

/// Where the text is being loaded, which changes what an ambiguous text is taken for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Hint {
    /// No particular view.
    #[default]
    None,
    /// The calibrate view is open: a frequency response, or any text that is not a scenario, is
    /// calibration data.
    Calibrating,
}

/// What `text` holds. In this order: a calibration time record header; with
/// [`Hint::Calibrating`], a frequency-response header or any text not starting with `{`
/// (calibration data); then by [`csv_kind`]: records, response data, a time series; a text
/// starting with `{` is a scenario; anything else is a force history.
pub fn classify(text: &str, hint: Hint) -> FileKind {
    let json = text.trim_start().starts_with('{');
    if is_time_record_header(text) {
        return FileKind::CalibrationRecord;
    }
    if hint == Hint::Calibrating {
        if is_frequency_header(text) {
            return FileKind::CalibrationResponse;
        }
        if !json {
            return FileKind::CalibrationRecord;
        }
    }
    match csv_kind(text) {
        CsvKind::Records => FileKind::SysidRecords,
        CsvKind::Response => FileKind::SysidResponse,
        CsvKind::TimeSeries => FileKind::TimeSeries,
        CsvKind::Other if json => FileKind::Scenario,
        CsvKind::Other => FileKind::ForceHistory,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TIME_RECORD: &str = "t,Fa,x1\n0,1,2\n";
    const FREQUENCY: &str = "frequency_hz,re,im\n1,2,3\n";
    const MAG_PHASE: &str = "# measured\nfrequency_hz, magnitude, phase_deg\n1,2,3\n";
    const RECORDS: &str = "t,input,output\n0,1,2\n";
    const RESPONSE: &str = "f,re,im,weight\n1,2,3,4\n";
    const SERIES: &str = "t_s,x1_m,x2_m,x3_m,fa_n\n0,0,0,0,1\n";
    const OLD_SERIES: &str = "t,x1,x2,x3,fa\n0,0,0,0,1\n";
    const FORCE: &str = "t,Fa\n0,1\n1,2\n";
    const HEADERLESS: &str = "0,1\n1,2\n";
    const SCENARIO: &str = "  {\"params\": {}}";

    #[test]
    fn outside_the_calibrate_view() {
        let kind = |t| classify(t, Hint::None);
        assert_eq!(kind(TIME_RECORD), FileKind::CalibrationRecord);
        assert_eq!(
            kind("\n# comment\nt_s,fa_n,a3\n"),
            FileKind::CalibrationRecord
        );
        assert_eq!(kind(FREQUENCY), FileKind::SysidResponse);
        assert_eq!(kind(MAG_PHASE), FileKind::SysidResponse);
        assert_eq!(kind(RECORDS), FileKind::SysidRecords);
        assert_eq!(kind(RESPONSE), FileKind::SysidResponse);
        assert_eq!(kind(SERIES), FileKind::TimeSeries);
        assert_eq!(kind(OLD_SERIES), FileKind::TimeSeries);
        assert_eq!(kind(FORCE), FileKind::ForceHistory);
        assert_eq!(kind(HEADERLESS), FileKind::ForceHistory);
        assert_eq!(kind(""), FileKind::ForceHistory);
        assert_eq!(kind(SCENARIO), FileKind::Scenario);
    }

    #[test]
    fn in_the_calibrate_view() {
        let kind = |t| classify(t, Hint::Calibrating);
        assert_eq!(kind(TIME_RECORD), FileKind::CalibrationRecord);
        assert_eq!(kind(FREQUENCY), FileKind::CalibrationResponse);
        assert_eq!(kind(MAG_PHASE), FileKind::CalibrationResponse);
        // Not a scenario: read as calibration data (whose reading reports the problem).
        for t in [RECORDS, RESPONSE, SERIES, FORCE, HEADERLESS, ""] {
            assert_eq!(kind(t), FileKind::CalibrationRecord, "{t}");
        }
        assert_eq!(kind(SCENARIO), FileKind::Scenario);
    }
}

//! Enum values by name: every value, its name, and parsing a name back with one error message.

use crate::error::ModelError;

/// An enum whose values have names (on the command line, in settings files, in the app).
///
/// [`Named::parse`] reads a name case-insensitively (surrounding blanks ignored) and refuses an
/// unknown one with [`ModelError::UnknownName`], listing every name in the order of
/// [`Named::ALL`].
pub trait Named: Copy + 'static {
    /// What kind of name, for the error (`parameter`, `facility` ...).
    const KIND: &'static str;
    /// Every value, in the order their names are listed.
    const ALL: &'static [Self];

    /// The value's name.
    fn name(self) -> &'static str;

    /// The value a name names, if any: `name` trimmed and lower-cased against [`Named::name`].
    fn find(name: &str) -> Option<Self> {
        let lower = name.trim().to_ascii_lowercase();
        Self::ALL.iter().copied().find(|v| v.name() == lower)
    }

    /// The value a name names, or the error that lists the names allowed.
    fn parse(name: &str) -> Result<Self, ModelError> {
        Self::find(name).ok_or_else(|| ModelError::UnknownName {
            kind: Self::KIND,
            name: name.to_owned(),
            expected: Self::ALL
                .iter()
                .map(|v| v.name())
                .collect::<Vec<_>>()
                .join(", "),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibrate::{Channel, Method};
    use crate::docking::{Facility, MapVariable};
    use crate::params::ParamName;

    #[test]
    fn names_parse_back_and_unknown_ones_list_the_names() {
        assert_eq!(ParamName::parse(" K4 "), Ok(ParamName::K4));
        assert_eq!(Facility::parse("Delay"), Ok(Facility::Delay));
        assert_eq!(Method::parse("half-power"), Ok(Method::HalfPower));
        assert_eq!(MapVariable::parse("delay_s"), Ok(MapVariable::Delay));
        assert_eq!(Channel::parse("\"x1_m\""), Ok(Channel::X1));
        assert_eq!(Facility::find("\"ideal\""), None);
        let err = |r: Result<Facility, ModelError>| r.map_err(|e| e.to_string()).err();
        assert_eq!(
            err(Facility::parse("rig")),
            Some(
                ModelError::UnknownName {
                    kind: "facility",
                    name: "rig".to_owned(),
                    expected: "ideal, delay, platform".to_owned(),
                }
                .to_string()
            )
        );
        for p in ParamName::ALL {
            assert_eq!(ParamName::parse(p.name()), Ok(p));
        }
    }
}

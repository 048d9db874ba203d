//! What the page's live region says after an edit settles: the results that changed (the first
//! frequency, its damping, the docking restitution), once, not at every frame of a drag.

/// Seconds the results must stay the same before they are announced.
pub const SETTLE_S: f64 = 0.8;

/// A result a listener follows: its name and its value as shown ("first frequency", "3.21 Hz").
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Fact {
    pub name: &'static str,
    pub shown: String,
}

/// Watches the facts frame by frame and says which changed once they settle.
#[derive(Debug, Default)]
pub struct Announcer {
    /// What was last announced (or first seen, which is not announced).
    said: Option<Vec<Fact>>,
    /// The facts now, and since when they are so.
    pending: Option<(Vec<Fact>, f64)>,
}

impl Announcer {
    /// Changed results are waiting to settle (the caller asks for a frame after [`SETTLE_S`]).
    pub fn waiting(&self) -> bool {
        self.pending.is_some()
    }

    /// Takes this frame's facts at time `now_s`; returns the sentence to announce when they
    /// differ from the last announced and have not changed for [`SETTLE_S`]. The first facts
    /// seen are the baseline (a page that opens says nothing).
    pub fn update(&mut self, facts: Vec<Fact>, now_s: f64) -> Option<String> {
        let Some(said) = &self.said else {
            self.said = Some(facts);
            return None;
        };
        if *said == facts {
            self.pending = None;
            return None;
        }
        match &self.pending {
            Some((p, _)) if *p == facts => {}
            _ => {
                self.pending = Some((facts, now_s));
                return None;
            }
        }
        let (facts, since) = self.pending.as_ref()?;
        if now_s - since < SETTLE_S {
            return None;
        }
        let changed: Vec<String> = facts
            .iter()
            .filter(|f| !said.iter().any(|s| s == *f))
            .map(|f| match said.iter().find(|s| s.name == f.name) {
                Some(old) => format!("{} {} (was {})", f.name, f.shown, old.shown),
                None => format!("{} {}", f.name, f.shown),
            })
            .collect();
        let gone: Vec<String> = said
            .iter()
            .filter(|s| !facts.iter().any(|f| f.name == s.name))
            .map(|s| format!("{} no longer shown", s.name))
            .collect();
        let sentence = changed
            .into_iter()
            .chain(gone)
            .collect::<Vec<_>>()
            .join("; ");
        self.said = self.pending.take().map(|(f, _)| f);
        (!sentence.is_empty()).then(|| format!("Now: {sentence}."))
    }
}

//! The layout chosen by the window's width (phone, tablet, desktop) and the phone's panes.

/// Widest window [points] drawn as one column (a phone).
pub const NARROW_MAX_WIDTH: f32 = 700.0;
/// Widest window [points] drawn with collapsible parameters (a tablet); wider is the full layout.
pub const MEDIUM_MAX_WIDTH: f32 = 1200.0;

/// The layout chosen by the window's width.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// Parameters, the view and the stack side by side.
    Wide,
    /// The parameters collapsible (closed at first), a narrower stack beside the view.
    Medium,
    /// One column: a bar chooses the parameters, the view or the stack; touch-sized controls.
    Narrow,
}

impl Layout {
    /// The layout for a window `width` points wide.
    pub fn for_width(width: f32) -> Self {
        if width <= NARROW_MAX_WIDTH {
            Self::Narrow
        } else if width <= MEDIUM_MAX_WIDTH {
            Self::Medium
        } else {
            Self::Wide
        }
    }
}

/// What the one column of the narrow layout shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Pane {
    /// The parameter panel.
    Parameters,
    /// The open view.
    #[default]
    View,
    /// The animated stack.
    Stack,
}

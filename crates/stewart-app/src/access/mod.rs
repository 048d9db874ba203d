//! Accessibility: the widget tree egui builds, planned as page elements for the browser's
//! mirror, and the announcements of results that changed.

pub mod announce;
pub mod dom;
pub mod tree;

pub use announce::Announcer;
pub use dom::{Element, Tag, plan};
pub use tree::{AccessTree, Inbox, Widget};

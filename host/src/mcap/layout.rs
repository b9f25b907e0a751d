//! Where each column of a row goes: a [`Layout`] names the row kind (the
//! channels' `row` metadata, so a reader finds them again), the topics
//! and the column-name prefixes each takes, and the columns whose change
//! is a model jump. Prefixes, not names, so columns that grow a suffix
//! (one per axis, say) keep their topic.

/// How one row type is recorded.
#[derive(Debug)]
pub struct Layout {
    /// The row kind, written as the channels' `row` metadata.
    pub row: &'static str,
    /// Put before every topic (`""` for the main log of a file).
    pub prefix: &'static str,
    /// The column holding the run's clock, s: every message's time stamp,
    /// and a field of every message.
    pub time: &'static str,
    /// Topics and the column-name prefixes they take; a column goes to the
    /// first topic with a matching prefix.
    pub topics: &'static [(&'static str, &'static [&'static str])],
    /// The topic of the columns no prefix matches.
    pub fallback: &'static str,
    /// Columns whose change from the row before is a model jump: each such
    /// row is also a message on [`JUMPS`].
    pub jumps: &'static [&'static str],
}

/// The topic of the jump events.
pub const JUMPS: &str = "/jumps";

impl Layout {
    /// The topic of column `name` (without the prefix).
    pub fn topic_of(&self, name: &str) -> &'static str {
        self.topics
            .iter()
            .find(|(_, prefixes)| prefixes.iter().any(|p| name.starts_with(p)))
            .map_or(self.fallback, |(t, _)| t)
    }

    /// `topic` with this layout's prefix.
    pub fn full_topic(&self, topic: &str) -> String {
        format!("{}{topic}", self.prefix)
    }

    /// The schema name of `topic`: `mmt.<row>.<topic>`.
    pub fn schema_name(&self, topic: &str) -> String {
        format!("mmt.{}.{}", self.row, topic.trim_start_matches('/'))
    }
}

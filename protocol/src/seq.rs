//! Sequence-gap and duplicate detection for the periodic packets.

/// What one received sequence number says about the stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeqEvent {
    /// The first packet seen, or the one right after the previous.
    InOrder,
    /// `lost` packets are missing before this one.
    Gap { lost: u16 },
    /// Same number as the previous packet.
    Duplicate,
    /// Older than the newest packet seen (reordered or replayed).
    Stale,
}

/// Counters of a [`SeqTracker`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SeqStats {
    pub received: u32,
    pub lost: u32,
    pub duplicates: u32,
    pub stale: u32,
}

/// Tracks a wrapping 16-bit sequence number.
#[derive(Debug, Clone, Copy, Default)]
pub struct SeqTracker {
    last: Option<u16>,
    stats: SeqStats,
}

impl SeqTracker {
    pub const fn new() -> Self {
        Self {
            last: None,
            stats: SeqStats {
                received: 0,
                lost: 0,
                duplicates: 0,
                stale: 0,
            },
        }
    }

    pub fn stats(&self) -> &SeqStats {
        &self.stats
    }

    /// Forget the previous number (a new session starts anywhere).
    pub fn reset(&mut self) {
        self.last = None;
    }

    /// Classify `seq`; a jump of more than half the range counts as stale.
    pub fn observe(&mut self, seq: u16) -> SeqEvent {
        self.stats.received = self.stats.received.saturating_add(1);
        let Some(last) = self.last else {
            self.last = Some(seq);
            return SeqEvent::InOrder;
        };
        let d = seq.wrapping_sub(last);
        let ev = match d {
            0 => SeqEvent::Duplicate,
            1 => SeqEvent::InOrder,
            d if d < 0x8000 => SeqEvent::Gap { lost: d - 1 },
            _ => SeqEvent::Stale,
        };
        match ev {
            SeqEvent::Duplicate => self.stats.duplicates = self.stats.duplicates.saturating_add(1),
            SeqEvent::Stale => self.stats.stale = self.stats.stale.saturating_add(1),
            SeqEvent::Gap { lost } => {
                self.stats.lost = self.stats.lost.saturating_add(lost as u32);
                self.last = Some(seq);
            }
            SeqEvent::InOrder => self.last = Some(seq),
        }
        ev
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_duplicates_and_wrap() {
        let mut t = SeqTracker::new();
        assert_eq!(t.observe(65534), SeqEvent::InOrder);
        assert_eq!(t.observe(65535), SeqEvent::InOrder);
        assert_eq!(t.observe(0), SeqEvent::InOrder);
        assert_eq!(t.observe(0), SeqEvent::Duplicate);
        assert_eq!(t.observe(4), SeqEvent::Gap { lost: 3 });
        assert_eq!(t.observe(2), SeqEvent::Stale);
        assert_eq!(t.observe(5), SeqEvent::InOrder);
        assert_eq!(
            *t.stats(),
            SeqStats {
                received: 7,
                lost: 3,
                duplicates: 1,
                stale: 1
            }
        );
    }
}

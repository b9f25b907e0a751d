//! The four directions of the two serial links (master board and host,
//! slave board and host), a value per direction, and the frame meter both
//! runners put on each one.

use std::ops::{Index, IndexMut};

use serde::Serialize;

/// One direction of one link.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dir {
    /// Master board to host.
    Up,
    /// Host to master board.
    Down,
    /// Slave board to host.
    SlaveUp,
    /// Host to slave board.
    SlaveDown,
}

impl Dir {
    pub const ALL: [Dir; 4] = [Dir::Up, Dir::Down, Dir::SlaveUp, Dir::SlaveDown];

    /// Position in [`Dir::ALL`] (seeds the fault stage of the direction).
    pub fn index(self) -> usize {
        self as usize
    }
}

/// A value for each direction; serialized as `up`, `down`, `slave_up`,
/// `slave_down`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct PerDir<T> {
    pub up: T,
    pub down: T,
    pub slave_up: T,
    pub slave_down: T,
}

impl<T> PerDir<T> {
    pub fn from_fn(mut f: impl FnMut(Dir) -> T) -> Self {
        Self {
            up: f(Dir::Up),
            down: f(Dir::Down),
            slave_up: f(Dir::SlaveUp),
            slave_down: f(Dir::SlaveDown),
        }
    }

    pub fn map<U>(&self, mut f: impl FnMut(&T) -> U) -> PerDir<U> {
        PerDir::from_fn(|d| f(&self[d]))
    }

    /// The values in the order of [`Dir::ALL`].
    pub fn iter(&self) -> impl Iterator<Item = &T> {
        [&self.up, &self.down, &self.slave_up, &self.slave_down].into_iter()
    }

    pub fn iter_mut(&mut self) -> impl Iterator<Item = &mut T> {
        [
            &mut self.up,
            &mut self.down,
            &mut self.slave_up,
            &mut self.slave_down,
        ]
        .into_iter()
    }
}

impl<T> Index<Dir> for PerDir<T> {
    type Output = T;
    fn index(&self, d: Dir) -> &T {
        match d {
            Dir::Up => &self.up,
            Dir::Down => &self.down,
            Dir::SlaveUp => &self.slave_up,
            Dir::SlaveDown => &self.slave_down,
        }
    }
}

impl<T> IndexMut<Dir> for PerDir<T> {
    fn index_mut(&mut self, d: Dir) -> &mut T {
        match d {
            Dir::Up => &mut self.up,
            Dir::Down => &mut self.down,
            Dir::SlaveUp => &mut self.slave_up,
            Dir::SlaveDown => &mut self.slave_down,
        }
    }
}

/// Largest frame and frame count of a byte stream: frames end at the
/// COBS delimiter, a zero byte, which is counted in the frame's length.
#[derive(Debug, Default)]
pub struct FrameMeter {
    len: usize,
    /// Largest frame so far, bytes (delimiter included).
    pub max: usize,
    pub frames: u64,
}

impl FrameMeter {
    pub fn feed(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.feed_byte(b);
        }
    }

    pub fn feed_byte(&mut self, b: u8) {
        self.len += 1;
        if b == 0 {
            self.max = self.max.max(self.len);
            self.frames += 1;
            self.len = 0;
        }
    }
}

//! The master's report, `Packet::MasterToHost`, written straight into
//! postcard's bytes: the one packet the firmware encodes every tick.
//!
//! postcard's serializer goes through serde for each of its 16 fields and
//! copies each varint out of a scratch buffer; on the Cortex-M4 that was
//! about 1,100 of the 1,500 instructions of encoding the frame. This writes
//! the same bytes directly: the variant index, then each field in
//! declaration order, unsigned integers as LEB128 varints and `i32` wire
//! scalars zigzagged first, the architecture as its variant index. The
//! property tests compare every packet's frame with `postcard::to_slice`'s,
//! so the wire has one definition, postcard's.

use crate::{MasterToHost, Vec3};

/// Variant index of `Packet::MasterToHost` (its place in the enum).
const MASTER_TO_HOST_INDEX: u32 = 2;

/// Writes `m` as postcard writes `Packet::MasterToHost(m)`; the length,
/// or `None` if `out` is too short.
pub(crate) fn write_master_to_host(m: &MasterToHost, out: &mut [u8]) -> Option<usize> {
    let mut w = Writer { out, at: 0 };
    w.varint(MASTER_TO_HOST_INDEX)?;
    w.varint(m.seq as u32)?;
    w.varint(m.t_master_us)?;
    w.vec3(m.x_task.map(|c| c.raw()))?;
    w.vec3(m.f_task.map(|c| c.raw()))?;
    w.vec3(m.x_m.map(|c| c.raw()))?;
    w.vec3(m.v_m.map(|c| c.raw()))?;
    w.varint(m.architecture as u32)?;
    Some(w.at)
}

struct Writer<'a> {
    out: &'a mut [u8],
    at: usize,
}

impl Writer<'_> {
    /// LEB128: seven bits per byte, low first, the high bit set on all but
    /// the last. Inlined at each field: a call per varint costs the tick
    /// about 250 instructions more, for 1 KB less code.
    #[inline]
    fn varint(&mut self, mut v: u32) -> Option<()> {
        while v >= 0x80 {
            *self.out.get_mut(self.at)? = v as u8 | 0x80;
            self.at += 1;
            v >>= 7;
        }
        *self.out.get_mut(self.at)? = v as u8;
        self.at += 1;
        Some(())
    }

    /// Zigzag (`0, -1, 1, -2, ..` to `0, 1, 2, 3, ..`), then a varint.
    #[inline]
    fn signed(&mut self, v: i32) -> Option<()> {
        self.varint(((v << 1) ^ (v >> 31)) as u32)
    }

    #[inline]
    fn vec3(&mut self, v: Vec3<i32>) -> Option<()> {
        self.signed(v.x)?;
        self.signed(v.y)?;
        self.signed(v.z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::{Force, Pos, Vel, WIRE_MAX};
    use crate::{Architecture, Packet};

    fn report(seq: u16, t: u32, c: i32, architecture: Architecture) -> MasterToHost {
        MasterToHost {
            seq,
            t_master_us: t,
            x_task: Vec3::new(Pos::from_raw(c), Pos::from_raw(-c), Pos::from_raw(1)),
            f_task: Vec3::new(Force::from_raw(-c), Force::from_raw(c), Force::ZERO),
            x_m: Vec3::new(Pos::from_raw(c / 3), Pos::from_raw(63), Pos::from_raw(-64)),
            v_m: Vec3::new(Vel::from_raw(c), Vel::from_raw(64), Vel::from_raw(-65)),
            architecture,
        }
    }

    #[test]
    fn the_bytes_are_postcards_at_every_varint_length() {
        let archs = [
            Architecture::ModelMediated,
            Architecture::PositionPosition,
            Architecture::PositionForce,
        ];
        for (i, c) in [
            0, 1, -1, 63, -64, 64, 8191, -8192, 8192, WIRE_MAX, -WIRE_MAX,
        ]
        .into_iter()
        .enumerate()
        {
            for (seq, t) in [(0, 0), (127, 128), (u16::MAX, u32::MAX), (300, 1 << 28)] {
                let m = report(seq, t, c, archs[i % 3]);
                let mut want = [0u8; 80];
                let want = postcard::to_slice(&Packet::MasterToHost(m), &mut want).unwrap();
                let mut got = [0u8; 80];
                let n = write_master_to_host(&m, &mut got).unwrap();
                assert_eq!(&got[..n], &want[..], "{m:?}");
                assert_eq!(write_master_to_host(&m, &mut got[..n - 1]), None);
            }
        }
    }
}

//! Framing: `COBS( postcard(packet) ++ crc16_le ) ++ 0x00`.
//!
//! The CRC is CRC-16/IBM-3740 (CCITT-FALSE) over the postcard bytes. COBS
//! removes every zero from the frame body, so `0x00` marks the end of a
//! frame and a receiver resynchronises at the next zero after garbage.

use crate::{Packet, PROTOCOL_VERSION};
use core::convert::Infallible;
use core::fmt;

/// CRC used on every frame.
pub const CRC: crc::Crc<u16> = crc::Crc::<u16>::new(&crc::CRC_16_IBM_3740);

/// Largest postcard payload of any packet.
pub const MAX_PAYLOAD: usize = 60;
/// Largest framed packet, delimiter included; longer frames are refused.
pub const MAX_FRAME: usize = MAX_PAYLOAD + 2 + 2 + 1;

/// Why a frame was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameError {
    /// A frame body longer than any packet ([`MAX_FRAME`] framed bytes).
    Oversized,
    /// The bytes are not valid COBS.
    Cobs,
    /// Shorter than a CRC plus one payload byte.
    TooShort,
    /// CRC mismatch: the frame was corrupted or truncated.
    Crc,
    /// CRC matched but the payload is no valid packet.
    Undecodable,
    /// A handshake carried another protocol version.
    VersionMismatch { got: u16 },
}

impl fmt::Display for FrameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FrameError::Oversized => write!(f, "frame longer than {MAX_FRAME} bytes"),
            FrameError::Cobs => write!(f, "invalid COBS encoding"),
            FrameError::TooShort => write!(f, "frame too short to hold a CRC"),
            FrameError::Crc => write!(f, "CRC mismatch"),
            FrameError::Undecodable => write!(f, "payload is not a valid packet"),
            FrameError::VersionMismatch { got } => write!(
                f,
                "protocol version mismatch: peer speaks {got}, we speak {PROTOCOL_VERSION}"
            ),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for FrameError {}

/// Why a packet could not be encoded (only if the output buffer is short).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EncodeError;

impl fmt::Display for EncodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "output buffer too small for the frame")
    }
}

#[cfg(feature = "std")]
impl std::error::Error for EncodeError {}

/// Encode and frame `packet` into `out`; returns the frame (delimiter
/// included). A buffer of [`MAX_FRAME`] bytes always suffices.
///
/// postcard straight into `out` one byte in, the CRC after it, then COBS
/// in place: the byte left free in front and every zero of the body
/// become the distance to the next zero. No block of a packet
/// reaches COBS's longest (254 data bytes), so nothing moves. On the
/// Cortex-M4 our own COBS and the streaming decoder below took the
/// firmware tick from 3736 to 3000 instructions (QEMU count) against the
/// `cobs` crate, which is general over lengths and error paths the
/// firmware never needs; encoding in place rather than from a zeroed
/// scratch buffer took another 172 off (5,285 to 5,113), and gathering
/// a frame whole, read straight into the decoder, before undoing its
/// COBS in place (the decoder below) 373 more (to 4,740). The property
/// tests compare every frame with the crate's.
///
/// The master's report, sent every tick, skips serde: it is written
/// straight into the same bytes (module `periodic`).
pub fn encode<'a>(packet: &Packet, out: &'a mut [u8]) -> Result<&'a [u8], EncodeError> {
    let body = out.get_mut(1..).ok_or(EncodeError)?;
    let room = body.len().min(MAX_PAYLOAD);
    let n = match packet {
        Packet::MasterToHost(m) => {
            crate::periodic::write_master_to_host(m, &mut body[..room]).ok_or(EncodeError)?
        }
        _ => postcard::to_slice(packet, &mut body[..room])
            .map_err(|_| EncodeError)?
            .len(),
    };
    let crc = CRC.checksum(&body[..n]);
    body.get_mut(n..n + 3)
        .ok_or(EncodeError)?
        .copy_from_slice(&[crc as u8, (crc >> 8) as u8, 0]);
    Ok(cobs_in_place(&mut out[..n + 4]))
}

// Every block is shorter than COBS's longest, so in-place encoding holds.
const _: () = assert!(MAX_PAYLOAD + 2 < 0xFE);

/// COBS in place: `frame[1..]` holds the body and the delimiter after it,
/// `frame[0]` is free; the free byte and each zero of the body become the
/// distance to the next zero (the delimiter's stays). The whole frame.
fn cobs_in_place(frame: &mut [u8]) -> &[u8] {
    let last = frame.len() - 1;
    let mut code_at = 0;
    while let Some(gap) = frame[code_at + 1..last].iter().position(|&b| b == 0) {
        frame[code_at] = (gap + 1) as u8;
        code_at += gap + 1;
    }
    frame[code_at] = (last - code_at) as u8;
    frame
}

/// One framed packet, delimiter included, in a buffer that fits any packet.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct Frame {
    bytes: [u8; MAX_FRAME],
    len: usize,
}

impl Frame {
    /// Encode and frame `packet`.
    pub fn encode(packet: &Packet) -> Frame {
        let mut bytes = [0u8; MAX_FRAME];
        // MAX_FRAME holds every packet (checked by the size tests), so this
        // cannot fail; an empty frame would mark a bug.
        let len = encode(packet, &mut bytes).map_or(0, |f| f.len());
        Frame { bytes, len }
    }

    /// The framed bytes, delimiter included.
    pub fn as_bytes(&self) -> &[u8] {
        &self.bytes[..self.len]
    }

    /// Framed length, delimiter included.
    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

impl AsRef<[u8]> for Frame {
    fn as_ref(&self) -> &[u8] {
        self.as_bytes()
    }
}

impl fmt::Debug for Frame {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_tuple("Frame").field(&self.as_bytes()).finish()
    }
}

/// Counters of everything a [`Decoder`] has seen.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DecodeStats {
    pub frames_ok: u32,
    pub oversized: u32,
    pub cobs: u32,
    pub too_short: u32,
    pub crc: u32,
    pub undecodable: u32,
    pub version_mismatch: u32,
}

impl DecodeStats {
    /// All refused frames.
    pub fn bad(&self) -> u32 {
        self.oversized
            + self.cobs
            + self.too_short
            + self.crc
            + self.undecodable
            + self.version_mismatch
    }

    fn count(&mut self, e: FrameError) {
        let c = match e {
            FrameError::Oversized => &mut self.oversized,
            FrameError::Cobs => &mut self.cobs,
            FrameError::TooShort => &mut self.too_short,
            FrameError::Crc => &mut self.crc,
            FrameError::Undecodable => &mut self.undecodable,
            FrameError::VersionMismatch { .. } => &mut self.version_mismatch,
        };
        *c = c.saturating_add(1);
    }
}

/// Streaming decoder: feed bytes in any chunking, get whole packets.
///
/// A frame's COBS bytes are gathered as they arrive (a copy per chunk, or
/// none with [`Decoder::read_with`], and a scan for the delimiter) and
/// undone in place when its delimiter comes: a frame of this size has no
/// full (0xFF) block, so the body is the bytes after the first code with
/// every later code byte set back to the zero it stands for, and nothing
/// moves. A truncated frame is glued to the next one up to its delimiter,
/// so it costs at most itself and its successor; decoding is back in step
/// at the next delimiter.
#[derive(Debug, Clone)]
pub struct Decoder {
    /// COBS bytes (first code byte, then the encoded body) of the frame in
    /// progress; after the frame ends, `buf[1..len]` is its decoded body.
    /// One byte longer than the longest frame, so a full buffer is an
    /// oversized frame.
    buf: [u8; RAW_MAX + 1],
    len: usize,
    /// The frame in progress outgrew `buf` (its bytes were dropped).
    overflow: bool,
    stats: DecodeStats,
}

/// COBS bytes of the longest body (payload and CRC) the decoder takes: one
/// code byte more than the body.
const RAW_MAX: usize = MAX_PAYLOAD + 2 + 1;

impl Default for Decoder {
    fn default() -> Self {
        Self::new()
    }
}

impl Decoder {
    pub const fn new() -> Self {
        Self {
            buf: [0; RAW_MAX + 1],
            len: 0,
            overflow: false,
            stats: DecodeStats {
                frames_ok: 0,
                oversized: 0,
                cobs: 0,
                too_short: 0,
                crc: 0,
                undecodable: 0,
                version_mismatch: 0,
            },
        }
    }

    pub fn stats(&self) -> &DecodeStats {
        &self.stats
    }

    /// Drop any partial frame (for example after a port was reopened).
    pub fn reset(&mut self) {
        self.len = 0;
        self.overflow = false;
    }

    /// Take one byte; returns a result when the byte ends a frame.
    #[inline]
    pub fn push(&mut self, byte: u8) -> Option<Result<Packet, FrameError>> {
        let mut out = None;
        self.feed(&[byte], |r| out = Some(r));
        out
    }

    /// Feed a chunk and call `f` for every frame it completes, in order.
    pub fn feed(&mut self, mut bytes: &[u8], mut f: impl FnMut(Result<Packet, FrameError>)) {
        while !bytes.is_empty() {
            let Ok(n) = self.read_with(
                |room| -> Result<usize, Infallible> {
                    let n = room.len().min(bytes.len());
                    room[..n].copy_from_slice(&bytes[..n]);
                    Ok(n)
                },
                &mut f,
            );
            bytes = &bytes[n..];
        }
    }

    /// Let `read` fill the free end of the frame in progress (as
    /// `embedded_io::Read::read` fills a buffer: a prefix, its length
    /// returned), then take those bytes as [`Decoder::feed`] does and call
    /// `f` for every frame they complete. The bytes land in place: a board
    /// reads its port straight into the decoder. Returns `read`'s result.
    pub fn read_with<E>(
        &mut self,
        read: impl FnOnce(&mut [u8]) -> Result<usize, E>,
        mut f: impl FnMut(Result<Packet, FrameError>),
    ) -> Result<usize, E> {
        let start = self.len;
        let n = read(&mut self.buf[start..])?.min(self.buf.len() - start);
        let (mut from, mut end) = (start, start + n);
        while let Some(at) = self.buf[from..end].iter().position(|&b| b == 0) {
            let delimiter = from + at;
            self.len = delimiter;
            if let Some(r) = self.end_frame() {
                f(r);
            }
            // What follows the delimiter starts the next frame.
            shift_to_front(&mut self.buf, delimiter + 1, end);
            (from, end) = (0, end - delimiter - 1);
        }
        self.len = end;
        if end == self.buf.len() {
            // A full buffer and no delimiter: the frame is longer than any
            // packet. Its bytes are dropped; its end is still looked for.
            self.overflow = true;
            self.len = 0;
        }
        Ok(n)
    }

    fn end_frame(&mut self) -> Option<Result<Packet, FrameError>> {
        let (len, overflow) = (self.len, self.overflow);
        self.reset();
        if len == 0 && !overflow {
            // Back-to-back delimiters are idle filler, not a frame.
            return None;
        }
        let r = if overflow {
            Err(FrameError::Oversized)
        } else {
            match uncobs_in_place(&mut self.buf[..len]) {
                Some(body) => decode_body(body),
                None => Err(FrameError::Cobs),
            }
        };
        match r {
            Ok(_) => self.stats.frames_ok = self.stats.frames_ok.saturating_add(1),
            Err(e) => self.stats.count(e),
        }
        Some(r)
    }
}

/// Move `buf[from..to]` to the front, `from > 0`, in copies of at most
/// `from` bytes, which never overlap: `copy_within` would link `memmove`,
/// 1.5 KB of a board's flash for a move that only garbage or a burst of
/// frames needs.
fn shift_to_front(buf: &mut [u8], from: usize, to: usize) {
    let mut done = 0;
    while from + done < to {
        let k = (to - from - done).min(from);
        let (front, back) = buf.split_at_mut(from + done);
        front[done..done + k].copy_from_slice(&back[..k]);
        done += k;
    }
}

/// Undo COBS on a delimiter-free frame of at most [`RAW_MAX`] bytes: each
/// code byte gives the distance to the next, which stood for a zero; the
/// last block must end exactly at the frame's end (a code pointing past it
/// is a frame cut short, or a full block no frame this size can hold).
fn uncobs_in_place(raw: &mut [u8]) -> Option<&[u8]> {
    let mut next = *raw.first()? as usize;
    while next < raw.len() {
        // Zeros are delimiters, so no code is 0 in a gathered frame.
        let code = core::mem::replace(&mut raw[next], 0);
        if code == 0 {
            return None;
        }
        next += code as usize;
    }
    (next == raw.len()).then(|| &raw[1..])
}

/// Check and parse one decoded frame body (payload and CRC).
fn decode_body(body: &[u8]) -> Result<Packet, FrameError> {
    let n = body.len();
    if n < 3 {
        return Err(FrameError::TooShort);
    }
    let (payload, crc) = body.split_at(n - 2);
    if CRC.checksum(payload) != u16::from_le_bytes([crc[0], crc[1]]) {
        return Err(FrameError::Crc);
    }
    let packet = match postcard::take_from_bytes::<Packet>(payload) {
        Ok((p, [])) => p,
        _ => return Err(peek_version(payload).unwrap_or(FrameError::Undecodable)),
    };
    match packet.handshake_version() {
        Some(v) if v != PROTOCOL_VERSION => Err(FrameError::VersionMismatch { got: v }),
        _ => Ok(packet),
    }
}

/// A handshake from another protocol version may not parse as ours; its
/// version still sits right after the variant tag, so report that instead.
fn peek_version(payload: &[u8]) -> Option<FrameError> {
    let (&tag, rest) = payload.split_first()?;
    // Variant indices of Packet::Hello and Packet::HelloAck.
    if tag > 1 {
        return None;
    }
    let (got, _) = postcard::take_from_bytes::<u16>(rest).ok()?;
    (got != PROTOCOL_VERSION).then_some(FrameError::VersionMismatch { got })
}

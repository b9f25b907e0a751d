//! Semihosting output without `core::fmt` (keeps the formatting machinery
//! out of the image whose size the self-test reports).

use cortex_m_semihosting::{debug, hio};

const CAP: usize = 200;

/// A line assembled on the stack, then written in one semihosting call.
pub struct Line {
    buf: [u8; CAP],
    len: usize,
}

impl Line {
    pub const fn new() -> Self {
        Self {
            buf: [0; CAP],
            len: 0,
        }
    }

    fn byte(&mut self, b: u8) {
        if self.len < CAP {
            self.buf[self.len] = b;
            self.len += 1;
        }
    }

    #[inline(never)]
    pub fn str(&mut self, s: &str) -> &mut Self {
        s.bytes().for_each(|b| self.byte(b));
        self
    }

    #[inline(never)]
    pub fn u32(&mut self, v: u32) -> &mut Self {
        // Largest power of ten not above v, then one digit per power.
        let mut p = 1u32;
        while v / p >= 10 {
            p *= 10;
        }
        while p > 0 {
            self.byte(b'0' + (v / p % 10) as u8);
            p /= 10;
        }
        self
    }

    #[inline(never)]
    pub fn i32(&mut self, v: i32) -> &mut Self {
        if v < 0 {
            self.byte(b'-');
        }
        self.u32(v.unsigned_abs())
    }

    /// Writes the line plus a newline to the host's stdout.
    #[inline(never)]
    pub fn print(&mut self) {
        self.byte(b'\n');
        if let Ok(mut out) = hio::hstdout() {
            // Nowhere left to report a failed write to.
            let _ = out.write_all(&self.buf[..self.len]);
        }
    }

    /// Prints the line and leaves QEMU with a non-zero status.
    #[inline(never)]
    pub fn fail(&mut self) -> ! {
        self.print();
        exit(false)
    }
}

/// A line that starts with the failure marker the CI greps for.
#[cold]
#[inline(never)]
pub fn failure(what: &str) -> Line {
    let mut l = Line::new();
    l.str("selftest FAILED: ").str(what);
    l
}

/// Ends the QEMU process: status 0 on success, 1 otherwise.
pub fn exit(ok: bool) -> ! {
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    // Only reached without a semihosting host (real hardware).
    loop {
        cortex_m::asm::bkpt();
    }
}

//! Semihosting output without `core::fmt` (keeps the formatting machinery
//! out of the image whose size the self-test reports).

use cortex_m_semihosting::{debug, hio};

/// A line written to the host's stdout piece by piece (one semihosting
/// call each), so no line buffer is zeroed or copied.
pub struct Line {
    out: Option<hio::HostStream>,
}

impl Line {
    pub fn new() -> Self {
        Self {
            out: hio::hstdout().ok(),
        }
    }

    #[inline(never)]
    fn bytes(&mut self, b: &[u8]) -> &mut Self {
        if let Some(out) = &mut self.out {
            // Nowhere left to report a failed write to.
            let _ = out.write_all(b);
        }
        self
    }

    pub fn str(&mut self, s: &str) -> &mut Self {
        self.bytes(s.as_bytes())
    }

    #[inline(never)]
    pub fn u32(&mut self, v: u32) -> &mut Self {
        // Largest power of ten not above v, then one digit per power.
        let mut p = 1u32;
        while v / p >= 10 {
            p *= 10;
        }
        while p > 0 {
            self.bytes(&[b'0' + (v / p % 10) as u8]);
            p /= 10;
        }
        self
    }

    #[inline(never)]
    pub fn i32(&mut self, v: i32) -> &mut Self {
        if v < 0 {
            self.str("-");
        }
        self.u32(v.unsigned_abs())
    }

    /// Ends the line.
    #[inline(never)]
    pub fn print(&mut self) {
        self.str("\n");
    }

    /// Ends the line and leaves QEMU with a non-zero status.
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

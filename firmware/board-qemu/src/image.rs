//! Sizes of the linked image (from cortex-m-rt's linker symbols) and the
//! measured stack high-water mark.

extern "C" {
    static __vector_table: u32;
    static __sidata: u32;
    static __sdata: u32;
    static __edata: u32;
    static __euninit: u32;
    static _stack_start: u32;
    static _stack_end: u32;
}

fn addr(sym: &u32) -> usize {
    sym as *const u32 as usize
}

/// Load image in flash: vector table, `.text`, `.rodata` and the initial
/// values of `.data` (which cortex-m-rt's `link.x` places right after `.rodata`).
pub fn flash_bytes() -> usize {
    // SAFETY: only the addresses of the linker symbols are taken.
    unsafe { addr(&__sidata) + (addr(&__edata) - addr(&__sdata)) - addr(&__vector_table) }
}

/// Statically allocated RAM: `.data`, `.bss` and `.uninit`.
pub fn static_ram_bytes() -> usize {
    // SAFETY: only the addresses of the linker symbols are taken.
    unsafe { addr(&__euninit) - addr(&__sdata) }
}

const PAINT: u32 = 0x5AA5_C33C;
/// Bytes just below the current stack pointer left unpainted (this
/// function's own frame and the caller's).
const MARGIN: usize = 256;
/// How much stack is painted; far more than the firmware needs.
const PAINTED: usize = 64 * 1024;

fn painted_window() -> (usize, usize) {
    // SAFETY: only the addresses of the linker symbols are taken.
    let (bottom, top) = unsafe { (addr(&_stack_end), addr(&_stack_start)) };
    let lo = top.saturating_sub(PAINTED).max(bottom) & !3;
    (lo, top)
}

/// Fills the unused stack below the caller with a pattern, so that
/// [`stack_peak_bytes`] can later tell how deep the stack went.
#[inline(never)]
pub fn paint_stack() {
    let sp = cortex_m::register::msp::read() as usize - MARGIN;
    let (lo, _) = painted_window();
    let mut p = lo;
    while p < (sp & !3) {
        // SAFETY: [lo, sp - MARGIN) is RAM between the end of the statics
        // and the live stack, used by nobody yet.
        unsafe { core::ptr::write_volatile(p as *mut u32, PAINT) };
        p += 4;
    }
}

/// Deepest stack use since [`paint_stack`], bytes from the stack top.
pub fn stack_peak_bytes() -> usize {
    let (lo, top) = painted_window();
    let mut p = lo;
    // SAFETY: reads of RAM inside the painted window, below the live stack.
    while p < top && unsafe { core::ptr::read_volatile(p as *const u32) } == PAINT {
        p += 4;
    }
    top - p
}

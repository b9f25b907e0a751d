//! Links the no_std crates into a freestanding binary (see Cargo.toml).
#![no_std]
#![no_main]

// Load the whole firmware crate graph, used or not.
extern crate firmware;

use core::panic::PanicInfo;

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    loop {}
}

/// The prebuilt `core` for this target is built to unwind and names the
/// personality routine; with `panic = "abort"` it is never called.
#[no_mangle]
pub extern "C" fn rust_eh_personality() {}

/// Entry point; never run, only linked, so every crate's code is kept.
#[no_mangle]
pub extern "C" fn _start() -> ! {
    let p = protocol::Packet::Status(protocol::Status {
        device: protocol::DeviceKind::Master,
        code: protocol::StatusCode::Ok,
        detail: 0,
    });
    let buf = protocol::frame::Frame::encode(&p);
    let mut d = protocol::frame::Decoder::new();
    d.feed(buf.as_bytes(), |r| {
        core::hint::black_box(r.is_ok());
    });
    loop {}
}

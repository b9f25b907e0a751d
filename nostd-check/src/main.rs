//! Links the no_std crates into a freestanding binary (see Cargo.toml).
#![no_std]
#![no_main]

// Load the whole firmware and plant crate graphs, used or not.
extern crate firmware;
extern crate plant;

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
    // The master plant in f32, as the board self-test runs it (its
    // trigonometry comes from `libm`).
    let rail = plant::Rail::<f32>::from_board(&firmware::BoardConfig::default());
    let pose = rail.pose_at(core::hint::black_box(0.01));
    core::hint::black_box(pose.map(|p| rail.counts(&p)).is_ok());
    loop {}
}

//! The device-specific part of the vector table: the MPS2 AN385/AN386 FPGA
//! images have 32 external interrupts (QEMU's `hw/arm/mps2.c`: `num-irq`
//! 32). None is used, so all go to cortex-m-rt's `DefaultHandler`; a
//! generic cortex-m-rt build would reserve 240 entries (960 bytes).

/// One vector table entry.
#[repr(C)]
pub union Vector {
    handler: unsafe extern "C" fn(),
}

extern "C" {
    fn DefaultHandler();
}

#[link_section = ".vector_table.interrupts"]
#[no_mangle]
pub static __INTERRUPTS: [Vector; 32] = [const {
    Vector {
        handler: DefaultHandler,
    }
}; 32];

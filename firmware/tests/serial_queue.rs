//! The receive queue between a UART interrupt and the tick: every byte is
//! either delivered in order or counted as overflow; the transmit buffer
//! refuses, rather than drops, what does not fit.

use embedded_io::{Read, ReadReady, Write};
use firmware::serial_queue::{Overflow, QueuedSerial, RxSink, TxFull};
use heapless::spsc::Queue;

#[test]
fn bytes_are_delivered_in_order_or_counted_as_overflow() {
    // Capacity 63 (a heapless 0.8 queue of N holds N - 1).
    let mut q: Queue<u8, 64> = Queue::new();
    let overflow = Overflow::new();
    let (p, c) = q.split();
    let mut sink = RxSink::new(p, &overflow);
    let mut port: QueuedSerial<'_, 64, 8> = QueuedSerial::new(c);
    let mut next_in = 0u8;
    let mut next_out = 0u8;
    let (mut pushed, mut offered, mut got) = (0usize, 0usize, 0usize);
    let mut buf = [0u8; 16];
    // Bursts of up to 40 bytes against reads of up to 16: it overflows.
    for k in 0..2000usize {
        let burst: Vec<u8> = (0..(k * 7) % 41)
            .map(|_| {
                next_in = next_in.wrapping_add(1);
                next_in
            })
            .collect();
        offered += burst.len();
        let n = sink.push(&burst);
        pushed += n;
        // What was not queued is the tail of the burst; the sequence the
        // reader sees skips it.
        let skipped = burst.len() - n;
        if k % 3 == 0 {
            while port.read_ready().unwrap() {
                let m = port.read(&mut buf[..(k % 16) + 1]).unwrap();
                for &b in &buf[..m] {
                    next_out = next_out.wrapping_add(1);
                    assert_eq!(b, next_out, "byte order at burst {k}");
                }
                got += m;
            }
        }
        // Align the expected sequence with the dropped tail once it would
        // have been read (it is the newest, so it comes after the queue).
        if skipped > 0 {
            // Drain first so the skip lands at the right place.
            while port.read_ready().unwrap() {
                let m = port.read(&mut buf).unwrap();
                for &b in &buf[..m] {
                    next_out = next_out.wrapping_add(1);
                    assert_eq!(b, next_out);
                }
                got += m;
            }
            next_out = next_out.wrapping_add(skipped as u8);
        }
    }
    while port.read_ready().unwrap() {
        got += port.read(&mut buf).unwrap();
    }
    assert!(overflow.bytes() > 0, "the test must overflow the queue");
    assert_eq!(got, pushed);
    assert_eq!(offered, pushed + overflow.bytes() as usize);
}

#[test]
fn transmit_buffer_takes_what_fits_then_refuses() {
    let mut q: Queue<u8, 4> = Queue::new();
    let (_, c) = q.split();
    let mut port: QueuedSerial<'_, 4, 8> = QueuedSerial::new(c);
    assert_eq!(port.write(&[1, 2, 3, 4, 5]).unwrap(), 5);
    assert_eq!(port.write(&[6, 7, 8, 9]).unwrap(), 3);
    assert_eq!(port.write(&[10]), Err(TxFull));
    assert_eq!(port.tx(), &[1, 2, 3, 4, 5, 6, 7, 8]);
    port.clear_tx();
    assert!(
        port.write_all(&[1; 9]).is_err(),
        "a frame too long is an error"
    );
}

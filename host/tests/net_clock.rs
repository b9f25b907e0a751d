//! The clock estimate of the two-site link (the NTP on-wire method, RFC
//! 5905 section 8): the offset from four timestamps, the filter that
//! trusts the least delayed sample, and the slave site's estimate over the
//! simulated network.

use host::net::clock::{ClockFilter, Sample};

mod simnet;
use simnet::*;

#[test]
fn four_timestamps_give_offset_biased_by_half_the_delay_asymmetry() {
    let offset = 12_345_000u64; // server clock minus client clock, us
    let (d_out, d_back, dwell) = (3_000u64, 1_000u64, 250u64);
    let t1 = 5_000_000u64;
    let t2 = t1 + d_out + offset;
    let t3 = t2 + dwell;
    let t4 = t3 - offset + d_back;
    let s = Sample {
        t1_us: t1,
        t2_us: t2,
        t3_us: t3,
        t4_us: t4,
    };
    assert_eq!(s.round_trip_us(), (d_out + d_back) as i64);
    let bias = (d_out as f64 - d_back as f64) / 2.0;
    assert_eq!(
        s.offset_us(),
        offset as f64 + bias,
        "RFC 5905: half the asymmetry"
    );
    // Negative offset (server behind) through the same wrapping arithmetic.
    let s2 = Sample {
        t1_us: t1,
        t2_us: t1 + d_out - 700,
        t3_us: t1 + d_out - 700 + dwell,
        t4_us: t1 + d_out + dwell + d_back,
    };
    assert_eq!(s2.offset_us(), -700.0 + bias);
    assert_eq!(s2.round_trip_us(), (d_out + d_back) as i64);
}

#[test]
fn the_clock_filter_trusts_the_least_delayed_sample() {
    let offset = 40_000i64;
    let mut f = ClockFilter::new(8);
    // Symmetric base delay 2 ms; every other sample queued 5 ms outbound.
    let mut t = 1_000_000u64;
    for k in 0..16u64 {
        let q = if k % 2 == 1 { 5_000 } else { 0 };
        let t2 = (t as i64 + 2_000 + q + offset) as u64;
        let t3 = t2 + 100;
        let t4 = (t3 as i64 - offset + 2_000) as u64;
        f.push(Sample {
            t1_us: t,
            t2_us: t2,
            t3_us: t3,
            t4_us: t4,
        });
        t += 20_000;
    }
    let e = f.estimate().unwrap();
    assert_eq!(e.samples, 8);
    assert_eq!(
        e.offset_us, offset as f64,
        "the queued samples are not trusted"
    );
    assert_eq!(e.round_trip_us, 4_000.0);
    // Newest sample was queued outbound: the extra 5 ms shows on that side.
    assert_eq!(e.delay_out_us, 7_000.0);
    assert_eq!(e.delay_back_us, 2_000.0);
    assert_eq!(e.last_round_trip_us, 9_000.0);
    // Half the samples 2.5 ms off: jitter sqrt(4 * 2.5^2 / 7) ms.
    let expect = (4.0 * 2_500.0f64.powi(2) / 7.0).sqrt();
    assert!((e.jitter_us - expect).abs() < 1e-9, "{}", e.jitter_us);
    // A clock step between stamps (negative round trip) is dropped.
    f.push(Sample {
        t1_us: t,
        t2_us: t,
        t3_us: t,
        t4_us: t - 1,
    });
    assert_eq!(f.rejected(), 1);
}

#[test]
fn the_slave_site_measures_round_trip_and_offset_over_the_link() {
    let mut net = Net::pair();
    net.master_offset_us = 7_000_000;
    net.delay_to_slave_us = 30_000;
    net.delay_to_master_us = 10_000;
    net.run(500, true);
    let e = net.s.clock().expect("probes came back");
    // Simulated time advances in 1 ms steps: a datagram is received at the
    // first step at or after its arrival, so each stamp is exact here.
    assert_eq!(e.round_trip_us, 40_000.0);
    let bias = (10_000.0 - 30_000.0) / 2.0; // out = slave -> master
    assert_eq!(e.offset_us, 7_000_000.0 + bias);
    assert_eq!(e.delay_out_us, 20_000.0);
    assert_eq!(e.delay_back_us, 20_000.0);
    assert!(net.m.clock().is_none(), "the master site does not probe");
}

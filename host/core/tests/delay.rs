//! The artificial delay line releases every item exactly `T_d` after it
//! went in, in order, at any packet rate.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use slave_core::delay::DelayLine;

/// Push at the given times, poll at every microsecond, and return for each
/// item the time it came out.
fn release_times(delay_us: u64, push_at: &[u64]) -> Vec<(usize, u64)> {
    let mut line = DelayLine::new(delay_us);
    let end = push_at.last().copied().unwrap_or(0) + delay_us + 10;
    let mut next = 0;
    let mut out = Vec::new();
    for now in 0..=end {
        while next < push_at.len() && push_at[next] == now {
            line.push(now, next);
            next += 1;
        }
        while let Some(i) = line.pop_ready(now) {
            out.push((i, now));
        }
    }
    assert!(line.is_empty(), "items left in the line");
    out
}

#[test]
fn delay_is_exact_at_1_khz() {
    // The paper's delayed experiments: 75 ms one way, packets at 1 kHz.
    let push_at: Vec<u64> = (0..500).map(|k| 1_000 + k * 1_000).collect();
    let out = release_times(75_000, &push_at);
    assert_eq!(out.len(), push_at.len());
    for (i, t) in out {
        assert_eq!(t - push_at[i], 75_000, "item {i}");
    }
}

#[test]
fn delay_is_exact_at_irregular_rates_and_order_is_kept() {
    // Gaps from 0 us (bursts, several items at one instant) to 5 ms.
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut t = 0u64;
    let mut push_at = Vec::new();
    for _ in 0..2_000 {
        t += match rng.gen_range(0..4) {
            0 => 0,
            1 => rng.gen_range(1..50),
            _ => rng.gen_range(50..5_000),
        };
        push_at.push(t);
    }
    let delay = 12_345;
    let out = release_times(delay, &push_at);
    assert_eq!(out.len(), push_at.len());
    for (k, &(i, t)) in out.iter().enumerate() {
        assert_eq!(i, k, "released out of order");
        assert_eq!(t - push_at[i], delay, "item {i}");
    }
}

#[test]
fn an_item_is_held_until_its_due_time_and_not_a_microsecond_less() {
    let mut line = DelayLine::new(20_000);
    line.push(5_000, 'a');
    assert_eq!(line.next_due_us(), Some(25_000));
    assert_eq!(line.pop_ready(24_999), None);
    assert_eq!(line.pop_ready(25_000), Some('a'));
}

#[test]
fn zero_delay_passes_items_straight_through() {
    let mut line = DelayLine::new(0);
    for t in [0u64, 1, 1, 700, 1_000_000] {
        line.push(t, t);
        assert_eq!(line.pop_ready(t), Some(t));
        assert_eq!(line.pop_ready(t), None);
    }
}

#[test]
fn a_shorter_delay_never_overtakes_older_items() {
    let mut line = DelayLine::new(10_000);
    line.push(0, 1);
    line.set_delay_us(0);
    line.push(100, 2);
    assert_eq!(line.pop_ready(100), None, "item 2 must wait behind item 1");
    assert_eq!(line.pop_ready(10_000), Some(1));
    assert_eq!(line.pop_ready(10_000), Some(2));
}

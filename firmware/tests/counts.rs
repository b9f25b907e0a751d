//! Encoder count extension against a model of a 16-bit hardware counter
//! that wraps: the extended count equals the true joint count.

use firmware::board::Encoders;
use firmware::counts::{CountExtender16, ExtendedEncoders, RawCounters};

/// A quadrature counter in encoder mode: the low 16 bits of the true count.
fn hw(true_count: i64) -> u16 {
    true_count as u16
}

#[test]
fn extension_follows_a_joint_through_many_wraps_in_both_directions() {
    // Start off zero and near a wrap, so the first read is not special.
    let start = 65_530i64;
    let mut ext = CountExtender16::new(hw(start));
    let mut x = start;
    let mut wraps = 0i64;
    // Steps up to 32767 counts per read (the documented limit), varied.
    for k in 0..20_000i64 {
        let step = ((k * 7919) % 65_535) - 32_767;
        let before = x.div_euclid(65_536);
        x += step;
        wraps += (x.div_euclid(65_536) - before).abs();
        assert_eq!(ext.update(hw(x)) as i64, x - start, "read {k}");
    }
    assert!(wraps > 1000, "the model wrapped only {wraps} times");
}

#[test]
fn a_step_beyond_half_the_counter_aliases_backwards() {
    // The limit is real: 32768 counts between reads cannot be told from
    // -32768, and more reads as a backward step.
    let mut ext = CountExtender16::new(0);
    assert_eq!(ext.update(hw(32_767)), 32_767);
    let mut ext = CountExtender16::new(0);
    assert_eq!(ext.update(hw(40_000)), 40_000 - 65_536);
}

#[test]
fn extended_count_wraps_like_i32_instead_of_panicking() {
    let mut ext = CountExtender16::new(0);
    let mut x = 0i64;
    while x < i32::MAX as i64 {
        x += 30_000;
        ext.update(hw(x));
    }
    assert_eq!(ext.count(), x as i32);
}

struct Model {
    counts: [i64; 3],
}
impl RawCounters for &mut Model {
    fn raw(&mut self) -> [u16; 3] {
        self.counts.map(hw)
    }
}

#[test]
fn three_joints_count_from_home_with_their_mounting_signs() {
    let mut m = Model {
        counts: [100, 60_000, 65_535],
    };
    let home = m.counts;
    let mut moves = [[0i64; 3]; 50];
    for (k, mv) in moves.iter_mut().enumerate() {
        let k = k as i64;
        // Steps below 2^15 per read; joint 3 swings back and forth.
        *mv = [k * 9_000, -k * 11_000, (k % 7 - 3) * 5_000];
    }
    let invert = [false, true, false];
    let mut enc = ExtendedEncoders::new(&mut m, invert);
    for mv in moves {
        for j in 0..3 {
            enc.raw_mut().counts[j] = home[j] + mv[j];
        }
        let got = enc.read().unwrap();
        for j in 0..3 {
            let want = if invert[j] { -mv[j] } else { mv[j] };
            assert_eq!(got[j] as i64, want, "joint {j}");
        }
    }
}

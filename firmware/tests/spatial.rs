//! The 3-D proxy (`firmware::spatial`) against the f64 reference
//! (`spatial_reference`) over random hands, normals and points with 0-3
//! surfaces: proxy within 2 um, force within 5 mN. Then its physical
//! claims, on any input: the proxy is in free space, the force never
//! pushes the hand deeper into an object, a hand in free space feels
//! exactly nothing; and the corner, line and degenerate cases. Run with
//! `--nocapture` to see the worst deviations of the seeded sweep.

mod spatial_reference;

use firmware::spatial::{Contact, FreeSpace, Nm3, Surface, UnitNormal, REACH_NM};
use proptest::prelude::*;
use spatial_reference::{dot, norm, sub, Plane};

/// `Kp_m` = 4000 N/m in Q16 uN/nm.
const KP_4000_Q16: i32 = 4 << 16;

/// Q16 uN/nm of a stiffness in N/m (1 N/m = 1e-3 uN/nm).
fn kp_q16(n_per_m: f64) -> i32 {
    (n_per_m * 65.536).round() as i32
}

fn surface(raw: [i16; 3], p: [i32; 3]) -> Surface {
    Surface {
        normal: UnitNormal::from_q14(raw).expect("nonzero normal"),
        point: Nm3(p),
    }
}

fn mm(v: [f64; 3]) -> [i32; 3] {
    v.map(|c| (c * 1e6).round() as i32)
}

fn f64s(v: [i32; 3]) -> [f64; 3] {
    v.map(|c| c as f64)
}

/// A case the reference solves without any near-degenerate subset: normals
/// at least 5 deg from parallel or antiparallel, three of them at least
/// 0.1 from coplanar (`|n1 . (n2 x n3)|`); such free space is never empty.
fn well_posed(planes: &[Plane]) -> bool {
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let sin5 = 5f64.to_radians().sin();
    for i in 0..planes.len() {
        for j in i + 1..planes.len() {
            if norm(cross(planes[i].n, planes[j].n)) < sin5 {
                return false;
            }
        }
    }
    planes.len() < 3 || dot(planes[0].n, cross(planes[1].n, planes[2].n)).abs() >= 0.1
}

/// Fixed-point proxy and force against the reference: (position error nm,
/// force error uN, number of surfaces in contact), or `None` if the case
/// is not well posed.
fn deviation(
    normals: &[[i16; 3]],
    points: &[[i32; 3]],
    x_m: [i32; 3],
    kp: i32,
) -> Option<(f64, f64, usize)> {
    let planes: Vec<Plane> = normals
        .iter()
        .zip(points)
        .map(|(&n, &p)| Plane::from_q14(n, p))
        .collect();
    if normals.contains(&[0; 3]) || !well_posed(&planes) {
        return None;
    }
    let surfaces: Vec<Surface> = normals
        .iter()
        .zip(points)
        .map(|(&n, &p)| surface(n, p))
        .collect();
    let mut space = FreeSpace::new(&surfaces);
    let c = space.proxy(Nm3(x_m));
    assert_eq!(
        c.kept as usize,
        (1 << surfaces.len()) - 1,
        "well-posed free space is never empty"
    );
    for hint in 1..8 {
        let h = space.proxy_from(Nm3(x_m), hint);
        let moved = norm(sub(f64s(h.proxy.0), f64s(c.proxy.0)));
        assert!(
            moved <= 100.0,
            "hint {hint:#b} moves the proxy {moved} nm: {h:?} vs {c:?}"
        );
    }
    let want = spatial_reference::proxy(&planes, f64s(x_m)).expect("reference finds the proxy");
    let k = kp as f64 / 65536.0;
    let f_want = sub(want, f64s(x_m)).map(|s| k * s);
    if f_want.iter().any(|f| f.abs() >= 2.0e9) {
        return None; // beyond the force's i32 range (2147 N): scaled down
    }
    let f_got = f64s(c.force_un(kp));
    let dx = norm(sub(f64s(c.proxy.0), want));
    Some((dx, norm(sub(f_got, f_want)), c.active.count_ones() as usize))
}

/// Q14 normals, points (nm), hand (nm) and `Kp_m` (Q16 uN/nm).
type Scene = (Vec<[i16; 3]>, Vec<[i32; 3]>, [i32; 3], i32);

fn raw_normal() -> impl Strategy<Value = [i16; 3]> {
    prop::array::uniform3(-16384i16..=16384).prop_filter("nonzero", |n| *n != [0; 3])
}

/// A hand within the reach of the default device and up to three surfaces
/// through points within 40 mm of it (so most cases touch something).
fn scene() -> impl Strategy<Value = Scene> {
    let hand = prop::array::uniform3(-250_000_000i32..=250_000_000);
    (hand, 0usize..=3, 100.0f64..8000.0).prop_flat_map(|(x, n, kp)| {
        let near = prop::array::uniform3(-40_000_000i32..=40_000_000)
            .prop_map(move |o| [0, 1, 2].map(|i| x[i] + o[i]));
        (
            prop::collection::vec(raw_normal(), n),
            prop::collection::vec(near, n),
            Just(x),
            Just(kp_q16(kp)),
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    #[test]
    fn agrees_with_the_f64_reference((normals, points, x_m, kp) in scene()) {
        if let Some((dx, df, _)) = deviation(&normals, &points, x_m, kp) {
            prop_assert!(dx <= 2000.0, "proxy off by {dx} nm");
            prop_assert!(df <= 5000.0, "force off by {df} uN");
        }
    }

    /// The closest point of a convex set moves no farther than the hand
    /// (it is a projection): a hand moving 10 um in a tick never makes the
    /// proxy, and so the force, jump, even where the active set changes.
    #[test]
    fn the_proxy_never_moves_farther_than_the_hand(
        (normals, points, x_m, _kp) in scene(),
        dx in prop::array::uniform3(-10_000i32..=10_000),
    ) {
        let planes: Vec<Plane> = normals.iter().zip(&points).map(|(&n, &p)| Plane::from_q14(n, p)).collect();
        prop_assume!(well_posed(&planes));
        let surfaces: Vec<Surface> = normals.iter().zip(&points).map(|(&n, &p)| surface(n, p)).collect();
        let mut space = FreeSpace::new(&surfaces);
        let a = space.proxy(Nm3(x_m));
        let y = [0, 1, 2].map(|k| x_m[k] + dx[k]);
        let b = space.proxy_from(Nm3(y), a.active);
        let moved = norm(sub(f64s(b.proxy.0), f64s(a.proxy.0)));
        prop_assert!(moved <= norm(f64s(dx)) + 100.0, "hand {:?} nm, proxy {moved} nm", dx);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// Lines and vertex built when first needed, or some of them ahead,
    /// give exactly the proxy of the free space built at once.
    #[test]
    fn a_free_space_built_as_needed_gives_the_same_proxies(
        (normals, points, x_m, _kp) in scene(),
        ahead in 0usize..4,
        dx in prop::array::uniform3(-3_000_000i32..=3_000_000),
    ) {
        let surfaces: Vec<Surface> = normals.iter().zip(&points).map(|(&n, &p)| surface(n, p)).collect();
        let mut whole = FreeSpace::new(&surfaces);
        let mut lazy = FreeSpace::start(&surfaces);
        for _ in 0..ahead {
            lazy.build_one();
        }
        let y = Nm3([0, 1, 2].map(|k| x_m[k].saturating_add(dx[k])));
        let a = whole.proxy(Nm3(x_m));
        prop_assert_eq!(lazy.proxy(Nm3(x_m)), a);
        prop_assert_eq!(lazy.proxy_from(y, a.active), whole.proxy_from(y, a.active));
        prop_assert_eq!(lazy.proxy_within(y, 0b101, 0), whole.proxy_within(y, 0b101, 0));
        while lazy.build_one() {}
        prop_assert_eq!(lazy, whole);
    }
}

/// The same comparison over a seeded sweep, printing the worst deviations.
#[test]
fn seeded_sweep_worst_deviation() {
    let mut seed = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    let (mut worst_x, mut worst_f, mut by_contacts) = (0.0f64, 0.0f64, [0usize; 4]);
    for k in 0..80_000 {
        let n = k % 4;
        let x = [0; 3].map(|_| (next() % 500_000_001) as i32 - 250_000_000);
        let normals: Vec<[i16; 3]> = (0..n)
            .map(|_| [0; 3].map(|_| ((next() % 32769) as i32 - 16384) as i16))
            .collect();
        let points: Vec<[i32; 3]> = (0..n)
            .map(|_| [0, 1, 2].map(|i| x[i] + (next() % 80_000_001) as i32 - 40_000_000))
            .collect();
        if let Some((dx, df, contacts)) = deviation(&normals, &points, x, KP_4000_Q16) {
            worst_x = worst_x.max(dx);
            worst_f = worst_f.max(df);
            by_contacts[contacts] += 1;
        }
    }
    let cases: usize = by_contacts.iter().sum();
    println!(
        "spatial proxy vs f64 over {cases} cases (0/1/2/3 surfaces in contact: {by_contacts:?}): \
         worst proxy {worst_x:.1} nm, worst force {worst_f:.1} uN at 4000 N/m"
    );
    assert!(
        by_contacts.iter().all(|&n| n > 1000),
        "every active set is exercised"
    );
    assert!(worst_x <= 2000.0 && worst_f <= 5000.0);
}

/// Any normals (nonzero), any points and hands in reach, any stiffness.
fn any_scene() -> impl Strategy<Value = Scene> {
    let pos = || prop::array::uniform3(-REACH_NM..=REACH_NM);
    (0usize..=3).prop_flat_map(move |n| {
        (
            prop::collection::vec(
                prop::array::uniform3(any::<i16>()).prop_filter("nonzero", |v| *v != [0; 3]),
                n,
            ),
            prop::collection::vec(pos(), n),
            pos(),
            0i32..=(20 << 16),
        )
    })
}

fn plane_of(s: &Surface) -> Plane {
    Plane {
        n: s.normal.q30().map(|c| c as f64 / (1u64 << 30) as f64),
        p: f64s(s.point.0),
    }
}

/// The physical claims of one contact.
fn check_claims(
    surfaces: &[Surface],
    x_m: [i32; 3],
    kp: i32,
    c: &Contact,
) -> Result<(), TestCaseError> {
    let planes: Vec<Plane> = surfaces.iter().map(plane_of).collect();
    let x = f64s(x_m);
    let f = f64s(c.force_un(kp));
    for (i, p) in planes
        .iter()
        .enumerate()
        .filter(|(i, _)| c.kept & (1 << i) != 0)
    {
        let g = p.gap(f64s(c.proxy.0));
        prop_assert!(g >= -1000.0, "surface {i}: proxy {g} nm inside");
        if p.gap(x) < 0.0 {
            let push = surfaces[i].normal.dot(c.force_un(kp)) as f64;
            let exact = dot(p.n, f);
            let saturated = exact.abs() >= i32::MAX as f64;
            prop_assert!(
                saturated || (push - exact).abs() <= 1.0,
                "surface {i}: n . F {push} vs {exact}"
            );
            prop_assert!(
                push >= -(kp as f64 / 65536.0) * 1000.0,
                "surface {i}: force {push} uN into it"
            );
        }
    }
    if planes.iter().all(|p| p.gap(x) >= 0.0) {
        prop_assert_eq!(c.force_un(kp), [0; 3]);
        prop_assert_eq!(c.active, 0);
    }
    prop_assert!(c.kept < 1 << surfaces.len());
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    #[test]
    fn physical_claims_hold_on_any_input((normals, points, x_m, kp) in any_scene(), hint in 0u8..=255) {
        let surfaces: Vec<Surface> = normals.iter().zip(&points).map(|(&n, &p)| surface(n, p)).collect();
        let c = FreeSpace::new(&surfaces).proxy_from(Nm3(x_m), hint);
        check_claims(&surfaces, x_m, kp, &c)?;
    }

    #[test]
    fn no_panic_and_no_overflow_at_the_extremes(
        normals in prop::collection::vec(prop::array::uniform3(prop_oneof![Just(i16::MIN), Just(i16::MAX), Just(1i16), Just(-1i16), Just(0i16)]), 0..=4),
        points in prop::collection::vec(prop::array::uniform3(prop_oneof![Just(i32::MIN), Just(i32::MAX), Just(0)]), 4),
        x_m in prop::array::uniform3(prop_oneof![Just(i32::MIN), Just(i32::MAX), Just(0)]),
        kp in prop_oneof![Just(i32::MAX), Just(i32::MIN), Just(0)],
    ) {
        let surfaces: Vec<Surface> = normals
            .iter()
            .zip(&points)
            .filter_map(|(&n, &p)| Some(Surface { normal: UnitNormal::from_q14(n)?, point: Nm3(p) }))
            .collect();
        let c = FreeSpace::new(&surfaces).proxy(Nm3(x_m));
        let f = c.force_un(kp);
        prop_assert!(c.proxy.0.iter().all(|v| v.abs() <= 3 * REACH_NM));
        if kp >= 0 {
            // Along the step, axis by axis, however large (no wrap-around).
            prop_assert!((0..3).all(|k| f[k] as i64 * c.step.0[k] as i64 >= 0), "{f:?} vs {c:?}");
        }
    }
}

#[test]
fn a_hand_in_free_space_feels_exactly_nothing() {
    let wall = surface([-16384, 0, 0], mm([50.0, 0.0, 0.0]));
    let table = surface([0, 0, 16384], mm([0.0, 0.0, -20.0]));
    let mut space = FreeSpace::new(&[wall, table]);
    for x in [
        [49.999999, 3.0, -19.999999],
        [0.0, 0.0, 0.0],
        [50.0, -100.0, -20.0],
    ] {
        let c = space.proxy(Nm3(mm(x)));
        assert_eq!(c.force_un(KP_4000_Q16), [0; 3], "{x:?}");
        assert_eq!((c.active, c.proxy), (0, Nm3(mm(x))));
    }
    let c = FreeSpace::new(&[]).proxy(Nm3([1, 2, 3]));
    assert_eq!((c.proxy, c.active, c.kept), (Nm3([1, 2, 3]), 0, 0));
}

#[test]
fn the_one_dof_wall_is_the_paper_proxy() {
    // Normal -x through x_obj: x_proxy = min(x_m, x_obj), F = Kp (x_proxy - x_m).
    let x_obj = 30_000_000;
    let mut space = FreeSpace::new(&[surface([-16384, 0, 0], [x_obj, 0, 0])]);
    for x in [-5_000_000, 29_999_999, 30_000_000, 30_000_001, 40_000_000] {
        let c = space.proxy(Nm3([x, 7, -7]));
        assert_eq!(c.proxy, Nm3([x.min(x_obj), 7, -7]));
        assert_eq!(c.force_un(KP_4000_Q16), [4 * (x.min(x_obj) - x), 0, 0]);
        assert_eq!(c.touches(0), x > x_obj);
    }
}

#[test]
fn a_table_and_a_wall_meet_in_a_line() {
    let table = surface([0, 0, 16384], [0; 3]);
    let wall = surface([-16384, 0, 0], mm([50.0, 0.0, 0.0]));
    let c = FreeSpace::new(&[table, wall]).proxy(Nm3(mm([55.0, 20.0, -5.0])));
    assert_eq!(c.proxy, Nm3(mm([50.0, 20.0, 0.0])));
    assert_eq!(c.force_un(KP_4000_Q16), [-20_000_000, 0, 20_000_000]);
    assert_eq!(c.active, 0b11);
    // A tilted wall (30 deg from x toward z) and a table: the point on the line nearest the hand.
    let n = [-(0.866_025_4 * 16384.0) as i16, 0, -(0.5 * 16384.0) as i16];
    let tilted = surface(n, mm([50.0, 0.0, 0.0]));
    let x = [58.0, -3.0, -2.0];
    let c = FreeSpace::new(&[table, tilted]).proxy(Nm3(mm(x)));
    let want =
        spatial_reference::proxy(&[plane_of(&table), plane_of(&tilted)], f64s(mm(x))).unwrap();
    assert!(
        norm(sub(f64s(c.proxy.0), want)) < 50.0,
        "{:?} vs {want:?}",
        c.proxy
    );
    assert_eq!(c.active, 0b11);
}

#[test]
fn a_corner_vertex_is_found() {
    let corner = [
        surface([0, 0, 16384], mm([0.0, 0.0, -10.0])),
        surface([-16384, 0, 0], mm([60.0, 0.0, 0.0])),
        surface([0, -16384, 0], mm([0.0, 40.0, 0.0])),
    ];
    let c = FreeSpace::new(&corner).proxy(Nm3(mm([63.0, 45.0, -12.0])));
    assert_eq!((c.proxy, c.active), (Nm3(mm([60.0, 40.0, -10.0])), 0b111));
    assert_eq!(
        c.force_un(KP_4000_Q16),
        [-12_000_000, -20_000_000, 8_000_000]
    );
    // Tilted: a table and two walls leaning 20 and 35 deg, all through V;
    // a hand pushed from V against all three normals has V as its proxy.
    let tilt = |a: f64, b: f64| {
        [a.cos() * b.cos(), a.sin() * b.cos(), b.sin()].map(|c| (c * 16384.0).round() as i16)
    };
    let v = mm([60.0, 40.0, -10.0]);
    let tilted = [
        surface([0, 0, 16384], v),
        surface(tilt(180f64.to_radians(), 20f64.to_radians()), v),
        surface(tilt(-100f64.to_radians(), 35f64.to_radians()), v),
    ];
    let planes: Vec<Plane> = tilted.iter().map(plane_of).collect();
    let push = [0, 1, 2].map(|k| planes.iter().map(|p| p.n[k]).sum::<f64>() * 5e6);
    let x = [0, 1, 2].map(|k| v[k] - push[k].round() as i32);
    let c = FreeSpace::new(&tilted).proxy(Nm3(x));
    assert!(
        norm(sub(f64s(c.proxy.0), f64s(v))) < 10.0,
        "{:?} vs {v:?}",
        c.proxy
    );
    assert_eq!(c.active, 0b111);
    let want = spatial_reference::proxy(&planes, f64s(x)).unwrap();
    assert!(
        norm(sub(want, f64s(v))) < 1.0,
        "the reference agrees: {want:?}"
    );
}

#[test]
fn the_same_plane_twice_acts_as_one() {
    let wall = surface([-16384, 0, 0], mm([50.0, 0.0, 0.0]));
    let copy = surface([-32767, 0, 0], mm([50.0, 10.0, 10.0]));
    let x = Nm3(mm([53.0, 1.0, 2.0]));
    let one = FreeSpace::new(&[wall]).proxy(x);
    let two = FreeSpace::new(&[wall, copy]).proxy(x);
    assert_eq!((two.proxy, two.kept), (one.proxy, 0b11));
    // Nearly parallel (0.1 deg) and crossing in the workspace: still in free space of both.
    let skew = surface([-16384, 29, 0], mm([50.0, 0.0, 0.0]));
    for y in [-30.0, -1.0, 0.0, 1.0, 30.0] {
        let x = mm([55.0, y, 0.0]);
        let c = FreeSpace::new(&[wall, skew]).proxy(Nm3(x));
        check_claims(&[wall, skew], x, KP_4000_Q16, &c).unwrap();
    }
}

#[test]
fn a_near_copy_of_a_wall_is_left_out_before_the_table() {
    // Two estimates of one wall, 0.1 deg apart, crossing at y = 0 (slots 0
    // and 1), and a table (slot 2): pressed down and into the wall at the
    // crossing, the line of the two walls is ignored, and the surface left
    // out must be a wall, not the table.
    let wall = surface([-16384, 0, 0], mm([50.0, 0.0, 0.0]));
    let copy = surface([-16384, 29, 0], mm([50.0, 0.0, 0.0]));
    let table = surface([0, 0, 16384], [0; 3]);
    let all = [wall, copy, table];
    let mut fallbacks = 0;
    for y in [-0.01, 0.0, 0.01] {
        let x = mm([60.0, y, -10.0]);
        let c = FreeSpace::new(&all).proxy(Nm3(x));
        assert_ne!(c.kept & 0b100, 0, "the table is kept: {c:?}");
        fallbacks += (c.kept != 0b111) as usize;
        let planes: Vec<Plane> = all.iter().map(plane_of).collect();
        for (i, p) in planes.iter().enumerate() {
            let g = p.gap(f64s(c.proxy.0));
            assert!(g > -1000.0, "y {y}: surface {i} entered by {g} nm: {c:?}");
        }
        let want = spatial_reference::proxy(&planes, f64s(x)).unwrap();
        let off = norm(sub(f64s(c.proxy.0), want));
        // Off by at most 2^-8 of the 10 mm depth (the proxy's module doc).
        assert!(off < 10e6 / 256.0, "y {y}: {off} nm from the exact proxy");
    }
    assert!(fallbacks > 0, "one of the hands needs the ignored line");
}

#[test]
fn an_empty_slot_keeps_the_first_wall() {
    // Walls facing away from each other with no gap: x <= 40 mm and x >= 50 mm.
    let a = surface([-16384, 0, 0], mm([40.0, 0.0, 0.0]));
    let b = surface([16384, 0, 0], mm([50.0, 0.0, 0.0]));
    let c = FreeSpace::new(&[a, b]).proxy(Nm3(mm([45.0, 0.0, 0.0])));
    assert_eq!(
        (c.kept, c.proxy, c.active),
        (0b01, Nm3(mm([40.0, 0.0, 0.0])), 0b01)
    );
    // A slot that is open: a hand pushed past one wall meets that one.
    let b = surface([16384, 0, 0], mm([30.0, 0.0, 0.0]));
    let c = FreeSpace::new(&[a, b]).proxy(Nm3(mm([28.0, 0.0, 0.0])));
    assert_eq!(
        (c.kept, c.proxy, c.active),
        (0b11, Nm3(mm([30.0, 0.0, 0.0])), 0b10)
    );
}

#[test]
fn three_normals_in_one_plane_make_a_prism() {
    // Three vertical walls around a triangle (normals in the x-y plane, pointing in).
    let walls = [
        surface([16384, 0, 0], mm([0.0, 0.0, 0.0])),
        surface([-8192, 14189, 0], mm([40.0, 0.0, 0.0])),
        surface([-8192, -14189, 0], mm([40.0, 0.0, 0.0])),
    ];
    let mut space = FreeSpace::new(&walls);
    for x in [
        [-5.0, 0.0, 9.0],
        [50.0, 0.0, -3.0],
        [10.0, 10.0, 0.0],
        [20.0, -40.0, 100.0],
    ] {
        let c = space.proxy(Nm3(mm(x)));
        assert_eq!(c.kept, 0b111, "{x:?}");
        check_claims(&walls, mm(x), KP_4000_Q16, &c).unwrap();
        let want = spatial_reference::proxy(&walls.map(|w| plane_of(&w)), f64s(mm(x))).unwrap();
        assert!(
            norm(sub(f64s(c.proxy.0), want)) < 50.0,
            "{x:?}: {:?} vs {want:?}",
            c.proxy
        );
        assert_eq!(c.proxy.0[2], mm(x)[2], "the prism is vertical");
    }
    // The triangle turned inside out is empty: the third wall is left out.
    let inverted = [
        walls[0],
        walls[1],
        surface([8192, 14189, 0], mm([40.0, 0.0, 0.0])),
    ];
    let c = FreeSpace::new(&inverted).proxy(Nm3(mm([20.0, 30.0, 0.0])));
    check_claims(&inverted, mm([20.0, 30.0, 0.0]), KP_4000_Q16, &c).unwrap();
}

#[test]
fn moving_a_surface_moves_its_contact() {
    let mut space = FreeSpace::new(&[surface([-16384, 0, 0], mm([50.0, 0.0, 0.0]))]);
    let x = Nm3(mm([52.0, 0.0, 0.0]));
    assert_eq!(space.proxy(x).force_un(KP_4000_Q16)[0], -8_000_000);
    // Normal -x: the plane x = 51 mm is n . x = -51 mm.
    space.set_offset(0, -51_000_000);
    assert_eq!(space.proxy(x).force_un(KP_4000_Q16)[0], -4_000_000);
    space.set_offset(2, 0);
    assert_eq!(space.len(), 1);
}

#[test]
fn a_corner_moved_in_place_is_the_corner_built_there() {
    let normals = [[-14189, 0, 8192], [0, 16384, 0], [0, -11585, 11585]];
    let built_at = |p: [[f64; 3]; 3]| {
        let s: Vec<Surface> = (0..3).map(|k| surface(normals[k], mm(p[k]))).collect();
        FreeSpace::new(&s)
    };
    let mut moved = built_at([[0.0; 3]; 3]);
    let there = [[40.0, 0.0, 3.0], [0.0, -12.0, 0.0], [0.0, 5.0, -20.0]];
    let mut want = built_at(there);
    for (k, p) in there.iter().enumerate() {
        let n = UnitNormal::from_q14(normals[k]).unwrap().q30();
        let offset: f64 = (0..3)
            .map(|i| n[i] as f64 / (1u64 << 30) as f64 * p[i] * 1e6)
            .sum();
        moved.set_offset(k, offset.round() as i32);
    }
    for x in [
        [45.0, -15.0, -25.0],
        [38.0, -11.0, 2.0],
        [10.0, 20.0, -30.0],
    ] {
        let (a, b) = (moved.proxy(Nm3(mm(x))), want.proxy(Nm3(mm(x))));
        assert_eq!(a.active, b.active, "{x:?}");
        let off = (0..3).map(|i| (a.proxy.0[i] - b.proxy.0[i]).abs()).max();
        assert!(off <= Some(2), "{x:?}: {a:?} vs {b:?}");
    }
    // The first hand is in the wedge of the first two: a line contact.
    assert_eq!(moved.proxy(Nm3(mm([45.0, -15.0, -25.0]))).active, 0b011);
}

//! Periodic wrap-around: a sphere crossing a periodic side reappears on the other with its
//! velocity unchanged, and a collision through the periodic boundary is the same collision
//! as in the middle of the box.

use sionne_kernel::{Params, Real, Serial, Sphere};
use sionne_tests::{hooke, params, small_arena};

const R: Real = 0.04;
const RHO: Real = 500.0;
/// Box edge: 0.6 m is six neighbour cells of 2·R + skin = 0.09 m (three are needed).
const L: Real = 0.6;

/// A box `[0, L]³` periodic in x only, no gravity, no walls, skin 0.01 m.
fn periodic_x(dt: Real, gamma_n: Real) -> Params {
    let mut p = params(hooke(6283.0, 2513.0, gamma_n, 0.5 * gamma_n, 0.5), dt, L);
    p.domain.periodic = [true, false, false];
    p
}

#[test]
fn a_sphere_crossing_the_periodic_side_reappears_at_the_low_side() {
    let dt: Real = 1e-3;
    let v: [Real; 3] = [1.0, 0.0, 0.0];
    let p = periodic_x(dt, 0.0);
    let (lo, hi, skin) = (p.domain.lo[0], p.domain.hi[0], p.skin);
    let mut arena = small_arena(1);
    let mut world = arena.world().unwrap();
    let x0: [Real; 3] = [0.3, 0.3, 0.3];
    world
        .spawn(Sphere {
            velocity: v,
            ..Sphere::at_rest(x0, R, RHO)
        })
        .unwrap();

    // 1 mm a step: the list is rebuilt every few steps; 1400 steps (1.4 m from x = 0.3)
    // cross the high side twice.
    let steps = 1400;
    let (mut rebuilds, mut wraps) = (0, 0);
    let mut last_x = x0[0];
    for _ in 0..steps {
        let s = world.step(&p, &Serial).unwrap();
        let x = world.position(0).unwrap();
        let step = world.step_count();
        assert_eq!(
            world.velocity(0).unwrap(),
            v,
            "step {step}: velocity changed"
        );
        assert_eq!([x[1], x[2]], [x0[1], x0[2]], "step {step}: left the x line");
        // Within a skin of the box always (the lists are rebuilt before half a skin).
        assert!(
            x[0] >= lo - skin && x[0] < hi + skin,
            "step {step}: x = {} beyond the skin",
            x[0]
        );
        if s.rebuilt {
            rebuilds += 1;
            // Wrapped into [lo, hi) by the rebuild at the start of the step, then drifted.
            let before = x[0] - v[0] * dt;
            assert!(
                before >= lo - 1e-6 && before < hi + 1e-6,
                "step {step}: x = {} was not wrapped by the rebuild",
                x[0]
            );
        }
        if x[0] < last_x {
            // The only way back is the wrap, at a rebuild, to the low side.
            wraps += 1;
            assert!(s.rebuilt, "step {step}: wrapped without a rebuild");
            assert!(
                last_x >= hi - skin && x[0] < lo + skin,
                "step {step}: jumped from {last_x} to {} (not a wrap)",
                x[0]
            );
        }
        last_x = x[0];
    }
    assert_eq!(wraps, 2, "crossed the box {wraps} times");
    assert!(rebuilds > 100, "only {rebuilds} rebuilds");

    // The unwrapped track is the straight line (f32: ~1e-7 m rounding a step).
    let unwrapped = f64::from(world.position(0).unwrap()[0]) + f64::from(wraps) * f64::from(L);
    let expected = f64::from(x0[0]) + f64::from(v[0]) * world.time();
    assert!(
        (unwrapped - expected).abs() < 1e-4,
        "unwrapped x {unwrapped}, straight line {expected}"
    );

    // A rebuild on its own puts the sphere strictly inside [lo, hi).
    for _ in 0..450 {
        world.step(&p, &Serial).unwrap();
        world.rebuild_neighbours(&p, &Serial).unwrap();
        let x = world.position(0).unwrap()[0];
        assert!(
            (lo..hi).contains(&x),
            "after a rebuild x = {x} not in [{lo}, {hi})"
        );
    }
}

/// Closing speed of each sphere, m/s: the peak overlap is 2u·sqrt(m_c/kₙ) ≈ 13 mm
/// (0.33 R), large against the f32 rounding of the positions.
const U: f64 = 2.0;
/// Initial gap, m: contact starts after 100.5 steps of 1e-4 s at 2U. Mid-step on purpose:
/// were the first touch due exactly at a step, the last bit of the positions would decide
/// whether it is seen one step earlier or later, and that moves the restitution by
/// ~ζ·ω·dt ≈ 1e-3 (the first-order dashpot error), which is not what this test is about.
const GAP: f64 = 0.0402;

/// Two equal spheres meeting head on at ±`U` with the contact point at `c` (m, wrapped into
/// the box), starting `GAP` apart; returns the velocities (x) after the collision and the
/// largest |v₀ + v₁| seen (equal masses: twice the centre-of-mass velocity).
fn collide(c: f64) -> ([f64; 2], f64) {
    let dt: Real = 1e-4;
    let p = periodic_x(dt, 20.0);
    let mut arena = small_arena(2);
    let mut world = arena.world().unwrap();
    let len = f64::from(L);
    let wrap = |x: f64| x.rem_euclid(len) as Real;
    let r = f64::from(R);
    for (x, v) in [(c - r - 0.5 * GAP, U), (c + r + 0.5 * GAP, -U)] {
        world
            .spawn(Sphere {
                velocity: [v as Real, 0.0, 0.0],
                ..Sphere::at_rest([wrap(x), 0.3, 0.3], R, RHO)
            })
            .unwrap();
    }
    // Close the gap (GAP / 2U), the contact (~10 ms), then separate a little.
    let steps = ((GAP / (2.0 * U) + 0.02) / f64::from(dt)) as usize;
    let mut touched = false;
    let mut drift: f64 = 0.0;
    for _ in 0..steps {
        let s = world.step(&p, &Serial).unwrap();
        touched |= s.contacts > 0;
        let v0 = f64::from(world.velocity(0).unwrap()[0]);
        let v1 = f64::from(world.velocity(1).unwrap()[0]);
        drift = drift.max((v0 + v1).abs());
    }
    assert!(touched, "c = {c}: no contact");
    assert_eq!(
        world.last_stats().contacts,
        0,
        "c = {c}: still in contact at the end"
    );
    let v = [0, 1].map(|i| f64::from(world.velocity(i).unwrap()[0]));
    assert!(v[0] < 0.0 && v[1] > 0.0, "c = {c}: not bounced back: {v:?}");
    (v, drift)
}

#[test]
fn a_collision_through_the_periodic_side_matches_one_in_the_middle() {
    let (middle, drift) = collide(0.3);
    // γn = 20 1/s: ζ ≈ 0.033, e ≈ 0.90.
    for v in middle {
        assert!(
            (0.85 * U..0.95 * U).contains(&v.abs()),
            "middle: rebound speed {v}"
        );
    }
    // Equal and opposite forces on equal masses: the momentum stays zero (it is exactly
    // zero here; the bound allows for rounding).
    assert!(drift <= 1e-6 * U, "middle: momentum drift {drift:e}");

    // The tolerance is the f32 rounding of the positions, not the boundary. Each step adds
    // v·dt ≈ 2e-4 m to positions whose spacing of representable numbers is 1.5e-8 m near
    // x = 0.24, 3e-8 m near 0.3–0.5 and 6e-8 m near 0.5–0.6, and the overlap is the
    // difference of two such positions: over the ~100 contact steps its round-off (the
    // same sign for many steps while v changes slowly) reaches ~1e-6 m of a 13 mm peak,
    // so the rebound of one collision differs from the same collision placed elsewhere
    // by ~1e-5 relative. Measured with these numbers: up to 1.9e-5 between two interior
    // placements (c = 0.3 vs 0.2) and the same between the middle and the boundary;
    // 5e-5 bounds that. In the f64 build the same comparisons agree to 5e-14.
    let tol = if std::mem::size_of::<Real>() == 8 {
        1e-12
    } else {
        5e-5
    };
    // Contact points: the boundary itself (the pair straddles it throughout), just past it
    // (sphere 0 crosses the high side during the approach), R − 1 mm past it (sphere 0's
    // centre is on the high side at first touch and crosses while in contact), 5 cm before
    // it (sphere 1 crosses the low side, going −x, during the approach), and, as a control
    // of the rounding spread, another interior placement.
    for c in [0.0, 0.05, f64::from(R) - 0.001, f64::from(L) - 0.05, 0.2] {
        let (v, drift) = collide(c);
        for k in 0..2 {
            let rel = (v[k] - middle[k]).abs() / middle[k].abs();
            assert!(
                rel <= tol,
                "c = {c}: sphere {k} leaves at {}, in the middle at {} ({rel:e})",
                v[k],
                middle[k]
            );
        }
        assert!(drift <= 1e-6 * U, "c = {c}: momentum drift {drift:e}");
    }
}

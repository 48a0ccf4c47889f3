//! The determinism contract: same inputs, same bits — on rerun, for any thread count, and
//! against a golden hash pinned for this build's precision.

use sionne_host::run::{run, Length, RunOptions, Summary};
use sionne_host::scene;

fn run_bed(threads: usize, steps: u64) -> Summary {
    run_scene(scene::load("bed-small").expect("preset"), threads, steps)
}

fn run_scene(scene: scene::Scene, threads: usize, steps: u64) -> Summary {
    let opts = RunOptions {
        length: Some(Length::Steps(steps)),
        threads,
        trace: None,
        trace_every: 1,
        progress: false,
        force_chains: None,
    };
    let s = run(&scene, &opts).expect("run");
    assert!(s.error.is_none(), "{:?}", s.error);
    s
}

#[test]
fn rerun_gives_the_same_bits() {
    assert_eq!(run_bed(1, 4000).state_hash, run_bed(1, 4000).state_hash);
}

#[test]
fn one_two_and_three_threads_give_the_same_bits() {
    let one = run_bed(1, 4000);
    assert!(
        one.contacts > 300,
        "the bed must be in contact ({})",
        one.contacts
    );
    for threads in [2, 3] {
        let many = run_bed(threads, 4000);
        assert_eq!(one.state_hash, many.state_hash, "{threads} threads");
        assert_eq!(
            one.ke_translational_j.to_bits(),
            many.ke_translational_j.to_bits()
        );
    }
}

/// The golden hash of `bed-small` after 4000 steps. It changes when the physics or the
/// iteration order changes: update it deliberately, with the reason in the commit.
#[test]
fn golden_hash() {
    let expected = if sionne_host::run::precision() == "f64" {
        "96f1c9ea8e205b7d"
    } else {
        "1ca87d568f313899"
    };
    assert_eq!(run_bed(1, 4000).state_hash, expected);
}

#[test]
fn bonds_keep_the_same_bits_for_one_two_and_three_threads() {
    let mut scene = scene::load("bed-small").expect("preset");
    scene.bond = Some(scene::BondSpec {
        modulus: None,
        stiffness_ratio: None,
        radius_multiplier: 1.0,
        moment_factor: 1.0,
        tensile_strength: 2e3,
        cohesion: 2e3,
        friction_angle_deg: 0.0,
        reform: scene::BondReform::AfterSeparation,
        walls: true,
    });
    let one = run_scene(scene.clone(), 1, 4000);
    assert!(one.bonds > 100, "the bed must bond ({} bonds)", one.bonds);
    assert!(one.bonds_broken > 0, "some bonds must break on impact");
    for threads in [2, 3] {
        let many = run_scene(scene.clone(), threads, 4000);
        assert_eq!(one.state_hash, many.state_hash, "{threads} threads");
        assert_eq!(
            (one.bonds, one.bonds_broken, one.bonds_formed),
            (many.bonds, many.bonds_broken, many.bonds_formed)
        );
    }
}

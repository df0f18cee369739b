//! The physics holds what the paper lifts: a scripted grasp (every joint to 80 % of its
//! maximum for steps 1–750, open after) on each training object at its nominal spot, with
//! the base trajectory of docs/method.md §6.6, keeps the object off the floor through the whole
//! hold window (steps 551–650), and the object is back on the floor, untouched, after opening.
use myogrip_world::bench::pickup;
use myogrip_world::physics::{self, HandWorld, WorldConfig};
use myogrip_world::schedule::HOLD_STEPS;
use myogrip_world::world::World;

fn hold(name: &str) {
    let objects = physics::objects::builtin();
    let spec = objects.get(name).expect("training object in objects.toml");
    let mut world = HandWorld::new(&WorldConfig::default(), Some(spec), 0);
    let start_h = world.sensors().object_height_m.expect("an object");
    assert!(
        world.sensors().object_on_floor,
        "{name} starts on the floor"
    );
    let mut on_floor_in_window = Vec::new();
    let out = pickup::pickup(&mut world, |step, s| {
        if HOLD_STEPS.contains(&step) && s.object_on_floor {
            on_floor_in_window.push(step);
        }
    });
    assert!(
        out.held && on_floor_in_window.is_empty(),
        "{name} touched the floor at steps {on_floor_in_window:?}"
    );
    // Lifted with the hand, not merely tipped: most of the 0.10 m rise.
    assert!(
        out.min_hold_height_m > start_h + 0.07,
        "{name}: lowest centre in the hold window {} m, start {} m",
        out.min_hold_height_m,
        start_h
    );
    assert!(out.released, "{name} not released: {:?}", out.last);
    let sum: f32 = out.last.joint_angles_deg.iter().sum();
    assert!(sum < 360.0, "{name}: the hand did not open (sum {sum}°)");
}

#[test]
fn closed_hand_holds_cuboid0_through_the_lift() {
    hold("Cuboid0");
}

#[test]
fn closed_hand_holds_sphere2_through_the_lift() {
    hold("Sphere2");
}

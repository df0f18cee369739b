//! The same hand as MuJoCo MJCF, written from [`HandModel::paper`] and [`WorldConfig`]
//! (one source of truth with the rapier world).
//!
//! What maps to what:
//! - body tree: `hand` (the base, a `slide` joint along +Y driven by a stiff `position`
//!   actuator along the trajectory of docs/method.md §6.6; rapier moves the floor instead, in the
//!   hand's frame, which is the same relative motion), then one body per segment
//!   with the rest pose relative to its parent; palm segments carry no joint.
//! - joints: `hinge`s named as in `shared::joints`, axis in the child frame, `range` from
//!   the joint table, `damping` = `WorldConfig::joint_damping_nms`.
//! - motors, Eq. 20: one `general` actuator per joint with `ctrl` = the target angle (rad):
//!   force = kv·(c·(ctrl − q) − q̇) with c = `WorldConfig::motor_velocity_command(1.0)`
//!   (ωv scaled for the joint damping), i.e. gain kv·c, bias [0, −kv·c, −kv] (kv =
//!   `WorldConfig::motor_velocity_factor`, rapier's force-based velocity motor), clamped to
//!   ±`motor_torque_cap_nm`: the same velocity servo on Eq. 20's target velocity.
//! - contacts: hand geoms touch the floor and the object, never each other
//!   (contype/conaffinity), as the rapier collision groups do. Friction per geom as in
//!   rapier (MuJoCo combines by max, rapier by average: equal when both sides agree).
//! - `timestep` = one control step, gravity −9.81 along Y, `implicitfast` integrator.
//! - `<custom>` numerics carry the scripted pickup of [`super::pickup`] (grasp targets,
//!   step counts, lift) so `bench/mujoco_episode.py` replays exactly that script.
use std::fmt::Write;

use myogrip_shared::joints::JOINTS;
use rapier3d::math::{Pose, Vector};

use super::pickup;
use crate::physics::WorldConfig;
use crate::physics::hand::{HandModel, Parent, Segment, limits_rad};
use crate::physics::objects::{ObjectSpec, Shape};
use crate::schedule::{EPISODE_STEPS, GRASP_END_STEP, LIFT_M};
use crate::world::CONTROL_STEP_S;

/// The base servo (N/m and N·s/m): ~60 rad/s for the 0.52 kg hand, critically damped.
pub const BASE_KP: f32 = 2000.0;
pub const BASE_KV: f32 = 70.0;

/// The MJCF text of the hand over the floor, with `object` (at `position_index`) as a free
/// body when given.
pub fn export(cfg: &WorldConfig, object: Option<(&ObjectSpec, u32)>) -> String {
    let model = HandModel::paper();
    let mut x = String::new();
    let w = &mut x;
    line(w, 0, "<mujoco model=\"myogrip-hand\">");
    line(
        w,
        1,
        "<!-- Written by `myogrip export-mjcf` from host/world/src/physics/hand.rs; see bench::mjcf. -->",
    );
    line(w, 1, "<compiler angle=\"radian\" autolimits=\"true\"/>");
    line(
        w,
        1,
        &format!(
            "<option timestep=\"{}\" gravity=\"0 -9.81 0\" integrator=\"implicitfast\"/>",
            f(CONTROL_STEP_S)
        ),
    );
    // The scripted pickup of `super::episode`, for replaying it elsewhere (bench/).
    line(w, 1, "<custom>");
    let grasp: Vec<String> = pickup::grasp_targets_centideg()
        .iter()
        .map(|c| f((f32::from(*c) / 100.0).to_radians()))
        .collect();
    line(
        w,
        2,
        &format!(
            "<numeric name=\"pickup_grasp_targets_rad\" data=\"{}\"/>",
            grasp.join(" ")
        ),
    );
    line(
        w,
        2,
        &format!(
            "<numeric name=\"pickup_steps\" data=\"{} {}\"/>",
            EPISODE_STEPS, GRASP_END_STEP
        ),
    );
    line(
        w,
        2,
        &format!("<numeric name=\"pickup_lift_m\" data=\"{}\"/>", f(LIFT_M)),
    );
    line(w, 1, "</custom>");
    line(w, 1, "<worldbody>");
    if cfg.floor {
        line(
            w,
            2,
            &format!(
                "<geom name=\"floor\" type=\"plane\" size=\"0.5 0.5 0.01\" zaxis=\"0 1 0\" \
                 contype=\"0\" conaffinity=\"1\" friction=\"{} 0.005 0.0001\"/>",
                f(cfg.floor_friction)
            ),
        );
    }
    line(
        w,
        2,
        &format!("<body name=\"hand\" pos=\"0 {} 0\">", f(cfg.start_height_m)),
    );
    line(
        w,
        3,
        "<joint name=\"base\" type=\"slide\" axis=\"0 1 0\" range=\"-0.05 0.2\"/>",
    );
    write_children(w, &model, None, 3, cfg);
    line(w, 2, "</body>");
    if let Some((spec, index)) = object {
        write_object(w, spec, index);
    }
    line(w, 1, "</worldbody>");
    line(w, 1, "<actuator>");
    line(
        w,
        2,
        &format!(
            "<position name=\"base\" joint=\"base\" kp=\"{}\" kv=\"{}\"/>",
            f(BASE_KP),
            f(BASE_KV)
        ),
    );
    for (j, joint) in JOINTS.iter().enumerate() {
        let [lo, hi] = limits_rad(j);
        let kv = cfg.motor_velocity_factor;
        let kp = kv * cfg.motor_velocity_command(1.0);
        line(
            w,
            2,
            &format!(
                "<general name=\"{n}\" joint=\"{n}\" ctrlrange=\"{} {}\" \
                 forcerange=\"{} {}\" gainprm=\"{}\" biastype=\"affine\" biasprm=\"0 {} {}\"/>",
                f(lo),
                f(hi),
                f(-cfg.motor_torque_cap_nm),
                f(cfg.motor_torque_cap_nm),
                f(kp),
                f(-kp),
                f(-kv),
                n = joint.name
            ),
        );
    }
    line(w, 1, "</actuator>");
    line(w, 0, "</mujoco>");
    x
}

fn write_children(
    w: &mut String,
    model: &HandModel,
    parent: Option<usize>,
    depth: usize,
    cfg: &WorldConfig,
) {
    for (i, s) in model.segments.iter().enumerate() {
        let is_child = match (s.parent, parent) {
            (Parent::Base, None) => true,
            (Parent::Segment(p), Some(q)) => p == q,
            _ => false,
        };
        if is_child {
            write_segment(w, model, i, s, depth, cfg);
        }
    }
}

fn write_segment(
    w: &mut String,
    model: &HandModel,
    i: usize,
    s: &Segment,
    depth: usize,
    cfg: &WorldConfig,
) {
    let rel = s.rest_in_parent(model);
    line(
        w,
        depth,
        &format!("<body name=\"{}\" {}>", s.name, pose_attrs(&rel)),
    );
    if let Some(j) = s.joint {
        let axis = s.rest.rotation.inverse() * j.axis;
        let [lo, hi] = limits_rad(j.index);
        line(
            w,
            depth + 1,
            &format!(
                "<joint name=\"{}\" type=\"hinge\" axis=\"{}\" range=\"{} {}\" damping=\"{}\"/>",
                JOINTS[j.index].name,
                vec3(axis),
                f(lo),
                f(hi),
                f(cfg.joint_damping_nms)
            ),
        );
    }
    line(
        w,
        depth + 1,
        &format!(
            "<geom name=\"{}\" type=\"capsule\" fromto=\"0 0 0 {} 0 0\" size=\"{}\" \
             mass=\"{}\" contype=\"1\" conaffinity=\"0\" friction=\"{} 0.005 0.0001\"/>",
            s.name,
            f(s.length_m),
            f(s.radius_m),
            f(s.mass_kg),
            f(cfg.hand_friction)
        ),
    );
    if let Some(t) = s.touch {
        line(
            w,
            depth + 1,
            &format!(
                "<site name=\"tip_{}\" pos=\"{}\" size=\"0.002\"/>",
                myogrip_shared::joints::TOUCH_NAMES[t],
                vec3(s.tip_local())
            ),
        );
    }
    write_children(w, model, Some(i), depth + 1, cfg);
    line(w, depth, "</body>");
}

fn write_object(w: &mut String, spec: &ObjectSpec, index: u32) {
    let placement = spec.placement(index);
    let (ty, size, lowest) = match spec.shape {
        Shape::Cuboid { size_m } => {
            let half = Vector::from(size_m) / 2.0;
            let lowest = corner_lowest(half, &placement.rotation);
            ("box", vec3(half), lowest)
        }
        Shape::Sphere { diameter_m } => ("sphere", f(diameter_m / 2.0), -diameter_m / 2.0),
        Shape::Capsule {
            length_m,
            diameter_m,
        } => {
            let r = diameter_m / 2.0;
            let half = (length_m - diameter_m) / 2.0;
            let axis = placement.rotation * Vector::Y;
            // MuJoCo capsules run along z: turn y onto z first.
            (
                "capsule",
                format!("{} {}", f(r), f(half)),
                -(axis.y.abs() * half + r),
            )
        }
    };
    let mut rot = placement.rotation;
    if matches!(spec.shape, Shape::Capsule { .. }) {
        rot *= rapier3d::math::Rotation::from_rotation_arc(Vector::Z, Vector::Y);
    }
    let pose = Pose::from_parts(
        Vector::new(placement.xz_m[0], -lowest, placement.xz_m[1]),
        rot,
    );
    line(
        w,
        2,
        &format!("<body name=\"object\" {}>", pose_attrs(&pose)),
    );
    line(w, 3, "<freejoint name=\"object\"/>");
    line(
        w,
        3,
        &format!(
            "<geom name=\"{}\" type=\"{ty}\" size=\"{size}\" mass=\"{}\" contype=\"1\" \
             conaffinity=\"1\" friction=\"{} 0.005 0.0001\"/>",
            spec.name,
            f(spec.mass_kg),
            f(spec.friction)
        ),
    );
    line(w, 2, "</body>");
}

fn corner_lowest(half: Vector, rot: &rapier3d::math::Rotation) -> f32 {
    let mut lowest = f32::MAX;
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            for sz in [-1.0, 1.0] {
                let c = *rot * Vector::new(sx * half.x, sy * half.y, sz * half.z);
                lowest = lowest.min(c.y);
            }
        }
    }
    lowest
}

fn pose_attrs(p: &Pose) -> String {
    let q = p.rotation;
    format!(
        "pos=\"{}\" quat=\"{} {} {} {}\"",
        vec3(p.translation),
        f(q.w),
        f(q.x),
        f(q.y),
        f(q.z)
    )
}

fn vec3(v: Vector) -> String {
    format!("{} {} {}", f(v.x), f(v.y), f(v.z))
}

/// A number for MJCF: 7 significant digits, `-0` written as `0`.
fn f(v: f32) -> String {
    let v = if v == 0.0 { 0.0 } else { v };
    let s = format!("{v:.7}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s.is_empty() || s == "-" {
        "0".to_owned()
    } else {
        s.to_owned()
    }
}

fn line(w: &mut String, depth: usize, text: &str) {
    let _ = writeln!(w, "{:indent$}{text}", "", indent = 2 * depth);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_joint_and_actuator_and_segment_is_written_once() {
        let objects = crate::physics::objects::builtin();
        let xml = export(
            &WorldConfig::default(),
            Some((objects.get("Cuboid0").unwrap(), 0)),
        );
        for j in JOINTS {
            assert_eq!(
                xml.matches(&format!("<joint name=\"{}\"", j.name)).count(),
                1
            );
            assert_eq!(
                xml.matches(&format!("<general name=\"{}\"", j.name))
                    .count(),
                1
            );
        }
        for s in HandModel::paper().segments {
            assert_eq!(
                xml.matches(&format!("<body name=\"{}\"", s.name)).count(),
                1
            );
        }
        assert_eq!(xml.matches("<body").count(), xml.matches("</body>").count());
        assert!(xml.contains("<freejoint name=\"object\"/>"));
    }

    #[test]
    fn numbers_are_short_and_exact_enough() {
        assert_eq!(f(0.5), "0.5");
        assert_eq!(f(-0.0), "0");
        assert_eq!(f(2.0), "2");
        assert_eq!(f(-0.0095500), "-0.00955");
    }
}

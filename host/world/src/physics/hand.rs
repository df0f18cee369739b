//! The hand's geometry, masses and joint frames (paper Table 1b, docs/method.md §6.6), as plain
//! data: the rapier world ([`super::HandWorld`]) and the MuJoCo export ([`crate::bench::mjcf`]) are both
//! built from [`HandModel::paper`], so the two simulators see one hand.
//!
//! # Hand frame (a right hand, palm down)
//! Origin at the wrist, at the centre of the carpal row; +X towards the fingertips,
//! +Y out of the back of the hand (the palm faces −Y, the floor), +Z towards the little
//! finger. The index, middle, ring and little metacarpals lie along +X at
//! z = −30, −10, +10, +30 mm ([`FINGER_Z_M`]); the thumb sits at the radial (−Z) end of
//! the carpals.
//!
//! # Segments
//! Every segment is a capsule of Table 1b's diameter whose axis runs along its link's
//! local +X from the link origin (its proximal joint) to the next joint: the joint-to-joint
//! spacing is Table 1b's height (Hamilton's functional phalanx length), and the
//! hemispherical caps are centred on the joints, so neighbouring segments overlap at each
//! joint like a finger's knuckle and a fingertip extends one radius past its last joint.
//! Masses are Table 1b's (inertia from the capsule's shape at that mass); the total is
//! 0.52 kg. Carpals (55.5 mm wide) and the four metacarpals form the palm and ride on the
//! base; the trapezium (19.1 mm) is the first link of the thumb.
//!
//! # Joints (Miyata-style, angles in degrees of `shared::joints::JOINTS`)
//! All joints at 0 are an open flat hand (thumb abducted 90° from the index in the palm
//! plane, pointing radially outward), all at their maxima a fist. Positive angles flex:
//! - fingers 1st (MCP), 2nd (PIP), 3rd (DIP): axis −Z, so +angle curls the finger towards
//!   the palm (−Y).
//! - thumb 1st (CMC opposition, at the trapezium's base): axis in the palm plane,
//!   perpendicular to the resting thumb; +angle swings the whole thumb out of the palm
//!   plane towards the palm side (−Y), so at 80° the thumb hangs below the palm's index
//!   side.
//! - thumb 2nd (CMC flexion), 3rd (MCP), 4th (IP): axis normal to the thumb's plane (−Y at
//!   rest); +angle curls the thumb within its plane towards +X, which after opposition
//!   means under the palm towards the fingertips: thumb and fingers pinch along X.
use myogrip_shared::joints::{JOINT_COUNT, JOINTS, TOUCH_COUNT};
use rapier3d::math::{Pose, Rotation, Vector};

/// z of the index, middle, ring and little metacarpals in the hand frame (m).
pub const FINGER_Z_M: [f32; 4] = [-0.030, -0.010, 0.010, 0.030];
/// The thumb's resting spread from the index direction, in the palm plane (degrees): 90,
/// so that after opposition it curls towards +X and pinches an object against the
/// fingers (30° and 60° curl it across the palm, sweeping boxes out sideways: measured).
pub const THUMB_SPREAD_DEG: f32 = 90.0;
/// The thumb's first joint (at the trapezium's base) in the hand frame (m): near the wrist,
/// under the index metacarpal's base (the thenar region; hand parts never collide).
pub const THUMB_BASE_M: [f32; 3] = [0.0, 0.0, -0.008];

/// Where a segment hangs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Parent {
    /// Rigidly on the base (a palm segment): moves only with the base height.
    Base,
    /// On another segment (index into [`HandModel::segments`]) through a joint.
    Segment(usize),
}

/// The joint between a segment and its parent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointDef {
    /// Index in `shared::joints::JOINTS`.
    pub index: usize,
    /// Rotation axis in the hand frame with all joints at 0 (unit); +angle is a right-hand
    /// rotation about it. The joint sits at the child segment's origin.
    pub axis: Vector,
}

/// One rigid segment: a capsule from its origin along local +X.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    pub name: &'static str,
    pub parent: Parent,
    /// `None` exactly when `parent` is [`Parent::Base`].
    pub joint: Option<JointDef>,
    /// The segment's frame in the hand frame with all joints at 0.
    pub rest: Pose,
    /// Joint-to-joint spacing along local +X (the capsule's cylinder length), m.
    pub length_m: f32,
    pub radius_m: f32,
    pub mass_kg: f32,
    /// Index of the touch sensor (and fingertip ray) this distal phalanx carries.
    pub touch: Option<usize>,
}

impl Segment {
    /// The fingertip in the segment frame: one radius past the capsule's far end.
    pub fn tip_local(&self) -> Vector {
        Vector::new(self.length_m + self.radius_m, 0.0, 0.0)
    }

    /// This segment's frame relative to its parent's (identity-free for base segments:
    /// relative to the hand frame).
    pub fn rest_in_parent(&self, model: &HandModel) -> Pose {
        match self.parent {
            Parent::Base => self.rest,
            Parent::Segment(p) => model.segments[p].rest.inverse() * self.rest,
        }
    }

    /// The joint frame in the hand frame at rest: origin at the joint, local X along the
    /// joint axis (rapier revolute coordinate and MuJoCo hinge both turn about it).
    pub fn joint_frame(&self) -> Option<Pose> {
        self.joint
            .map(|j| Pose::from_parts(self.rest.translation, axis_frame(j.axis)))
    }
}

/// A rotation taking +X onto `axis` (unit).
pub fn axis_frame(axis: Vector) -> Rotation {
    Rotation::from_rotation_arc(Vector::X, axis.normalize())
}

/// The whole hand.
#[derive(Clone, Debug, PartialEq)]
pub struct HandModel {
    /// Parents come before children.
    pub segments: Vec<Segment>,
}

/// Table 1b rows used below: (height mm, diameter mm, mass kg).
type Row = (f32, f32, f32);

const THUMB: [Row; 3] = [(62.7, 19.1, 0.05), (30.2, 19.1, 0.01), (23.2, 16.6, 0.01)];
const FINGERS: [[Row; 4]; 4] = [
    [
        (89.7, 17.2, 0.07),
        (40.0, 17.2, 0.02),
        (22.6, 14.9, 0.01),
        (17.4, 13.3, 0.01),
    ],
    [
        (87.3, 17.3, 0.07),
        (45.4, 17.3, 0.02),
        (25.6, 15.2, 0.01),
        (19.7, 14.4, 0.01),
    ],
    [
        (82.5, 16.2, 0.07),
        (43.2, 16.2, 0.02),
        (24.4, 14.2, 0.01),
        (18.8, 13.8, 0.01),
    ],
    [
        (75.5, 14.3, 0.06),
        (33.4, 14.3, 0.01),
        (16.7, 12.8, 0.01),
        (16.7, 11.4, 0.01),
    ],
];
const TRAPEZIUM: Row = (19.1, 19.1, 0.01);
const CARPALS: Row = (55.5, 19.1, 0.02);

const FINGER_NAMES: [&str; 4] = ["index", "middle", "ring", "little"];
const PHALANX_NAMES: [&str; 4] = ["metacarpal", "proximal", "middle", "distal"];

fn mm(v: f32) -> f32 {
    v * 1e-3
}

impl HandModel {
    /// The paper's hand (Table 1), laid out as documented at the top of this module.
    pub fn paper() -> Self {
        let mut segments = Vec::with_capacity(JOINT_COUNT + 6);
        let seg = |name, parent, joint, rest, row: Row, touch| Segment {
            name,
            parent,
            joint,
            rest,
            length_m: mm(row.0),
            radius_m: mm(row.1) / 2.0,
            mass_kg: row.2,
            touch,
        };

        // Carpals: a capsule across the wrist (along +Z), centred on the hand origin.
        let carpals_rest = Pose::from_parts(
            Vector::new(-mm(CARPALS.1) / 2.0, 0.0, -mm(CARPALS.0) / 2.0),
            axis_frame(Vector::Z),
        );
        segments.push(seg(
            "carpals",
            Parent::Base,
            None,
            carpals_rest,
            CARPALS,
            None,
        ));
        let carpals = 0;

        // Thumb: its plane at rest is the palm plane; local X along the thumb, local Y the
        // back of the hand, local Z = the curl direction (towards the fingers).
        let spread = THUMB_SPREAD_DEG.to_radians();
        let along = Vector::new(spread.cos(), 0.0, -spread.sin());
        let curl_dir = Vector::new(spread.sin(), 0.0, spread.cos());
        let thumb_rot = Rotation::from_mat3(&rapier3d::math::Mat3::from_cols(
            along,
            Vector::Y,
            along.cross(Vector::Y),
        ));
        debug_assert!((along.cross(Vector::Y) - curl_dir).length() < 1e-6);
        let opposition_axis = -curl_dir; // +angle swings `along` towards −Y
        let curl_axis = -Vector::Y; // +angle swings `along` towards `curl_dir`
        let mut at = Vector::from(THUMB_BASE_M);
        let thumb_rows = [TRAPEZIUM, THUMB[0], THUMB[1], THUMB[2]];
        let thumb_names = [
            "thumb_trapezium",
            "thumb_metacarpal",
            "thumb_proximal",
            "thumb_distal",
        ];
        let mut parent = carpals;
        for (k, row) in thumb_rows.iter().enumerate() {
            let axis = if k == 0 { opposition_axis } else { curl_axis };
            let touch = (k == 3).then_some(0);
            segments.push(seg(
                thumb_names[k],
                Parent::Segment(parent),
                Some(JointDef { index: k, axis }),
                Pose::from_parts(at, thumb_rot),
                *row,
                touch,
            ));
            parent = segments.len() - 1;
            at += along * mm(row.0);
        }

        // Fingers: metacarpal on the base, then 1st–3rd joints about −Z.
        for (f, rows) in FINGERS.iter().enumerate() {
            let mut at = Vector::new(0.0, 0.0, FINGER_Z_M[f]);
            let mut parent = None;
            for (k, row) in rows.iter().enumerate() {
                let name = finger_segment_name(f, k);
                let rest = Pose::from_translation(at);
                let (p, joint) = match parent {
                    None => (Parent::Base, None),
                    Some(p) => (
                        Parent::Segment(p),
                        Some(JointDef {
                            index: 4 + 3 * f + (k - 1),
                            axis: -Vector::Z,
                        }),
                    ),
                };
                let touch = (k == 3).then_some(1 + f);
                segments.push(seg(name, p, joint, rest, *row, touch));
                parent = Some(segments.len() - 1);
                at += Vector::X * mm(row.0);
            }
        }
        Self { segments }
    }

    /// The segment moved by joint `index` (`shared::joints` order).
    pub fn joint_segment(&self, index: usize) -> Option<usize> {
        self.segments
            .iter()
            .position(|s| s.joint.is_some_and(|j| j.index == index))
    }

    /// The distal phalanx carrying touch sensor `index` (`shared::joints::TOUCH_NAMES`).
    pub fn touch_segment(&self, index: usize) -> Option<usize> {
        self.segments.iter().position(|s| s.touch == Some(index))
    }

    /// Total mass (kg).
    pub fn mass_kg(&self) -> f32 {
        self.segments.iter().map(|s| s.mass_kg).sum()
    }

    /// Forward kinematics: each segment's pose in the hand frame at `angles_rad`
    /// (`shared::joints` order). Used by tests and diagnostics; the simulators run their own.
    pub fn poses(&self, angles_rad: &[f32; JOINT_COUNT]) -> Vec<Pose> {
        let mut out: Vec<Pose> = Vec::with_capacity(self.segments.len());
        for s in &self.segments {
            let pose = match (s.parent, s.joint) {
                (Parent::Segment(p), Some(j)) => {
                    let rel = s.rest_in_parent(self);
                    let local_axis = s.rest.rotation.inverse() * j.axis;
                    let turn = Pose::from_rotation(Rotation::from_axis_angle(
                        local_axis.normalize(),
                        angles_rad[j.index],
                    ));
                    out[p] * rel * turn
                }
                _ => s.rest,
            };
            out.push(pose);
        }
        out
    }
}

fn finger_segment_name(finger: usize, phalanx: usize) -> &'static str {
    const NAMES: [[&str; 4]; 4] = [
        [
            "index_metacarpal",
            "index_proximal",
            "index_middle",
            "index_distal",
        ],
        [
            "middle_metacarpal",
            "middle_proximal",
            "middle_middle",
            "middle_distal",
        ],
        [
            "ring_metacarpal",
            "ring_proximal",
            "ring_middle",
            "ring_distal",
        ],
        [
            "little_metacarpal",
            "little_proximal",
            "little_middle",
            "little_distal",
        ],
    ];
    debug_assert!(NAMES[finger][phalanx].starts_with(FINGER_NAMES[finger]));
    debug_assert!(NAMES[finger][phalanx].ends_with(PHALANX_NAMES[phalanx]));
    NAMES[finger][phalanx]
}

/// Joint limits of joint `index` in radians, from the one joint table.
pub fn limits_rad(index: usize) -> [f32; 2] {
    let j = &JOINTS[index];
    [j.min_deg.to_radians(), j.max_deg.to_radians()]
}

const _: () = assert!(TOUCH_COUNT == 5 && JOINT_COUNT == 16);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_joint_and_sensor_once_and_mass_is_table_1() {
        let m = HandModel::paper();
        for j in 0..JOINT_COUNT {
            assert!(m.joint_segment(j).is_some(), "joint {j}");
            let n = m
                .segments
                .iter()
                .filter(|s| s.joint.is_some_and(|d| d.index == j))
                .count();
            assert_eq!(n, 1);
        }
        for t in 0..TOUCH_COUNT {
            assert!(m.touch_segment(t).is_some());
        }
        assert!((m.mass_kg() - 0.52).abs() < 1e-5, "{}", m.mass_kg());
        for (i, s) in m.segments.iter().enumerate() {
            if let Parent::Segment(p) = s.parent {
                assert!(p < i);
            }
            assert_eq!(s.joint.is_none(), s.parent == Parent::Base);
        }
    }

    #[test]
    fn flexing_moves_fingertips_towards_the_palm_side() {
        let m = HandModel::paper();
        let open = m.poses(&[0.0; JOINT_COUNT]);
        let mut fist = [0.0; JOINT_COUNT];
        for (j, a) in fist.iter_mut().enumerate() {
            *a = limits_rad(j)[1];
        }
        let closed = m.poses(&fist);
        for t in 0..TOUCH_COUNT {
            let s = m.touch_segment(t).unwrap();
            let tip = m.segments[s].tip_local();
            let y_open = open[s].transform_point(tip).y;
            let y_closed = closed[s].transform_point(tip).y;
            assert!(y_open.abs() < 1e-6, "flat hand: tip {t} at y {y_open}");
            assert!(y_closed < -0.005, "fist: tip {t} at y {y_closed}");
        }
        // The opposed, curled thumb ends under the palm (its tip starts 15 cm out to −Z).
        let s = m.touch_segment(0).unwrap();
        let thumb_tip = closed[s].transform_point(m.segments[s].tip_local());
        assert!(
            thumb_tip.z > FINGER_Z_M[0] - 0.03 && thumb_tip.x > 0.02,
            "{thumb_tip:?}"
        );
        // A 90° MCP points the index proximal phalanx straight down.
        let mut a = [0.0; JOINT_COUNT];
        a[4] = core::f32::consts::FRAC_PI_2;
        let p = m.poses(&a);
        let s = m.joint_segment(4).unwrap();
        let dir = p[s].rotation * Vector::X;
        assert!((dir - (-Vector::Y)).length() < 1e-5, "{dir:?}");
    }
}

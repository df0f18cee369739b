//! What a hold touches and how (docs/taxonomy.md, "Features"): the measured input of every
//! rule, and the thresholds the rules compare it with.
use serde::{Deserialize, Serialize};

/// The thumb's opposition (its 1st joint, `thumb_1`, at the trapezium) from which it counts
/// as abducted, i.e. swung out of the palm plane to face the fingers (degrees; half of
/// its 80° range). Below it the thumb lies in the palm plane: adducted.
pub const THUMB_ABDUCTED_MIN_DEG: f32 = 40.0;
/// A finger whose three joint angles sum to less than this is extended (degrees; under a
/// third of the 280° from open to fist).
pub const FINGER_EXTENDED_MAX_DEG: f32 = 90.0;
/// Prismatic objects thinner than this are "small diameter" (m).
pub const SMALL_WIDTH_MAX_M: f32 = 0.035;
/// Prismatic objects at least this thick are "large diameter" (m).
pub const LARGE_WIDTH_MIN_M: f32 = 0.050;

/// A digit, radial to ulnar (`shared::joints` order).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Digit {
    Thumb,
    Index,
    Middle,
    Ring,
    Little,
}

impl Digit {
    pub const ALL: [Digit; 5] = [
        Digit::Thumb,
        Digit::Index,
        Digit::Middle,
        Digit::Ring,
        Digit::Little,
    ];
    pub const FINGERS: [Digit; 4] = [Digit::Index, Digit::Middle, Digit::Ring, Digit::Little];

    /// The clinical number: 1 thumb … 5 little (the notation of "VF2: 2-5").
    pub fn number(self) -> u8 {
        self as u8 + 1
    }

    /// Index into [`GraspFeatures::phalanges`].
    pub fn index(self) -> usize {
        self as usize
    }
}

/// Where on a phalanx the object touches it (docs/taxonomy.md, "Regions").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Region {
    /// The palmar (flexor) side: the side the joint curls the phalanx towards.
    Pad,
    /// The end cap of a distal phalanx, along its axis.
    Tip,
    /// Radial or ulnar, between pad and back.
    Side,
    /// The dorsal side.
    Back,
}

impl Region {
    /// Whether a contact here can oppose another virtual finger (the back cannot squeeze).
    pub fn opposes(self) -> bool {
        self != Region::Back
    }
}

/// The object's shape class (Cutkosky's prismatic / circular; docs/taxonomy.md, "Object").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObjectShape {
    /// Long symmetry or a box: wrapped, pinched along one axis.
    Prismatic,
    /// Radial symmetry in 3-D.
    Sphere,
    /// Radial symmetry in a plane: flat and round (or square).
    Disk,
}

impl ObjectShape {
    pub fn circular(self) -> bool {
        self != ObjectShape::Prismatic
    }
}

/// The object's class and size.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectFeatures {
    pub shape: ObjectShape,
    /// The thickness a wrap closes around (m): a sphere's or capsule's diameter, a box's
    /// smallest extent.
    pub width_m: f32,
}

impl ObjectFeatures {
    pub fn small(&self) -> bool {
        self.width_m < SMALL_WIDTH_MAX_M
    }

    pub fn large(&self) -> bool {
        self.width_m >= LARGE_WIDTH_MIN_M
    }
}

/// Phalanx 0 is proximal (the thumb's metacarpal), 1 middle (the thumb's proximal), 2 distal.
pub const PHALANGES: usize = 3;
/// The distal phalanx's index.
pub const DISTAL: usize = 2;

/// Everything the rules read about one hold.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GraspFeatures {
    /// The palm (carpals with the thumb's trapezium, the four metacarpals) touches.
    pub palm: bool,
    /// Per digit ([`Digit::index`]) and phalanx (0 proximal … 2 distal): the region that
    /// touches the object, `None` where nothing does.
    pub phalanges: [[Option<Region>; PHALANGES]; 5],
    /// The thumb's opposition angle `thumb_1` (degrees).
    pub thumb_opposition_deg: f32,
    /// Per finger (index … little): the sum of its three joint angles (degrees).
    pub finger_flexion_deg: [f32; 4],
    pub object: ObjectFeatures,
}

impl GraspFeatures {
    /// The region of `digit`'s phalanx `k` that touches, if any.
    pub fn region(&self, digit: Digit, k: usize) -> Option<Region> {
        self.phalanges[digit.index()][k]
    }

    /// Whether `digit` touches with a region that can oppose (not only its back).
    pub fn opposes(&self, digit: Digit) -> bool {
        self.phalanges[digit.index()]
            .iter()
            .flatten()
            .any(|r| r.opposes())
    }

    /// Whether `digit` touches the object at all.
    pub fn touches(&self, digit: Digit) -> bool {
        self.phalanges[digit.index()].iter().any(Option::is_some)
    }

    /// Whether anything of the hand touches the object.
    pub fn any_contact(&self) -> bool {
        self.palm || Digit::ALL.iter().any(|d| self.touches(*d))
    }

    /// A finger wraps the object: its proximal phalanx touches it, or its middle and distal
    /// phalanges both do (contact below the fingertip pad).
    pub fn wraps(&self, finger: Digit) -> bool {
        let p = &self.phalanges[finger.index()];
        finger != Digit::Thumb && (p[0].is_some() || (p[1].is_some() && p[2].is_some()))
    }

    /// The finger's joint-angle sum (degrees); `None` for the thumb.
    pub fn flexion_deg(&self, finger: Digit) -> Option<f32> {
        (finger != Digit::Thumb).then(|| self.finger_flexion_deg[finger.index() - 1])
    }

    /// The finger is extended ([`FINGER_EXTENDED_MAX_DEG`]).
    pub fn extended(&self, finger: Digit) -> bool {
        self.flexion_deg(finger)
            .is_some_and(|f| f < FINGER_EXTENDED_MAX_DEG)
    }
}

#[cfg(test)]
pub(crate) mod build {
    //! Constructed feature sets for the rule tests.
    use super::*;

    /// Nothing touches; thumb opposed (60°), fingers half closed (150°), a 40 mm box.
    pub fn empty() -> GraspFeatures {
        GraspFeatures {
            palm: false,
            phalanges: [[None; PHALANGES]; 5],
            thumb_opposition_deg: 60.0,
            finger_flexion_deg: [150.0; 4],
            object: ObjectFeatures {
                shape: ObjectShape::Prismatic,
                width_m: 0.040,
            },
        }
    }

    /// `f` with `digit`'s phalanx `k` touching on `region`.
    pub fn touch(mut f: GraspFeatures, digit: Digit, k: usize, region: Region) -> GraspFeatures {
        f.phalanges[digit.index()][k] = Some(region);
        f
    }

    /// The thumb's distal pad against the distal pads of `fingers`.
    pub fn pinch(fingers: &[Digit]) -> GraspFeatures {
        let mut f = touch(empty(), Digit::Thumb, DISTAL, Region::Pad);
        for d in fingers {
            f = touch(f, *d, DISTAL, Region::Pad);
        }
        f
    }

    /// Every phalanx of `fingers` on its pad, the thumb's distal pad, and the palm.
    pub fn wrap(fingers: &[Digit]) -> GraspFeatures {
        let mut f = touch(empty(), Digit::Thumb, DISTAL, Region::Pad);
        f.palm = true;
        for d in fingers {
            for k in 0..PHALANGES {
                f = touch(f, *d, k, Region::Pad);
            }
        }
        f
    }

    pub fn with_object(mut f: GraspFeatures, shape: ObjectShape, width_m: f32) -> GraspFeatures {
        f.object = ObjectFeatures { shape, width_m };
        f
    }
}

#[cfg(test)]
mod tests {
    use super::build::*;
    use super::*;

    #[test]
    fn a_finger_wraps_from_its_proximal_phalanx_or_middle_and_distal() {
        let f = touch(empty(), Digit::Index, 0, Region::Pad);
        assert!(f.wraps(Digit::Index));
        let f = touch(empty(), Digit::Index, DISTAL, Region::Pad);
        assert!(!f.wraps(Digit::Index), "a fingertip alone does not wrap");
        let f = touch(f, Digit::Index, 1, Region::Side);
        assert!(f.wraps(Digit::Index));
        // The thumb never counts as a wrapping finger.
        let f = touch(empty(), Digit::Thumb, 0, Region::Pad);
        assert!(!f.wraps(Digit::Thumb));
    }

    #[test]
    fn only_a_back_contact_does_not_oppose() {
        let f = touch(empty(), Digit::Ring, 1, Region::Back);
        assert!(f.touches(Digit::Ring) && !f.opposes(Digit::Ring));
        assert!(f.any_contact() && !empty().any_contact());
    }

    #[test]
    fn size_classes_meet_at_their_thresholds() {
        let o = |w| ObjectFeatures {
            shape: ObjectShape::Prismatic,
            width_m: w,
        };
        assert!(o(0.030).small() && !o(0.035).small());
        assert!(o(0.050).large() && !o(0.0499).large());
    }
}

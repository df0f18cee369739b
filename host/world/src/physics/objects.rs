//! The objects of docs/method.md §6.8, read from a TOML file (`host/world/data/objects.toml` is embedded
//! as the default; its header documents every field), and where each one starts.
use std::path::Path;

use anyhow::{Context, bail};
use rapier3d::math::{Rotation, Vector};
use serde::Deserialize;

/// The embedded default object file.
pub const BUILTIN_TOML: &str = include_str!("../../data/objects.toml");
/// The paper's training objects, which Table 3 evaluates (docs/method.md §6.8); a run's
/// own are a setting (`--train-objects`).
pub const TRAINING: [&str; 2] = ["Cuboid0", "Sphere2"];

/// An object's shape with its full extents in metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// Full extents along x, y, z of the object's frame.
    Cuboid {
        size_m: [f32; 3],
    },
    Sphere {
        diameter_m: f32,
    },
    /// Length end to end (including the caps) along the object's y axis.
    Capsule {
        length_m: f32,
        diameter_m: f32,
    },
}

/// One object.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectSpec {
    pub name: String,
    pub shape: Shape,
    /// Intrinsic x, y, z rotation (degrees) of the object frame.
    pub euler_deg: [f32; 3],
    pub mass_kg: f32,
    pub friction: f32,
    /// Nominal centre under the hand frame, (x, z) in metres.
    pub nominal_xz_m: [f32; 2],
    pub jitter: Jitter,
}

/// The jitter of non-zero position indices (see the file header).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Jitter {
    pub jitter_m: f32,
    pub jitter_yaw_deg: f32,
    pub seed: u64,
}

/// Where an object starts: its centre's (x, z) under the hand frame and its orientation.
/// The height is set so that the object rests on the floor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    pub xz_m: [f32; 2],
    pub rotation: Rotation,
}

impl ObjectSpec {
    /// The object's orientation before any jitter.
    pub fn rotation(&self) -> Rotation {
        let [x, y, z] = self.euler_deg.map(f32::to_radians);
        Rotation::from_euler(rapier3d::glamx::EulerRot::XYZ, x, y, z)
    }

    /// The start placement for `position_index` (0 = nominal).
    pub fn placement(&self, position_index: u32) -> Placement {
        jittered_placement(self, position_index)
    }
}

/// Position index 0: the nominal spot and orientation. Index k > 0: dx, dz uniform in
/// ±`jitter_m` and a turn about the vertical uniform in ±`jitter_yaw_deg`, from a
/// SplitMix64 stream seeded with `seed + k` (three draws, in that order, each the top 24
/// bits of a 64-bit output mapped to [-1, 1)).
pub fn jittered_placement(spec: &ObjectSpec, position_index: u32) -> Placement {
    let base = spec.rotation();
    if position_index == 0 {
        return Placement {
            xz_m: spec.nominal_xz_m,
            rotation: base,
        };
    }
    let mut state = spec.jitter.seed.wrapping_add(u64::from(position_index));
    let mut unit = || {
        let bits = splitmix64(&mut state) >> 40; // 24 bits
        (bits as f32 / (1u32 << 23) as f32) - 1.0
    };
    let dx = unit() * spec.jitter.jitter_m;
    let dz = unit() * spec.jitter.jitter_m;
    let yaw = (unit() * spec.jitter.jitter_yaw_deg).to_radians();
    Placement {
        xz_m: [spec.nominal_xz_m[0] + dx, spec.nominal_xz_m[1] + dz],
        rotation: Rotation::from_axis_angle(Vector::Y, yaw) * base,
    }
}

fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A parsed object file.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectSet {
    objects: Vec<ObjectSpec>,
}

impl ObjectSet {
    /// The object named `name`.
    pub fn get(&self, name: &str) -> Option<&ObjectSpec> {
        self.objects.iter().find(|o| o.name == name)
    }

    /// All objects in file order.
    pub fn iter(&self) -> impl Iterator<Item = &ObjectSpec> {
        self.objects.iter()
    }

    pub fn len(&self) -> usize {
        self.objects.len()
    }

    pub fn is_empty(&self) -> bool {
        self.objects.is_empty()
    }

    /// The objects named in `names`, in that order; an unknown name is an error that lists
    /// the file's objects.
    pub fn select(&self, names: &[String]) -> anyhow::Result<Vec<&ObjectSpec>> {
        names
            .iter()
            .map(|n| {
                self.get(n).with_context(|| {
                    let all: Vec<&str> = self.iter().map(|o| o.name.as_str()).collect();
                    format!("no object {n}; the object file has {}", all.join(", "))
                })
            })
            .collect()
    }

    /// The training objects (Cuboid0, Sphere2), if the file has them.
    pub fn training(&self) -> anyhow::Result<[&ObjectSpec; 2]> {
        let get = |n: &str| {
            self.get(n)
                .with_context(|| format!("the object file has no training object {n}"))
        };
        Ok([get(TRAINING[0])?, get(TRAINING[1])?])
    }
}

/// The embedded `host/world/data/objects.toml`.
pub fn builtin() -> ObjectSet {
    parse(BUILTIN_TOML).expect("the embedded objects.toml is checked by the tests")
}

/// Reads an object file.
pub fn load(path: &Path) -> anyhow::Result<ObjectSet> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    parse(&text).with_context(|| format!("in object file {}", path.display()))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileToml {
    placement: PlacementToml,
    object: Vec<ObjectToml>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PlacementToml {
    x_m: f32,
    z_m: f32,
    #[serde(flatten)]
    jitter: Jitter,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectToml {
    name: String,
    shape: String,
    size_m: Vec<f32>,
    #[serde(default)]
    euler_deg: [f32; 3],
    mass_kg: f32,
    friction: f32,
}

/// Parses an object file's text.
pub fn parse(text: &str) -> anyhow::Result<ObjectSet> {
    let file: FileToml = toml::from_str(text).context("parsing TOML")?;
    let mut objects = Vec::with_capacity(file.object.len());
    for o in file.object {
        let positive = |v: &[f32]| v.iter().all(|x| x.is_finite() && *x > 0.0);
        let shape = match (o.shape.as_str(), o.size_m.as_slice()) {
            ("cuboid", &[x, y, z]) => Shape::Cuboid { size_m: [x, y, z] },
            ("sphere", &[d]) => Shape::Sphere { diameter_m: d },
            ("capsule", &[l, d]) if l >= d => Shape::Capsule {
                length_m: l,
                diameter_m: d,
            },
            ("capsule", &[_, _]) => bail!(
                "object {}: a capsule's length must be at least its diameter",
                o.name
            ),
            ("cuboid" | "sphere" | "capsule", s) => bail!(
                "object {}: size_m has {} values, a {} needs {}",
                o.name,
                s.len(),
                o.shape,
                match o.shape.as_str() {
                    "cuboid" => 3,
                    "sphere" => 1,
                    _ => 2,
                }
            ),
            (other, _) => bail!(
                "object {}: unknown shape {other:?} (cuboid, sphere or capsule)",
                o.name
            ),
        };
        if !positive(&o.size_m) {
            bail!("object {}: sizes must be positive metres", o.name);
        }
        if !(o.mass_kg.is_finite() && o.mass_kg > 0.0) {
            bail!("object {}: mass_kg must be positive", o.name);
        }
        if !(o.friction.is_finite() && o.friction >= 0.0) {
            bail!("object {}: friction must be non-negative", o.name);
        }
        if objects.iter().any(|p: &ObjectSpec| p.name == o.name) {
            bail!("object {} is defined twice", o.name);
        }
        objects.push(ObjectSpec {
            name: o.name,
            shape,
            euler_deg: o.euler_deg,
            mass_kg: o.mass_kg,
            friction: o.friction,
            nominal_xz_m: [file.placement.x_m, file.placement.z_m],
            jitter: file.placement.jitter,
        });
    }
    Ok(ObjectSet { objects })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_has_the_24_objects_of_spec_7() {
        let set = builtin();
        let mut expected: Vec<String> = (0..10).map(|i| format!("Cuboid{i}")).collect();
        expected.extend((0..3).map(|i| format!("Cube{i}")));
        expected.extend((0..3).map(|i| format!("Sphere{i}")));
        expected.extend((0..8).map(|i| format!("Capsule{i}")));
        let names: Vec<&str> = set.iter().map(|o| o.name.as_str()).collect();
        assert_eq!(names, expected);
        assert!(set.training().is_ok());
        for o in set.iter() {
            if o.name.starts_with("Cube") && !o.name.starts_with("Cuboid") {
                let Shape::Cuboid { size_m } = o.shape else {
                    panic!("{} is not a cuboid", o.name)
                };
                assert!(size_m.iter().all(|s| *s == size_m[0]), "{}", o.name);
            }
        }
    }

    #[test]
    fn jitter_is_bounded_seeded_and_zero_at_index_zero() {
        let set = builtin();
        let o = set.get("Cuboid0").unwrap();
        assert_eq!(o.placement(0).xz_m, o.nominal_xz_m);
        let mut distinct = std::collections::BTreeSet::new();
        for k in 1..100 {
            let p = o.placement(k);
            assert_eq!(p, o.placement(k));
            for a in 0..2 {
                let d = p.xz_m[a] - o.nominal_xz_m[a];
                assert!(d.abs() <= o.jitter.jitter_m + 1e-7);
            }
            let yaw = (p.rotation * Vector::X)
                .angle_between(Vector::X)
                .to_degrees();
            assert!(yaw <= o.jitter.jitter_yaw_deg + 1e-3, "{yaw}");
            distinct.insert(p.xz_m[0].to_bits());
        }
        assert!(distinct.len() > 90);
    }

    #[test]
    fn bad_files_are_rejected_with_the_object_named() {
        let head =
            "[placement]\nx_m = 0.0\nz_m = 0.0\njitter_m = 0.0\njitter_yaw_deg = 0.0\nseed = 1\n";
        let bad = [
            ("shape = \"torus\"\nsize_m = [0.1]", "unknown shape"),
            ("shape = \"cuboid\"\nsize_m = [0.1, 0.1]", "size_m has 2"),
            ("shape = \"sphere\"\nsize_m = [-0.1]", "positive"),
            ("shape = \"capsule\"\nsize_m = [0.01, 0.02]", "at least"),
        ];
        for (body, needle) in bad {
            let text =
                format!("{head}[[object]]\nname = \"X\"\n{body}\nmass_kg = 0.1\nfriction = 0.5\n");
            let err = format!("{:#}", parse(&text).unwrap_err());
            assert!(err.contains(needle) && err.contains('X'), "{err}");
        }
    }
}

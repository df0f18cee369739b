//! The grasp of a hold in three taxonomies (docs/taxonomy.md): record the hold window's
//! contacts with a [`record::HoldRecorder`] around the [`HandWorld`](crate::physics::HandWorld),
//! turn them into features ([`features::hold_features`]) and classify them with
//! `myogrip-taxonomy`'s rules ([`classify_hold`]).
pub mod features;
pub mod record;

use myogrip_taxonomy::Classification;
pub use myogrip_taxonomy::GraspFeatures;
use serde::Serialize;

pub use features::GraspError;
pub use record::{HoldRecord, HoldRecorder};

use crate::physics::objects::ObjectSpec;

/// A hold's features and its types.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GraspReport {
    pub features: GraspFeatures,
    /// `None` when nothing touches the object through most of the hold.
    pub classification: Option<Classification>,
}

impl GraspReport {
    /// `features` with their types (the rules are pure: the same features, the same types,
    /// wherever the hold was measured).
    pub fn of(features: GraspFeatures) -> GraspReport {
        GraspReport {
            classification: myogrip_taxonomy::classify(&features),
            features,
        }
    }
}

/// The features and the three taxonomies' types of a recorded hold of `object`.
pub fn classify_hold(record: &HoldRecord, object: &ObjectSpec) -> Result<GraspReport, GraspError> {
    Ok(GraspReport::of(features::hold_features(record, object)?))
}

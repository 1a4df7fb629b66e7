//! What became of a spot, in the batch assessment and in the stream.

use serde::{Deserialize, Serialize};

/// The status of a spot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SpotStatus {
    /// Features, MD and CV were computed.
    Assessed,
    /// The spot held non-finite samples: no value. The next spot starts
    /// clean, its lags restarting at its first sample.
    Invalid,
    /// A window with zero energy or an exactly predictable one (Burg's
    /// recursion breaks down): no AR model, no value.
    Degenerate,
    /// The command stood still and the position with it
    /// ([`crate::envelope`]): nothing excites the axis, no value.
    Standing,
    /// A cycle that is not the training move of a model with a synchronous
    /// average (another length or command, [`crate::synchronous`]): it
    /// cannot be measured against the average, no value.
    Unmatched,
}

impl SpotStatus {
    /// "assessed", "invalid", "degenerate", "standing" or "unmatched".
    pub fn name(self) -> &'static str {
        match self {
            SpotStatus::Assessed => "assessed",
            SpotStatus::Invalid => "invalid",
            SpotStatus::Degenerate => "degenerate",
            SpotStatus::Standing => "standing",
            SpotStatus::Unmatched => "unmatched",
        }
    }
}

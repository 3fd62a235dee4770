//! What a tracker says about each point in a frame, whichever tracker it is.

use serde::{Deserialize, Serialize};

/// The state of one tracked point in one frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PointStatus {
    /// Measured, and measured in the previous frame too.
    Tracked,
    /// Measured again after being lost.
    Reacquired,
    /// Measured for the first time: a point started in this frame (a corner added in place of
    /// lost ones).
    New,
    /// Measured, but cut by the image border: the position is that of the visible part.
    Clipped,
    /// Not measured in this frame.
    Lost,
}

impl PointStatus {
    /// The name written in CSV files: `tracked`, `reacquired`, `new`, `clipped`, `lost`.
    pub fn as_str(self) -> &'static str {
        match self {
            PointStatus::Tracked => "tracked",
            PointStatus::Reacquired => "reacquired",
            PointStatus::New => "new",
            PointStatus::Clipped => "clipped",
            PointStatus::Lost => "lost",
        }
    }

    /// A whole measurement (tracked, reacquired or new): what a controller may use.
    pub fn is_exact(self) -> bool {
        matches!(
            self,
            PointStatus::Tracked | PointStatus::Reacquired | PointStatus::New
        )
    }

    /// The status of a point that only says whether it was found (`Some`) in this frame,
    /// given whether it was found in the previous one.
    pub fn from_presence(found: bool, found_before: bool) -> PointStatus {
        match (found, found_before) {
            (true, true) => PointStatus::Tracked,
            (true, false) => PointStatus::Reacquired,
            (false, _) => PointStatus::Lost,
        }
    }
}

impl std::fmt::Display for PointStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

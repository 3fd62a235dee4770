//! The control laws the binary can run, by name (`--method`). Adding a method is one variant
//! and one match arm in [`Method::build`].

use servo::{AdaptiveTrifocalLaw, Controller, SetupError};
use sim::{ReferenceImages, Scenario};

/// A control law selectable on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Method {
    /// The adaptive trifocal-tensor law of Zhang, Chaumette and Chen (IJRR 2019).
    Trifocal,
}

impl Method {
    /// The controller, built from the scenario's camera and parameters and the measured
    /// initial and desired images.
    pub fn build(
        self,
        scenario: &Scenario,
        images: &ReferenceImages,
    ) -> Result<Box<dyn Controller>, SetupError> {
        let camera = &scenario.camera;
        Ok(match self {
            Method::Trifocal => Box::new(AdaptiveTrifocalLaw::new(
                camera,
                &images.initial,
                &images.desired,
                &scenario.trifocal,
            )?),
        })
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        use clap::ValueEnum;
        match self.to_possible_value() {
            Some(v) => f.write_str(v.get_name()),
            None => write!(f, "{self:?}"),
        }
    }
}

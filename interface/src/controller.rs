//! Which longitudinal controller flies (CTRL_TYPE, a scenario's `[controller]`).

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// A controller name that is none of [`ControllerKind::ALL`].
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("unknown controller kind `{0}` (expected mpc, rmpc, tube, lqr or open-loop)")]
pub struct UnknownControllerKind(pub String);

/// The closed set of controllers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    Mpc,
    Rmpc,
    Tube,
    Lqr,
    OpenLoop,
}

impl ControllerKind {
    pub const ALL: [ControllerKind; 5] = [Self::Mpc, Self::Rmpc, Self::Tube, Self::Lqr, Self::OpenLoop];

    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Mpc => "mpc",
            Self::Rmpc => "rmpc",
            Self::Tube => "tube",
            Self::Lqr => "lqr",
            Self::OpenLoop => "open-loop",
        }
    }
}

impl fmt::Display for ControllerKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for ControllerKind {
    type Err = UnknownControllerKind;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL.into_iter().find(|k| k.as_str() == s).ok_or_else(|| UnknownControllerKind(s.to_owned()))
    }
}

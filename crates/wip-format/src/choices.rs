//! The choices that travel in documents, typed: the Hessian, the initial
//! guess and the tracking controller (the dynamics model is
//! [`wip_model::Formulation`]). Each has one serde name, the one used in
//! files and on the command line.

use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;
use std::path::PathBuf;
use std::str::FromStr;

/// A name that is none of a choice's names.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} {got:?}: expected one of {expected}")]
pub struct UnknownChoice {
    /// Which choice (`"controller"`).
    pub what: &'static str,
    /// The name given.
    pub got: String,
    /// The names accepted, comma-separated.
    pub expected: String,
}

/// `name()`, `Display` and `FromStr` of a unit-variant choice, from its list of names.
macro_rules! named_choice {
    ($ty:ident, $what:literal, $($variant:ident => $name:literal),+ $(,)?) => {
        impl $ty {
            /// Every value, in the order of the documentation.
            pub const ALL: &'static [$ty] = &[$($ty::$variant),+];

            /// The name used in files and on the command line.
            pub fn name(self) -> &'static str {
                match self {
                    $($ty::$variant => $name),+
                }
            }
        }

        impl fmt::Display for $ty {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.pad(self.name())
            }
        }

        impl FromStr for $ty {
            type Err = UnknownChoice;
            fn from_str(s: &str) -> Result<Self, UnknownChoice> {
                $ty::ALL.iter().copied().find(|k| k.name() == s).ok_or_else(|| UnknownChoice {
                    what: $what,
                    got: s.to_string(),
                    expected: [$($name),+].join(", "),
                })
            }
        }
    };
}

/// How IPOPT gets second derivatives.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum HessianKind {
    /// The exact sparse Hessian of the Lagrangian.
    #[default]
    Exact,
    /// IPOPT's limited-memory quasi-Newton approximation.
    Lbfgs,
}

named_choice!(HessianKind, "Hessian", Exact => "exact", Lbfgs => "lbfgs");

/// Which feedback closes the loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// The planned torques only (the paper's fig. 11).
    OpenLoop,
    /// The paper's continuous-time LQR on the linear model (21) with the guidance law.
    PaperLqr,
    /// The stationary discrete LQR of the variational model at upright rest, along the plan.
    LqrRest,
    /// The time-varying discrete LQR of the variational model along the plan.
    #[default]
    Tvlqr,
    /// `Tvlqr` plus a disturbance observer whose torque-bias estimate is
    /// cancelled in the feedforward (`wip_track::observer`).
    TvlqrDob,
    /// Nonlinear MPC: at every control step a finite-horizon problem on the
    /// variational model from the measured state (`wip_track::nmpc`).
    Nmpc,
}

named_choice!(ControllerKind, "controller",
    OpenLoop => "open-loop", PaperLqr => "paper-lqr", LqrRest => "lqr-rest",
    Tvlqr => "tvlqr", TvlqrDob => "tvlqr-dob", Nmpc => "nmpc");

/// The initial guess of a solve.
///
/// In a spec: `"interpolate"`, `"consistent"` or `{"plan": "PATH"}`; in a plan
/// document (what was used) one string: `"interpolate"`, `"consistent"` or
/// `"plan:PATH"` (see [`InitKind::to_text`]).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
#[serde(rename_all = "lowercase")]
pub enum InitKind {
    /// The paper's: poses interpolated linearly between waypoints, everything else zero.
    Interpolate,
    /// A smooth path through the waypoints along their headings, with wheel rates and
    /// torques from the model: a guess that almost satisfies the dynamics.
    #[default]
    Consistent,
    /// Warm start from a saved plan (primal values and multipliers).
    Plan(PathBuf),
}

impl InitKind {
    /// The one-string form of plan documents.
    pub fn to_text(&self) -> String {
        match self {
            InitKind::Interpolate => "interpolate".into(),
            InitKind::Consistent => "consistent".into(),
            InitKind::Plan(p) => format!("plan:{}", p.display()),
        }
    }

    /// Read the one-string form back; any other text is an error.
    pub fn from_text(s: &str) -> Result<InitKind, UnknownChoice> {
        match s {
            "interpolate" => Ok(InitKind::Interpolate),
            "consistent" => Ok(InitKind::Consistent),
            s => s
                .strip_prefix("plan:")
                .map(|p| InitKind::Plan(PathBuf::from(p)))
                .ok_or_else(|| UnknownChoice {
                    what: "initial guess",
                    got: s.to_string(),
                    expected: "interpolate, consistent, plan:PATH".into(),
                }),
        }
    }
}

impl fmt::Display for InitKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(&self.to_text())
    }
}

/// serde of an optional [`InitKind`] in its one-string form (plan documents).
pub(crate) mod init_text {
    use super::*;

    pub(crate) fn serialize<S: Serializer>(v: &Option<InitKind>, s: S) -> Result<S::Ok, S::Error> {
        match v {
            Some(i) => s.serialize_str(&i.to_text()),
            None => s.serialize_none(),
        }
    }

    pub(crate) fn deserialize<'de, D: Deserializer<'de>>(
        d: D,
    ) -> Result<Option<InitKind>, D::Error> {
        Option::<String>::deserialize(d)?
            .map(|s| InitKind::from_text(&s).map_err(serde::de::Error::custom))
            .transpose()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_names_list_the_choices() {
        for &k in ControllerKind::ALL {
            assert_eq!(k.name().parse::<ControllerKind>(), Ok(k));
            assert_eq!(serde_json::to_string(&k).unwrap(), format!("\"{k}\""));
        }
        for &k in HessianKind::ALL {
            assert_eq!(k.name().parse::<HessianKind>(), Ok(k));
        }
        let e = "lqr".parse::<ControllerKind>().unwrap_err().to_string();
        assert_eq!(
            e,
            "unknown controller \"lqr\": expected one of open-loop, paper-lqr, lqr-rest, tvlqr, tvlqr-dob, nmpc"
        );
        for i in [
            InitKind::Interpolate,
            InitKind::Consistent,
            InitKind::Plan("out/a b.json".into()),
        ] {
            assert_eq!(InitKind::from_text(&i.to_text()), Ok(i));
        }
        assert!(InitKind::from_text("warm").is_err());
    }
}

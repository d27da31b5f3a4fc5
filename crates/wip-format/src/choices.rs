//! The choices that travel in documents, typed: the Hessian, the initial
//! guess and the tracking controller (the dynamics model is
//! [`wip_model::Formulation`]). Each has one serde name, the one used in
//! files and on the command line.

use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;
use std::path::PathBuf;
pub use wip_model::choice::UnknownChoice;
use wip_model::named_choice;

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

    /// The form of the command line's `--init` and the Python API's `init=`:
    /// `interpolate`, `consistent`, or else the path of a plan to warm-start from.
    pub fn from_arg(s: &str) -> InitKind {
        match s {
            "interpolate" => InitKind::Interpolate,
            "consistent" => InitKind::Consistent,
            path => InitKind::Plan(PathBuf::from(path)),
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
        fn serde_names_are_the_names<T>(all: &[T])
        where
            T: Copy + PartialEq + fmt::Debug + fmt::Display + Serialize,
            T: std::str::FromStr<Err = UnknownChoice>,
        {
            for &k in all {
                assert_eq!(k.to_string().parse::<T>(), Ok(k));
                assert_eq!(serde_json::to_string(&k).unwrap(), format!("\"{k}\""));
            }
        }
        serde_names_are_the_names(&ControllerKind::ALL);
        serde_names_are_the_names(&HessianKind::ALL);
        serde_names_are_the_names(&crate::Formulation::ALL);
        serde_names_are_the_names(&wip_model::Kinematics::ALL);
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
        assert_eq!(InitKind::from_arg("consistent"), InitKind::Consistent);
        assert_eq!(InitKind::from_arg("interpolate"), InitKind::Interpolate);
        assert_eq!(
            InitKind::from_arg("out/p.json"),
            InitKind::Plan("out/p.json".into())
        );
    }
}

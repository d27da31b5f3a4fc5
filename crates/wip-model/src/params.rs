//! Physical parameters of the robot (SI units), as named in MODEL.md.

use crate::error::ModelError;
use crate::kinematics::Kinematics;
use serde::{Deserialize, Serialize};

/// Physical parameters of the wheeled inverted pendulum (SI units).
///
/// JSON names are MODEL.md's: `rw dw mw mb b g IWyy IWzz IBxx IByy IBzz`;
/// every one is required and unknown fields are rejected. [`Params::default`]
/// is MODEL.md's small robot.
///
/// Beside the eleven numbers, [`Params::kinematics`] says which model the
/// numbers are used in (not a property of the robot: a spec gives it at its
/// top level), so that every model built from a plan's `params` is the
/// plan's own. In JSON it is `"kinematics": "rolling"`, absent for the paper's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// Wheel radius `rw` (m).
    pub rw: f64,
    /// Half the distance between the wheels `dw` (m).
    pub dw: f64,
    /// Mass of one wheel `mw` (kg).
    pub mw: f64,
    /// Body mass `mb` (kg).
    pub mb: f64,
    /// Distance from the axle to the body centre of mass `b` (m) (the paper's `l`).
    pub b: f64,
    /// Gravity `g` (m/s²).
    pub g: f64,
    /// Wheel spin inertia `IWyy` (kg m²).
    #[serde(rename = "IWyy")]
    pub i_wyy: f64,
    /// Wheel yaw inertia `IWzz` (kg m²).
    #[serde(rename = "IWzz")]
    pub i_wzz: f64,
    /// Body roll inertia `IBxx` (kg m²).
    #[serde(rename = "IBxx")]
    pub i_bxx: f64,
    /// Body pitch inertia `IByy` (kg m²).
    #[serde(rename = "IByy")]
    pub i_byy: f64,
    /// Body yaw inertia `IBzz` (kg m²).
    #[serde(rename = "IBzz")]
    pub i_bzz: f64,
    /// The wheel kinematics of the model (MODEL.md, "Kinematics"); not one
    /// of the eleven physical parameters ([`Params::fields`] leaves it out).
    #[serde(default, skip_serializing_if = "Kinematics::is_paper")]
    pub kinematics: Kinematics,
}

/// Some of the robot's parameters, the others to be taken from a base robot
/// (usually [`Params::default`], MODEL.md's robot): what a spec's `"params"`
/// and a `wip step` line's `"params"` hold. JSON names as in [`Params`];
/// unknown fields are rejected with the list of known ones.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamOverrides {
    /// Wheel radius `rw` (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rw: Option<f64>,
    /// Half the distance between the wheels `dw` (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dw: Option<f64>,
    /// Mass of one wheel `mw` (kg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mw: Option<f64>,
    /// Body mass `mb` (kg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mb: Option<f64>,
    /// Axle to the body's centre of mass `b` (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub b: Option<f64>,
    /// Gravity `g` (m/s²).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub g: Option<f64>,
    /// Wheel spin inertia `IWyy` (kg m²).
    #[serde(rename = "IWyy", default, skip_serializing_if = "Option::is_none")]
    pub i_wyy: Option<f64>,
    /// Wheel yaw inertia `IWzz` (kg m²).
    #[serde(rename = "IWzz", default, skip_serializing_if = "Option::is_none")]
    pub i_wzz: Option<f64>,
    /// Body roll inertia `IBxx` (kg m²).
    #[serde(rename = "IBxx", default, skip_serializing_if = "Option::is_none")]
    pub i_bxx: Option<f64>,
    /// Body pitch inertia `IByy` (kg m²).
    #[serde(rename = "IByy", default, skip_serializing_if = "Option::is_none")]
    pub i_byy: Option<f64>,
    /// Body yaw inertia `IBzz` (kg m²).
    #[serde(rename = "IBzz", default, skip_serializing_if = "Option::is_none")]
    pub i_bzz: Option<f64>,
}

impl From<Params> for ParamOverrides {
    /// Every field given.
    fn from(p: Params) -> Self {
        ParamOverrides {
            rw: Some(p.rw),
            dw: Some(p.dw),
            mw: Some(p.mw),
            mb: Some(p.mb),
            b: Some(p.b),
            g: Some(p.g),
            i_wyy: Some(p.i_wyy),
            i_wzz: Some(p.i_wzz),
            i_bxx: Some(p.i_bxx),
            i_byy: Some(p.i_byy),
            i_bzz: Some(p.i_bzz),
        }
    }
}

impl ParamOverrides {
    fn slots(&self) -> [(&'static str, Option<f64>); 11] {
        [
            ("rw", self.rw),
            ("dw", self.dw),
            ("mw", self.mw),
            ("mb", self.mb),
            ("b", self.b),
            ("g", self.g),
            ("IWyy", self.i_wyy),
            ("IWzz", self.i_wzz),
            ("IBxx", self.i_bxx),
            ("IByy", self.i_byy),
            ("IBzz", self.i_bzz),
        ]
    }

    /// `base` with the given fields replaced (not validated); the kinematics is `base`'s.
    pub fn over(&self, base: Params) -> Params {
        Params {
            kinematics: base.kinematics,
            rw: self.rw.unwrap_or(base.rw),
            dw: self.dw.unwrap_or(base.dw),
            mw: self.mw.unwrap_or(base.mw),
            mb: self.mb.unwrap_or(base.mb),
            b: self.b.unwrap_or(base.b),
            g: self.g.unwrap_or(base.g),
            i_wyy: self.i_wyy.unwrap_or(base.i_wyy),
            i_wzz: self.i_wzz.unwrap_or(base.i_wzz),
            i_bxx: self.i_bxx.unwrap_or(base.i_bxx),
            i_byy: self.i_byy.unwrap_or(base.i_byy),
            i_bzz: self.i_bzz.unwrap_or(base.i_bzz),
        }
    }

    /// The JSON names of the fields not given (taken from the base robot).
    pub fn missing(&self) -> Vec<&'static str> {
        self.slots()
            .into_iter()
            .filter_map(|(n, v)| v.is_none().then_some(n))
            .collect()
    }

    /// MODEL.md's robot with these fields replaced, validated.
    pub fn resolve(&self) -> Result<Params, ModelError> {
        let p = self.over(Params::default());
        p.validate()?;
        Ok(p)
    }

    /// Parse overrides from JSON (MODEL.md's names, any subset).
    pub fn from_json_str(s: &str) -> Result<ParamOverrides, ModelError> {
        serde_json::from_str(s).map_err(|e| ModelError::Json(e.into()))
    }
}

impl Default for Params {
    /// MODEL.md's default robot.
    fn default() -> Self {
        Params {
            rw: 0.0331,
            dw: 0.049,
            mw: 0.028,
            mb: 0.277,
            b: 0.04867,
            g: 9.81,
            i_wyy: 7.411e-6,
            i_wzz: 4.957e-6,
            i_bxx: 5.43108e-4,
            i_byy: 4.81457e-4,
            i_bzz: 1.53951e-4,
            kinematics: Kinematics::Paper,
        }
    }
}

/// Largest magnitude of a parameter (SI units: m, kg, kg m², m/s²). A
/// Segway-like robot's are far below; beyond it the dynamics overflow (a
/// body mass of 1e300 kg made the first evaluation infinite) instead of
/// being refused with the parameter's name.
pub const MAX_PARAM: f64 = 1e6;

impl Params {
    /// Check MODEL.md's admissibility conditions; the error names the first bad field.
    ///
    /// All finite and at most [`MAX_PARAM`] in magnitude; `mb, mw, rw, dw, b > 0`;
    /// `g ≥ 0`; inertias `≥ 0` with `IWyy > 0` (so that ξ(α) = rw² Iθ(α)/dw² +
    /// IWyy is invertible).
    pub fn validate(&self) -> Result<(), ModelError> {
        let bad = |field, value, requirement| {
            Err(ModelError::InvalidParam {
                field,
                value,
                requirement,
            })
        };
        for (field, value) in self.fields() {
            if !value.is_finite() {
                return bad(field, value, "finite");
            }
            if value.abs() > MAX_PARAM {
                return bad(field, value, "at most 1e6 in SI units");
            }
        }
        for (field, value) in [
            ("rw", self.rw),
            ("dw", self.dw),
            ("mw", self.mw),
            ("mb", self.mb),
            ("b", self.b),
            ("IWyy", self.i_wyy),
        ] {
            if value <= 0.0 {
                return bad(field, value, "positive");
            }
        }
        for (field, value) in [
            ("g", self.g),
            ("IWzz", self.i_wzz),
            ("IBxx", self.i_bxx),
            ("IByy", self.i_byy),
            ("IBzz", self.i_bzz),
        ] {
            if value < 0.0 {
                return bad(field, value, "non-negative");
            }
        }
        Ok(())
    }

    /// Parse parameters from JSON (MODEL.md's field names) and validate them.
    pub fn from_json_str(s: &str) -> Result<Params, ModelError> {
        let p: Params = serde_json::from_str(s).map_err(|e| ModelError::Json(e.into()))?;
        p.validate()?;
        Ok(p)
    }

    /// `(JSON name, value)` of every field, in declaration order.
    pub fn fields(&self) -> [(&'static str, f64); 11] {
        [
            ("rw", self.rw),
            ("dw", self.dw),
            ("mw", self.mw),
            ("mb", self.mb),
            ("b", self.b),
            ("g", self.g),
            ("IWyy", self.i_wyy),
            ("IWzz", self.i_wzz),
            ("IBxx", self.i_bxx),
            ("IByy", self.i_byy),
            ("IBzz", self.i_bzz),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_replace_only_the_given_fields_and_name_unknown_ones() {
        let o = ParamOverrides::from_json_str(r#"{"rw": 0.03, "IBzz": 2e-4}"#).unwrap();
        let p = o.resolve().unwrap();
        assert_eq!(p.rw, 0.03);
        assert_eq!(p.i_bzz, 2e-4);
        assert_eq!(
            Params {
                rw: 0.03,
                i_bzz: 2e-4,
                ..Params::default()
            },
            p
        );
        assert_eq!(o.missing().len(), 9);
        assert!(!o.missing().contains(&"rw") && o.missing().contains(&"IWyy"));
        let all = ParamOverrides::from(Params::default());
        assert!(all.missing().is_empty());
        assert_eq!(all.resolve().unwrap(), Params::default());
        let e = ParamOverrides::from_json_str(r#"{"radius": 0.03}"#)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("unknown field `radius`") && e.contains("`IWyy`"),
            "{e}"
        );
        let e = ParamOverrides::from_json_str(r#"{"IWyy": 0}"#)
            .unwrap()
            .resolve()
            .unwrap_err()
            .to_string();
        assert!(e.contains("`IWyy`") && e.contains("positive"), "{e}");
    }
}

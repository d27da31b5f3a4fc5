//! Physical parameters of the robot (SI units), as named in MODEL.md.

use crate::error::ModelError;
use serde::{Deserialize, Serialize};

/// Physical parameters of the wheeled inverted pendulum (SI units).
///
/// JSON names are MODEL.md's: `rw dw mw mb b g IWyy IWzz IBxx IByy IBzz`;
/// every field is required and unknown fields are rejected. [`Params::default`]
/// is MODEL.md's small robot.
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
        }
    }
}

impl Params {
    /// Check MODEL.md's admissibility conditions; the error names the first bad field.
    ///
    /// All finite; `mb, mw, rw, dw, b > 0`; `g ≥ 0`; inertias `≥ 0` with `IWyy > 0`
    /// (so that ξ(α) = rw² Iθ(α)/dw² + IWyy is invertible).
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

//! A robot's eleven parameters from simple shapes: wheels as discs or rings,
//! the body as a box or an upright cylinder (what `wip robot` reads).
//!
//! The inertias are those of uniform solids about their own centres of mass,
//! in the axes MODEL.md's parameters use: body x forward, y along the axle,
//! z up the body at α = 0; a wheel's spin axis is the axle (`IWyy`), `IWzz`
//! is about a diameter.
//!
//! ```
//! use wip_model::geometry::{Body, RobotGeometry, Wheel};
//!
//! let robot = RobotGeometry {
//!     wheels: Wheel::Disc { radius: 0.08, mass: 0.5, width: 0.0 },
//!     half_track: 0.15,
//!     body: Body::Box { mass: 4.0, com_height: 0.25, depth: 0.12, width: 0.26, height: 0.5 },
//!     g: 9.81,
//! };
//! let p = robot.params().unwrap();
//! assert_eq!((p.rw, p.dw, p.mb, p.b), (0.08, 0.15, 4.0, 0.25));
//! assert!((p.i_wyy - 0.5 * 0.5 * 0.08 * 0.08).abs() < 1e-15); // ½ m r²
//! ```

use crate::params::Params;
use serde::{Deserialize, Serialize};

/// Standard gravity (m/s²), the default of [`RobotGeometry::g`].
pub const STANDARD_GRAVITY: f64 = 9.81;

fn standard_gravity() -> f64 {
    STANDARD_GRAVITY
}

/// A robot described by its shapes (SI units). JSON:
/// `{"wheels": {"shape": "disc", "radius": 0.08, "mass": 0.5, "width": 0.03},
///   "half_track": 0.15,
///   "body": {"shape": "box", "mass": 4, "com_height": 0.25, "depth": 0.12, "width": 0.26, "height": 0.5},
///   "g": 9.81}` (`g` optional).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotGeometry {
    /// Each of the two wheels.
    pub wheels: Wheel,
    /// Half the distance between the wheels' mid-planes, `dw` (m).
    pub half_track: f64,
    /// The body (everything but the wheels).
    pub body: Body,
    /// Gravity (m/s²; default 9.81).
    #[serde(default = "standard_gravity")]
    pub g: f64,
}

/// A wheel: a uniform disc (a solid cylinder of the given width), or a ring.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "lowercase", deny_unknown_fields)]
pub enum Wheel {
    /// A solid disc: `IWyy = ½ m r²`, `IWzz = m (3 r² + w²)/12`.
    Disc {
        /// Radius `r` (m), the wheel radius `rw`.
        radius: f64,
        /// Mass of one wheel (kg).
        mass: f64,
        /// Width along the axle `w` (m; default 0, a thin disc).
        #[serde(default)]
        width: f64,
    },
    /// A ring (a tyre on a light hub) between `inner_radius` and `radius`:
    /// `IWyy = ½ m (r² + r_i²)`, `IWzz = m (3 (r² + r_i²) + w²)/12`; a thin
    /// ring (`inner_radius` = `radius`, the default) has `IWyy = m r²`.
    Ring {
        /// Outer radius `r` (m), the wheel radius `rw`.
        radius: f64,
        /// Mass of one wheel (kg).
        mass: f64,
        /// Inner radius `r_i` (m; default `radius`, a thin ring).
        #[serde(default)]
        inner_radius: Option<f64>,
        /// Width along the axle `w` (m; default 0).
        #[serde(default)]
        width: f64,
    },
}

/// The body: a uniform box or an upright cylinder, with its centre of mass
/// `com_height` above the axle (`b`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "lowercase", deny_unknown_fields)]
pub enum Body {
    /// A box `depth × width × height` (x forward, y along the axle, z up):
    /// `IBxx = m (w² + h²)/12`, `IByy = m (d² + h²)/12`, `IBzz = m (d² + w²)/12`.
    Box {
        /// Mass (kg).
        mass: f64,
        /// Axle to the centre of mass (m).
        com_height: f64,
        /// Extent along x, forward (m).
        depth: f64,
        /// Extent along y, the axle (m).
        width: f64,
        /// Extent along z, up (m).
        height: f64,
    },
    /// A cylinder with a vertical axis: `IBxx = IByy = m (3 r² + h²)/12`, `IBzz = ½ m r²`.
    Cylinder {
        /// Mass (kg).
        mass: f64,
        /// Axle to the centre of mass (m).
        com_height: f64,
        /// Radius (m).
        radius: f64,
        /// Height (m).
        height: f64,
    },
}

/// A shape that no robot can have; the field is the JSON path (`body.mass`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`{field}` = {value} is invalid: it must be {requirement}")]
pub struct GeometryError {
    /// JSON path of the bad number (`wheels.radius`).
    pub field: &'static str,
    /// Its value.
    pub value: f64,
    /// What it must satisfy.
    pub requirement: &'static str,
}

fn check(field: &'static str, value: f64, positive: bool) -> Result<f64, GeometryError> {
    let ok = value.is_finite() && if positive { value > 0.0 } else { value >= 0.0 };
    if ok {
        Ok(value)
    } else {
        Err(GeometryError {
            field,
            value,
            requirement: if positive {
                "a positive finite number"
            } else {
                "a non-negative finite number"
            },
        })
    }
}

impl Wheel {
    /// `(radius, mass, IWyy, IWzz)`, checked.
    fn inertias(&self) -> Result<(f64, f64, f64, f64), GeometryError> {
        match *self {
            Wheel::Disc {
                radius,
                mass,
                width,
            } => {
                let r = check("wheels.radius", radius, true)?;
                let m = check("wheels.mass", mass, true)?;
                let w = check("wheels.width", width, false)?;
                Ok((r, m, 0.5 * m * r * r, m * (3.0 * r * r + w * w) / 12.0))
            }
            Wheel::Ring {
                radius,
                mass,
                inner_radius,
                width,
            } => {
                let r = check("wheels.radius", radius, true)?;
                let m = check("wheels.mass", mass, true)?;
                let w = check("wheels.width", width, false)?;
                let ri = check("wheels.inner_radius", inner_radius.unwrap_or(r), false)?;
                if ri > r {
                    return Err(GeometryError {
                        field: "wheels.inner_radius",
                        value: ri,
                        requirement: "at most the outer radius",
                    });
                }
                let s = r * r + ri * ri;
                Ok((r, m, 0.5 * m * s, m * (3.0 * s + w * w) / 12.0))
            }
        }
    }
}

impl Body {
    /// `(mass, com_height, IBxx, IByy, IBzz)`, checked.
    fn inertias(&self) -> Result<(f64, f64, f64, f64, f64), GeometryError> {
        match *self {
            Body::Box {
                mass,
                com_height,
                depth,
                width,
                height,
            } => {
                let m = check("body.mass", mass, true)?;
                let b = check("body.com_height", com_height, true)?;
                let d = check("body.depth", depth, true)?;
                let w = check("body.width", width, true)?;
                let h = check("body.height", height, true)?;
                let i = |a: f64, c: f64| m * (a * a + c * c) / 12.0;
                Ok((m, b, i(w, h), i(d, h), i(d, w)))
            }
            Body::Cylinder {
                mass,
                com_height,
                radius,
                height,
            } => {
                let m = check("body.mass", mass, true)?;
                let b = check("body.com_height", com_height, true)?;
                let r = check("body.radius", radius, true)?;
                let h = check("body.height", height, true)?;
                let side = m * (3.0 * r * r + h * h) / 12.0;
                Ok((m, b, side, side, 0.5 * m * r * r))
            }
        }
    }
}

impl RobotGeometry {
    /// The eleven parameters (paper kinematics: a spec chooses the
    /// kinematics), validated; the error names the first bad field.
    pub fn params(&self) -> Result<Params, GeometryError> {
        let (rw, mw, i_wyy, i_wzz) = self.wheels.inertias()?;
        let (mb, b, i_bxx, i_byy, i_bzz) = self.body.inertias()?;
        let p = Params {
            rw,
            dw: check("half_track", self.half_track, true)?,
            mw,
            mb,
            b,
            g: check("g", self.g, false)?,
            i_wyy,
            i_wzz,
            i_bxx,
            i_byy,
            i_bzz,
            ..Params::default()
        };
        // Within MODEL.md's limits too (magnitudes at most 1e6 in SI units).
        if let Err(crate::ModelError::InvalidParam { field, value, .. }) = p.validate() {
            return Err(GeometryError {
                field: geometry_field(field),
                value,
                requirement: "at most 1e6 in SI units, as MODEL.md's parameters",
            });
        }
        Ok(p)
    }
}

/// The geometry's field a parameter comes from.
fn geometry_field(param: &str) -> &'static str {
    match param {
        "rw" => "wheels.radius",
        "mw" => "wheels.mass",
        "IWyy" | "IWzz" => "wheels",
        "dw" => "half_track",
        "mb" => "body.mass",
        "b" => "body.com_height",
        "g" => "g",
        _ => "body",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inertias_are_the_textbook_solids() {
        // Hand-computed: a 0.5 kg disc of radius 0.08 m, 0.03 m wide:
        // IWyy = ½ 0.5 0.0064 = 0.0016, IWzz = 0.5 (0.0192 + 0.0009)/12 = 8.375e-4.
        // A 4 kg box 0.12 × 0.26 × 0.5 m: IBxx = 4 (0.0676 + 0.25)/12 = 0.105866…,
        // IByy = 4 (0.0144 + 0.25)/12 = 0.088133…, IBzz = 4 (0.0144 + 0.0676)/12 = 0.027333….
        let robot = RobotGeometry {
            wheels: Wheel::Disc {
                radius: 0.08,
                mass: 0.5,
                width: 0.03,
            },
            half_track: 0.15,
            body: Body::Box {
                mass: 4.0,
                com_height: 0.25,
                depth: 0.12,
                width: 0.26,
                height: 0.5,
            },
            g: 9.81,
        };
        let p = robot.params().unwrap();
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-15 * b.abs().max(1e-3);
        assert!(close(p.i_wyy, 0.0016) && close(p.i_wzz, 8.375e-4), "{p:?}");
        assert!(close(p.i_bxx, 0.3176 / 3.0), "{}", p.i_bxx);
        assert!(close(p.i_byy, 0.2644 / 3.0), "{}", p.i_byy);
        assert!(close(p.i_bzz, 0.082 / 3.0), "{}", p.i_bzz);
        assert_eq!(
            (p.rw, p.dw, p.mw, p.mb, p.b, p.g),
            (0.08, 0.15, 0.5, 4.0, 0.25, 9.81)
        );
        // A thin ring has all its mass at the rim: IWyy = m r², IWzz = ½ m r².
        let ring = RobotGeometry {
            wheels: Wheel::Ring {
                radius: 0.1,
                mass: 0.2,
                inner_radius: None,
                width: 0.0,
            },
            ..robot
        };
        let p = ring.params().unwrap();
        assert!(close(p.i_wyy, 0.002) && close(p.i_wzz, 0.001), "{p:?}");
        // A ring down to the axle is a disc.
        let full = Wheel::Ring {
            radius: 0.1,
            mass: 0.2,
            inner_radius: Some(0.0),
            width: 0.02,
        };
        let disc = Wheel::Disc {
            radius: 0.1,
            mass: 0.2,
            width: 0.02,
        };
        let (a, b) = (full.inertias().unwrap(), disc.inertias().unwrap());
        assert!(close(a.2, b.2) && close(a.3, b.3), "{a:?} {b:?}");
        // An upright 3 kg cylinder, r 0.1 m, 0.4 m tall: IBzz = ½ 3 0.01 = 0.015,
        // IBxx = IByy = 3 (0.03 + 0.16)/12 = 0.0475.
        let cyl = RobotGeometry {
            body: Body::Cylinder {
                mass: 3.0,
                com_height: 0.2,
                radius: 0.1,
                height: 0.4,
            },
            ..robot
        };
        let p = cyl.params().unwrap();
        assert!(close(p.i_bzz, 0.015) && close(p.i_bxx, 0.0475) && close(p.i_byy, 0.0475));
    }

    #[test]
    fn json_is_read_with_defaults_and_bad_shapes_are_named() {
        let g: RobotGeometry = serde_json::from_str(
            r#"{"wheels": {"shape": "ring", "radius": 0.1, "mass": 0.2},
                "half_track": 0.2,
                "body": {"shape": "cylinder", "mass": 3, "com_height": 0.2, "radius": 0.1, "height": 0.4}}"#,
        )
        .unwrap();
        assert_eq!(g.g, STANDARD_GRAVITY);
        assert!(matches!(
            g.wheels,
            Wheel::Ring {
                inner_radius: None,
                width,
                ..
            } if width == 0.0
        ));
        for (json, field) in [
            (
                r#"{"shape": "disc", "radius": -0.1, "mass": 0.2}"#,
                "wheels.radius",
            ),
            (
                r#"{"shape": "disc", "radius": 0.1, "mass": 0}"#,
                "wheels.mass",
            ),
            (
                r#"{"shape": "ring", "radius": 0.1, "mass": 0.2, "inner_radius": 0.2}"#,
                "wheels.inner_radius",
            ),
        ] {
            let robot = RobotGeometry {
                wheels: serde_json::from_str(json).unwrap(),
                ..g
            };
            assert_eq!(robot.params().unwrap_err().field, field, "{json}");
        }
        let huge = RobotGeometry {
            half_track: 2e6,
            ..g
        };
        assert_eq!(huge.params().unwrap_err().field, "half_track");
        let e = serde_json::from_str::<Wheel>(
            r#"{"shape": "disc", "radius": 0.1, "mass": 1, "rim": 2}"#,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("unknown field `rim`"), "{e}");
        let e = serde_json::from_str::<Body>(r#"{"shape": "sphere", "mass": 1}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`box`") && e.contains("`cylinder`"), "{e}");
    }
}

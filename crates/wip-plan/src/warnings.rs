//! What a valid spec may still get wrong without meaning to: typed warnings,
//! found while validating ([`crate::Spec::warnings`]) or when choosing the
//! linear solver ([`crate::choose_linear_solver`]). The command line prints
//! them; a program matches on them.

use crate::spec::LinearSolverKind;
use std::fmt;
use wip_format::num::short;

/// Where a linear solver was chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolverSource {
    /// The command line (`--linear-solver`) or [`crate::PlanSettings::linear_solver`].
    CommandLine,
    /// The spec's `solver.options.linear_solver`.
    SpecOption,
    /// The spec's `solver.linear_solver`.
    SpecField,
}

impl SolverSource {
    fn name(self) -> &'static str {
        match self {
            SolverSource::CommandLine => "--linear-solver",
            SolverSource::SpecOption => "solver.options.linear_solver",
            SolverSource::SpecField => "solver.linear_solver",
        }
    }
}

/// A warning about a valid spec.
#[derive(Debug, Clone, PartialEq)]
pub enum SpecWarning {
    /// The spec gives its own robot but leaves these bounds out: they are
    /// the default 0.3 kg robot's, which may not fit it.
    DefaultBounds {
        /// The bounds taken from the default robot (`tau_max`, ...).
        defaulted: Vec<&'static str>,
        /// Their values.
        bounds: crate::Bounds,
    },
    /// Two places name different linear solvers: `chosen` (from `source`)
    /// is used, by the rule of [`crate::choose_linear_solver`].
    LinearSolverDisagrees {
        /// The solver used.
        chosen: LinearSolverKind,
        /// Where it was named.
        source: SolverSource,
        /// The other choices, ignored.
        ignored: Vec<(SolverSource, LinearSolverKind)>,
    },
    /// A pinned heading was taken in another winding (a multiple of a full
    /// turn away), the one nearest the path's own heading there.
    HeadingRewound {
        /// The field (`goal.theta_deg`).
        field: String,
        /// The heading as given (rad).
        given: f64,
        /// The heading used (rad).
        used: f64,
    },
    /// `heading_winding: "exact"` keeps a pinned heading that is full turns
    /// away from the winding nearest the path's own heading: the plan turns
    /// that much more.
    ExtraTurns {
        /// The field.
        field: String,
        /// The heading as given and used (rad).
        given: f64,
        /// The nearest winding (rad).
        nearest: f64,
    },
    /// The straight way between two pinned poses runs through a gap
    /// between two obstacles narrower than the robot.
    NarrowGap(crate::gaps::NarrowGap),
    /// A waypoint's position tolerance cannot bind: no motion within the
    /// bounds gets that far from the waypoint at its time; its row is left out.
    ToleranceNeverBinds {
        /// The field (`waypoints[1].tolerance.position`).
        field: String,
        /// The tolerance (m).
        tolerance: f64,
        /// The farthest the robot can be from the waypoint at its time (m).
        reach: f64,
    },
}

fn degrees(rad: f64) -> String {
    format!("{}°", short(rad.to_degrees()))
}

/// The warning of bounds left out on a robot of one's own.
fn default_bounds_text(defaulted: &[&str], bounds: &crate::Bounds) -> String {
    let values: Vec<String> = defaulted
        .iter()
        .map(|&n| match n {
            "tau_max" => format!("tau_max {} N m", short(bounds.tau_max)),
            "v_max" => format!("v_max {} rad/s", short(bounds.v_max)),
            _ => format!("alpha_max {} rad", short(bounds.alpha_max)),
        })
        .collect();
    format!(
        "bounds: the spec gives its own robot (`params`) but not {}: the default \
         0.3 kg robot's are used ({}), which may not fit this robot; give \
         `bounds` for it",
        defaulted
            .iter()
            .map(|n| format!("`{n}`"))
            .collect::<Vec<_>>()
            .join(", "),
        values.join(", ")
    )
}

impl fmt::Display for SpecWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SpecWarning::DefaultBounds { defaulted, bounds } => {
                f.write_str(&default_bounds_text(defaulted, bounds))
            }
            SpecWarning::LinearSolverDisagrees {
                chosen,
                source,
                ignored,
            } => {
                let others: Vec<String> = ignored
                    .iter()
                    .map(|(s, k)| format!("{} says {}", s.name(), k.name()))
                    .collect();
                write!(
                    f,
                    "linear solver: {} says {}, used ({} wins; {} is ignored)",
                    source.name(),
                    chosen.name(),
                    source.name(),
                    others.join(", ")
                )
            }
            SpecWarning::HeadingRewound { field, given, used } => write!(
                f,
                "{field}: {} is taken as {}, the winding nearest the path's own heading \
                 (headings are angles; \"heading_winding\": \"exact\" keeps them as written)",
                degrees(*given),
                degrees(*used)
            ),
            SpecWarning::ExtraTurns {
                field,
                given,
                nearest,
            } => write!(
                f,
                "{field}: {} is kept as written (\"heading_winding\": \"exact\"): {} more \
                 than the winding nearest the path's own heading, {}",
                degrees(*given),
                degrees(given - nearest),
                degrees(*nearest)
            ),
            SpecWarning::NarrowGap(g) => write!(f, "{g}"),
            SpecWarning::ToleranceNeverBinds {
                field,
                tolerance,
                reach,
            } => write!(
                f,
                "{field}: {} m cannot bind: within the bounds the robot is never more than \
                 {} m from the waypoint at its time, so the waypoint's position is free and \
                 its row is left out",
                short(*tolerance),
                short(*reach)
            ),
        }
    }
}

//! The raw IPOPT options a spec may set (`solver.options`): an allow-list.
//!
//! Only the options of [`ALLOWED_OPTIONS`] are accepted, each with its type
//! (real number, integer or one of some words) and the range this planner
//! accepts, which lies inside IPOPT 3.11.9's own. Every other name is
//! refused, with the reason where one is known ([`REFUSAL_REASONS`]): an
//! option that names a file, loads a library (`linear_system_scaling`'s
//! `mc19` makes IPOPT `dlopen("libhsl.so")` from the library search path),
//! would give IPOPT wrong derivatives, or has no meaning for this planner.
//! A list of names IPOPT should not get could never keep up with IPOPT's
//! options; a list of those known to be harmless can.
//!
//! The tables of docs/CONTRACTS.md and the README are [`options_table`]'s
//! output (a test compares them).

/// One end of a real option's range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Limit {
    /// The value may equal it.
    Inclusive(f64),
    /// The value must differ from it.
    Exclusive(f64),
}

impl Limit {
    fn value(self) -> f64 {
        match self {
            Limit::Inclusive(v) | Limit::Exclusive(v) => v,
        }
    }
}

/// What values an option takes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OptionKind {
    /// A finite real number within the limits (lower, upper).
    Real(Limit, Limit),
    /// A whole number within `[min, max]` (IPOPT's integers are 32-bit).
    Integer(i32, i32),
    /// One of these words.
    Text(&'static [&'static str]),
}

/// An IPOPT option a spec may set, with its values and what it is for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AllowedOption {
    /// IPOPT's name.
    pub name: &'static str,
    /// Its values.
    pub kind: OptionKind,
    /// The group it is listed under (IPOPT's documentation's).
    pub group: &'static str,
    /// Why its range is narrower than IPOPT's, when it is (else empty).
    pub note: &'static str,
}

/// `yes` or `no`.
const YES_NO: &[&str] = &["yes", "no"];
/// The largest real most ranges allow: IPOPT's own defaults reach 1e20.
const BIG: f64 = 1e20;
/// What the planner's infinite bounds are ([`crate::transcription::INF`]).
const INF: f64 = 1e19;

use Limit::{Exclusive as Ex, Inclusive as In};
use OptionKind::{Integer, Real, Text};

const fn opt(name: &'static str, group: &'static str, kind: OptionKind) -> AllowedOption {
    AllowedOption {
        name,
        kind,
        group,
        note: "",
    }
}

const fn noted(
    name: &'static str,
    group: &'static str,
    kind: OptionKind,
    note: &'static str,
) -> AllowedOption {
    AllowedOption {
        name,
        kind,
        group,
        note,
    }
}

const MAX: i32 = i32::MAX;
const POS: OptionKind = Real(Ex(0.0), In(BIG));
const NONNEG: OptionKind = Real(In(0.0), In(BIG));
const FRACTION: OptionKind = Real(Ex(0.0), Ex(1.0));
const HALF: OptionKind = Real(Ex(0.0), In(0.5));
const COUNT: OptionKind = Integer(0, MAX);

const TERMINATION: &str = "termination";
const OUTPUT: &str = "output";
const SCALING: &str = "scaling";
const NLP: &str = "NLP";
const INIT: &str = "initialisation";
const BARRIER: &str = "barrier parameter";
const LINE_SEARCH: &str = "line search";
const WARM: &str = "warm start";
const LINEAR: &str = "linear solver";
const PERTURBATION: &str = "Hessian perturbation";
const RESTORATION: &str = "restoration phase";
const QUASI_NEWTON: &str = "quasi-Newton";

/// Every IPOPT option a spec may set, by group.
pub const ALLOWED_OPTIONS: &[AllowedOption] = &[
    opt("tol", TERMINATION, POS),
    opt("max_iter", TERMINATION, COUNT),
    noted(
        "max_cpu_time",
        TERMINATION,
        Real(Ex(0.0), In(crate::spec::MAX_TIME_LIMIT)),
        "at most 1e6 s, as `solver.time_limit`",
    ),
    opt("dual_inf_tol", TERMINATION, POS),
    opt("constr_viol_tol", TERMINATION, POS),
    opt("compl_inf_tol", TERMINATION, POS),
    opt("acceptable_tol", TERMINATION, POS),
    opt("acceptable_iter", TERMINATION, COUNT),
    opt("acceptable_dual_inf_tol", TERMINATION, POS),
    opt("acceptable_constr_viol_tol", TERMINATION, POS),
    opt("acceptable_compl_inf_tol", TERMINATION, POS),
    opt("acceptable_obj_change_tol", TERMINATION, NONNEG),
    opt("diverging_iterates_tol", TERMINATION, POS),
    opt("mu_target", TERMINATION, NONNEG),
    opt("s_max", TERMINATION, POS),
    opt("print_level", OUTPUT, Integer(0, 12)),
    opt("print_frequency_iter", OUTPUT, Integer(1, MAX)),
    opt("print_frequency_time", OUTPUT, NONNEG),
    opt("print_user_options", OUTPUT, Text(YES_NO)),
    opt("print_timing_statistics", OUTPUT, Text(YES_NO)),
    opt("print_info_string", OUTPUT, Text(YES_NO)),
    opt("inf_pr_output", OUTPUT, Text(&["original", "internal"])),
    opt("sb", OUTPUT, Text(YES_NO)),
    noted(
        "option_file_name",
        OUTPUT,
        Text(&[""]),
        "only \"\", read no options file (what a plan records): another name makes \
         IPOPT read options from that file; give them in `solver.options`",
    ),
    noted(
        "nlp_scaling_method",
        SCALING,
        Text(&["gradient-based", "none"]),
        "`equilibration-based` runs HSL's MC19, which IPOPT loads from libhsl.so; \
         `user-scaling` needs scaling factors the planner does not give",
    ),
    noted(
        "obj_scaling_factor",
        SCALING,
        Real(In(1e-20), In(BIG)),
        "positive: a negative factor maximises the objective",
    ),
    opt("nlp_scaling_max_gradient", SCALING, POS),
    opt("nlp_scaling_obj_target_gradient", SCALING, NONNEG),
    opt("nlp_scaling_constr_target_gradient", SCALING, NONNEG),
    opt("nlp_scaling_min_value", SCALING, Real(In(0.0), In(1.0))),
    noted(
        "nlp_lower_bound_inf",
        NLP,
        Real(In(-INF), In(-INF)),
        "only −1e19: the planner's infinite bounds are ±1e19, and its finite ones \
         (squared clearances) reach 4e12",
    ),
    noted(
        "nlp_upper_bound_inf",
        NLP,
        Real(In(INF), In(INF)),
        "only 1e19, as `nlp_lower_bound_inf`",
    ),
    opt(
        "fixed_variable_treatment",
        NLP,
        Text(&["make_parameter", "make_constraint", "relax_bounds"]),
    ),
    opt("bound_relax_factor", NLP, Real(In(0.0), In(1.0))),
    opt("honor_original_bounds", NLP, Text(YES_NO)),
    opt("check_derivatives_for_naninf", NLP, Text(YES_NO)),
    opt("kappa_d", NLP, NONNEG),
    opt("bound_push", INIT, POS),
    opt("bound_frac", INIT, HALF),
    opt("slack_bound_push", INIT, POS),
    opt("slack_bound_frac", INIT, HALF),
    opt("constr_mult_init_max", INIT, NONNEG),
    opt("bound_mult_init_val", INIT, POS),
    opt(
        "bound_mult_init_method",
        INIT,
        Text(&["constant", "mu-based"]),
    ),
    opt("least_square_init_primal", INIT, Text(YES_NO)),
    opt("least_square_init_duals", INIT, Text(YES_NO)),
    opt("mu_strategy", BARRIER, Text(&["monotone", "adaptive"])),
    opt(
        "mu_oracle",
        BARRIER,
        Text(&["quality-function", "probing", "loqo"]),
    ),
    opt(
        "fixed_mu_oracle",
        BARRIER,
        Text(&["average_compl", "quality-function", "probing", "loqo"]),
    ),
    opt(
        "adaptive_mu_globalization",
        BARRIER,
        Text(&["obj-constr-filter", "kkt-error", "never-monotone-mode"]),
    ),
    opt("adaptive_mu_kkterror_red_iters", BARRIER, COUNT),
    opt("adaptive_mu_kkterror_red_fact", BARRIER, FRACTION),
    opt("adaptive_mu_monotone_init_factor", BARRIER, POS),
    opt("filter_margin_fact", BARRIER, FRACTION),
    opt("filter_max_margin", BARRIER, POS),
    opt("mu_init", BARRIER, POS),
    opt("mu_max_fact", BARRIER, POS),
    opt("mu_max", BARRIER, POS),
    opt("mu_min", BARRIER, POS),
    opt("barrier_tol_factor", BARRIER, POS),
    opt("mu_linear_decrease_factor", BARRIER, FRACTION),
    opt(
        "mu_superlinear_decrease_power",
        BARRIER,
        Real(Ex(1.0), Ex(2.0)),
    ),
    opt("tau_min", BARRIER, FRACTION),
    opt("sigma_max", BARRIER, POS),
    opt("sigma_min", BARRIER, NONNEG),
    opt("quality_function_max_section_steps", BARRIER, COUNT),
    opt("alpha_red_factor", LINE_SEARCH, FRACTION),
    opt("accept_every_trial_step", LINE_SEARCH, Text(YES_NO)),
    opt("accept_after_max_steps", LINE_SEARCH, Integer(-1, MAX)),
    opt(
        "alpha_for_y",
        LINE_SEARCH,
        Text(&[
            "primal",
            "bound-mult",
            "min",
            "max",
            "full",
            "min-dual-infeas",
            "safer-min-dual-infeas",
            "primal-and-full",
            "dual-and-full",
            "acceptor",
        ]),
    ),
    opt("alpha_for_y_tol", LINE_SEARCH, NONNEG),
    opt("tiny_step_tol", LINE_SEARCH, NONNEG),
    opt("tiny_step_y_tol", LINE_SEARCH, NONNEG),
    opt("watchdog_shortened_iter_trigger", LINE_SEARCH, COUNT),
    opt("watchdog_trial_iter_max", LINE_SEARCH, Integer(1, MAX)),
    opt("max_soc", LINE_SEARCH, COUNT),
    opt("kappa_soc", LINE_SEARCH, POS),
    opt("obj_max_inc", LINE_SEARCH, Real(Ex(1.0), In(BIG))),
    opt("max_filter_resets", LINE_SEARCH, COUNT),
    opt("filter_reset_trigger", LINE_SEARCH, Integer(1, MAX)),
    opt(
        "corrector_type",
        LINE_SEARCH,
        Text(&["none", "affine", "primal-dual"]),
    ),
    opt("skip_corr_if_neg_curv", LINE_SEARCH, Text(YES_NO)),
    opt("skip_corr_in_monotone_mode", LINE_SEARCH, Text(YES_NO)),
    opt("recalc_y", LINE_SEARCH, Text(YES_NO)),
    opt("recalc_y_feas_tol", LINE_SEARCH, POS),
    opt("slack_move", LINE_SEARCH, NONNEG),
    opt("warm_start_init_point", WARM, Text(YES_NO)),
    opt("warm_start_bound_push", WARM, POS),
    opt("warm_start_bound_frac", WARM, HALF),
    opt("warm_start_slack_bound_push", WARM, POS),
    opt("warm_start_slack_bound_frac", WARM, HALF),
    opt("warm_start_mult_bound_push", WARM, POS),
    opt("warm_start_mult_init_max", WARM, Real(In(-BIG), In(BIG))),
    noted(
        "linear_solver",
        LINEAR,
        Text(crate::spec::LinearSolverKind::NAMES),
        "only the installed solvers, better given as `solver.linear_solver`; the HSL, \
         Pardiso and WSMP libraries are not installed",
    ),
    noted(
        "min_refinement_steps",
        LINEAR,
        Integer(0, 1000),
        "at most 1000: each step is a solve with the factor",
    ),
    noted(
        "max_refinement_steps",
        LINEAR,
        Integer(0, 1000),
        "at most 1000, as `min_refinement_steps`",
    ),
    opt("residual_ratio_max", LINEAR, POS),
    opt("residual_ratio_singular", LINEAR, POS),
    opt("residual_improvement_factor", LINEAR, POS),
    opt("mumps_pivtol", LINEAR, Real(In(0.0), In(1.0))),
    opt("mumps_pivtolmax", LINEAR, Real(In(0.0), In(1.0))),
    noted(
        "mumps_mem_percent",
        LINEAR,
        Integer(0, 1000),
        "at most IPOPT's default 1000: MUMPS allocates its estimate times this",
    ),
    opt("mumps_permuting_scaling", LINEAR, Integer(0, 7)),
    opt("mumps_pivot_order", LINEAR, Integer(0, 7)),
    opt("mumps_scaling", LINEAR, Integer(-2, 77)),
    opt("max_hessian_perturbation", PERTURBATION, POS),
    opt("min_hessian_perturbation", PERTURBATION, NONNEG),
    opt("first_hessian_perturbation", PERTURBATION, POS),
    opt(
        "perturb_inc_fact_first",
        PERTURBATION,
        Real(Ex(1.0), In(BIG)),
    ),
    opt("perturb_inc_fact", PERTURBATION, Real(Ex(1.0), In(BIG))),
    opt("perturb_dec_fact", PERTURBATION, FRACTION),
    opt("jacobian_regularization_value", PERTURBATION, NONNEG),
    opt("jacobian_regularization_exponent", PERTURBATION, NONNEG),
    opt("perturb_always_cd", PERTURBATION, Text(YES_NO)),
    opt("expect_infeasible_problem", RESTORATION, Text(YES_NO)),
    opt("expect_infeasible_problem_ctol", RESTORATION, NONNEG),
    opt("expect_infeasible_problem_ytol", RESTORATION, POS),
    opt("start_with_resto", RESTORATION, Text(YES_NO)),
    opt("soft_resto_pderror_reduction_factor", RESTORATION, NONNEG),
    opt("max_soft_resto_iters", RESTORATION, COUNT),
    opt(
        "required_infeasibility_reduction",
        RESTORATION,
        Real(In(0.0), Ex(1.0)),
    ),
    opt("max_resto_iter", RESTORATION, COUNT),
    opt("resto_penalty_parameter", RESTORATION, POS),
    opt("resto_proximity_weight", RESTORATION, NONNEG),
    opt("bound_mult_reset_threshold", RESTORATION, NONNEG),
    opt("constr_mult_reset_threshold", RESTORATION, NONNEG),
    opt(
        "hessian_approximation",
        QUASI_NEWTON,
        Text(&["exact", "limited-memory"]),
    ),
    opt(
        "hessian_approximation_space",
        QUASI_NEWTON,
        Text(&["nonlinear-variables", "all-variables"]),
    ),
    noted(
        "limited_memory_max_history",
        QUASI_NEWTON,
        Integer(0, 100),
        "at most 100: IPOPT keeps two vectors of every variable per step of history",
    ),
    opt(
        "limited_memory_update_type",
        QUASI_NEWTON,
        Text(&["bfgs", "sr1"]),
    ),
    opt(
        "limited_memory_initialization",
        QUASI_NEWTON,
        Text(&["scalar1", "scalar2", "scalar3", "scalar4", "constant"]),
    ),
    opt(
        "limited_memory_aug_solver",
        QUASI_NEWTON,
        Text(&["sherman-morrison", "extended"]),
    ),
    opt("limited_memory_init_val", QUASI_NEWTON, POS),
    opt("limited_memory_init_val_max", QUASI_NEWTON, POS),
    opt("limited_memory_init_val_min", QUASI_NEWTON, POS),
    opt("limited_memory_max_skipping", QUASI_NEWTON, Integer(1, MAX)),
];

/// Why some options outside [`ALLOWED_OPTIONS`] are refused: a name, or a
/// prefix ending in `_`, and the reason. Any other unknown name is refused
/// as not among the accepted options.
pub const REFUSAL_REASONS: &[(&str, &str)] = &[
    (
        "output_file",
        "it makes IPOPT write a file of its own, not atomically and unchecked; \
         `wip plan --ipopt-log FILE` writes IPOPT's log as a checked, atomic output",
    ),
    (
        "file_print_level",
        "it only sets the level of `output_file`, which is refused",
    ),
    (
        "hsllib",
        "it makes IPOPT load a shared library of that name into the process",
    ),
    (
        "pardisolib",
        "it makes IPOPT load a shared library of that name into the process",
    ),
    (
        "linear_system_scaling",
        "its value `mc19` makes IPOPT load HSL's libhsl.so from the library search path \
         into the process, and its other values bring nothing to the built-in solver",
    ),
    (
        "dependency_detector",
        "its values run HSL's MA28 (loaded from libhsl.so), WSMP or MUMPS on the \
         Jacobian; the planner's equality rows are independent",
    ),
    (
        "derivative_test",
        "`wip plan --check-derivatives` compares the planner's derivatives with finite differences",
    ),
    (
        "derivative_test_",
        "`wip plan --check-derivatives` compares the planner's derivatives with finite differences",
    ),
    (
        "jacobian_approximation",
        "the planner gives IPOPT exact derivatives",
    ),
    (
        "jac_c_constant",
        "the planner's constraints are not linear: `yes` would give IPOPT wrong derivatives",
    ),
    (
        "jac_d_constant",
        "the planner's constraints are not linear: `yes` would give IPOPT wrong derivatives",
    ),
    (
        "hessian_constant",
        "the planner's Lagrangian is not quadratic: `yes` would give IPOPT a wrong Hessian",
    ),
    (
        "num_linear_variables",
        "the planner's variables are not ordered with the linear ones last",
    ),
    (
        "warm_start_same_structure",
        "every solve is set up afresh: IPOPT would reuse structures of a problem it never had",
    ),
    (
        "warm_start_entire_iterate",
        "the planner gives its warm start through the initial point and multipliers",
    ),
    (
        "skip_finalize_solution_call",
        "the planner reads its answer when IPOPT finalises the solution",
    ),
    (
        "print_options_documentation",
        "it prints IPOPT's documentation of every option, which is no setting of a solve",
    ),
    (
        "mehrotra_algorithm",
        "it is meant for linear and convex quadratic programs",
    ),
    (
        "pardiso_",
        "the built-in solver reaches IPOPT through its Pardiso interface and takes none of \
         Pardiso's options (`pardiso_out_of_core_power` would write files)",
    ),
    ("ma27_", "HSL's solvers are not installed"),
    ("ma28_", "HSL's solvers are not installed"),
    ("ma57_", "HSL's solvers are not installed"),
    (
        "ma77_",
        "HSL's solvers are not installed (and MA77 writes files)",
    ),
    ("ma86_", "HSL's solvers are not installed"),
    ("ma97_", "HSL's solvers are not installed"),
    ("wsmp_", "WSMP is not installed"),
];

/// The allowed option of this name, if any.
pub fn allowed_option(name: &str) -> Option<&'static AllowedOption> {
    ALLOWED_OPTIONS.iter().find(|o| o.name == name)
}

/// Why `name` is refused: its reason from [`REFUSAL_REASONS`], else that it
/// is not among the accepted options (with the nearest accepted name when
/// it looks like a misspelling of one).
fn refusal(name: &str) -> String {
    let reason = REFUSAL_REASONS.iter().find(|(n, _)| {
        *n == name || (n.ends_with('_') && name.starts_with(n) && name.len() > n.len())
    });
    match reason {
        Some((_, why)) => format!("the IPOPT option `{name}` is not accepted in a spec: {why}"),
        None => {
            let nearest = ALLOWED_OPTIONS
                .iter()
                .map(|o| (edit_distance(name, o.name), o.name))
                .min()
                .filter(|&(d, _)| d <= 2 + name.len() / 8)
                .map(|(_, n)| format!(" (did you mean `{n}`?)"))
                .unwrap_or_default();
            format!(
                "`{name}` is not among the IPOPT options a spec may set{nearest}: \
                 docs/CONTRACTS.md lists them with their ranges"
            )
        }
    }
}

/// Levenshtein distance (for suggestions).
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let next = (diagonal + usize::from(ca != cb))
                .min(row[j] + 1)
                .min(row[j + 1] + 1);
            diagonal = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}

/// A number as written in a spec: a JSON number, or a string holding one
/// (the form a plan's recorded `options` has).
fn number_of(value: &serde_json::Value) -> Option<f64> {
    match value {
        serde_json::Value::Number(n) => n.as_f64(),
        serde_json::Value::String(s) => s.trim().parse::<f64>().ok(),
        _ => None,
    }
}

/// The value IPOPT gets for `value` given as option `name`, checked against
/// [`ALLOWED_OPTIONS`]; else why not (the message of the field
/// `solver.options.NAME`).
pub fn option_value(name: &str, value: &serde_json::Value) -> Result<ipopt::OptionValue, String> {
    let Some(option) = allowed_option(name) else {
        return Err(refusal(name));
    };
    let with_note = |m: String| {
        if option.note.is_empty() {
            m
        } else {
            format!("{m} ({})", option.note)
        }
    };
    let shown = match value {
        serde_json::Value::String(s) => format!("{s:?}"),
        other => other.to_string(),
    };
    match option.kind {
        Real(lo, hi) => {
            let v = number_of(value)
                .ok_or_else(|| format!("takes a number, got {shown}"))
                .map_err(with_note)?;
            let above = match lo {
                In(l) => v >= l,
                Ex(l) => v > l,
            };
            let below = match hi {
                In(h) => v <= h,
                Ex(h) => v < h,
            };
            if v.is_finite() && above && below {
                Ok(ipopt::OptionValue::Num(v))
            } else {
                Err(with_note(format!(
                    "{shown} is outside its range {}",
                    range_text(&option.kind)
                )))
            }
        }
        Integer(min, max) => {
            let v = number_of(value)
                .ok_or_else(|| format!("takes a whole number, got {shown}"))
                .map_err(with_note)?;
            if v.fract() != 0.0 || !v.is_finite() {
                return Err(format!(
                    "IPOPT's `{name}` is an integer option: got {shown}"
                ));
            }
            if v < f64::from(min) || v > f64::from(max) {
                return Err(with_note(format!(
                    "{shown} is outside its range {}",
                    range_text(&option.kind)
                )));
            }
            Ok(ipopt::OptionValue::Int(v as i32))
        }
        Text(words) => match value {
            serde_json::Value::String(s) if words.contains(&s.as_str()) => {
                Ok(ipopt::OptionValue::Str(s.clone()))
            }
            _ => Err(with_note(format!(
                "{shown} is not one of its values: {}",
                range_text(&option.kind)
            ))),
        },
    }
}

/// A number as the tables show it: `1e20`, `0.5`, `2147483647`.
fn number_text(v: f64) -> String {
    if v == 0.0 || (1e-3..1e6).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// The values of an option in words: `(0, 1e20]`, `0 to 12`, `yes, no`.
pub fn range_text(kind: &OptionKind) -> String {
    match *kind {
        Real(lo, hi) if lo.value() == hi.value() => number_text(lo.value()),
        Real(lo, hi) => format!(
            "{}{}, {}{}",
            if matches!(lo, In(_)) { '[' } else { '(' },
            number_text(lo.value()),
            number_text(hi.value()),
            if matches!(hi, In(_)) { ']' } else { ')' },
        ),
        Integer(min, max) => format!(
            "{min} to {}",
            if max == i32::MAX {
                "2^31 − 1".to_string()
            } else {
                max.to_string()
            }
        ),
        Text(words) => words
            .iter()
            .map(|w| {
                if w.is_empty() {
                    "`\"\"`".to_string()
                } else {
                    format!("`{w}`")
                }
            })
            .collect::<Vec<_>>()
            .join(", "),
    }
}

/// The type of an option in words.
fn type_text(kind: &OptionKind) -> &'static str {
    match kind {
        Real(..) => "real",
        Integer(..) => "integer",
        Text(_) => "text",
    }
}

/// The Markdown table of [`ALLOWED_OPTIONS`] (`full`: one row per option,
/// with type, range and note, as in docs/CONTRACTS.md) or of their names by
/// group (as in the README).
pub fn options_table(full: bool) -> String {
    let mut out = String::new();
    if full {
        out.push_str("| option | type | values | why narrower than IPOPT's |\n|---|---|---|---|\n");
        for o in ALLOWED_OPTIONS {
            out.push_str(&format!(
                "| `{}` | {} | {} | {} |\n",
                o.name,
                type_text(&o.kind),
                range_text(&o.kind),
                o.note
            ));
        }
    } else {
        out.push_str("| group | options |\n|---|---|\n");
        let mut groups: Vec<&str> = Vec::new();
        for o in ALLOWED_OPTIONS {
            if !groups.contains(&o.group) {
                groups.push(o.group);
            }
        }
        for g in groups {
            let names: Vec<String> = ALLOWED_OPTIONS
                .iter()
                .filter(|o| o.group == g)
                .map(|o| format!("`{}`", o.name))
                .collect();
            out.push_str(&format!("| {g} | {} |\n", names.join(" ")));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn the_names_are_unique_and_every_range_is_non_empty() {
        for (i, o) in ALLOWED_OPTIONS.iter().enumerate() {
            assert!(
                ALLOWED_OPTIONS[..i].iter().all(|p| p.name != o.name),
                "{} twice",
                o.name
            );
            match o.kind {
                Real(lo, hi) => assert!(lo.value() <= hi.value(), "{}", o.name),
                Integer(a, b) => assert!(a <= b, "{}", o.name),
                Text(w) => assert!(!w.is_empty(), "{}", o.name),
            }
            let refused = REFUSAL_REASONS
                .iter()
                .any(|(n, _)| *n == o.name || (n.ends_with('_') && o.name.starts_with(n)));
            assert!(!refused, "{} is allowed and has a refusal reason", o.name);
        }
    }

    #[test]
    fn values_are_checked_against_type_and_range() {
        assert_eq!(
            option_value("tol", &json!(1e-6)),
            Ok(ipopt::OptionValue::Num(1e-6))
        );
        assert_eq!(
            option_value("tol", &json!("1e-6")),
            Ok(ipopt::OptionValue::Num(1e-6))
        );
        assert_eq!(
            option_value("max_iter", &json!(40.0)),
            Ok(ipopt::OptionValue::Int(40))
        );
        assert_eq!(
            option_value("obj_scaling_factor", &json!(100)),
            Ok(ipopt::OptionValue::Num(100.0))
        );
        assert!(option_value("obj_scaling_factor", &json!(-1)).is_err());
        assert!(option_value("tol", &json!(0)).is_err());
        assert!(option_value("print_level", &json!(13)).is_err());
        assert!(option_value("max_iter", &json!(2.5)).is_err());
        assert!(option_value("max_iter", &json!(4294967296_i64)).is_err());
        assert!(option_value("mu_strategy", &json!("fast")).is_err());
        assert!(option_value("mu_strategy", &json!(1)).is_err());
        assert!(option_value("option_file_name", &json!("/etc/passwd")).is_err());
        assert!(option_value("option_file_name", &json!("")).is_ok());
        assert!(option_value("tol", &json!(true)).is_err());
    }

    #[test]
    fn options_that_load_code_or_name_files_are_refused_with_the_reason() {
        for (name, value, why) in [
            ("linear_system_scaling", json!("mc19"), "libhsl.so"),
            (
                "nlp_scaling_method",
                json!("equilibration-based"),
                "libhsl.so",
            ),
            ("dependency_detector", json!("ma28"), "libhsl.so"),
            ("output_file", json!("/tmp/x"), "--ipopt-log"),
            ("hsllib", json!("/tmp/evil.so"), "shared library"),
            ("pardiso_out_of_core_power", json!(1), "write files"),
            ("ma77_file_size", json!(10), "not installed"),
        ] {
            let e = option_value(name, &value).unwrap_err();
            assert!(e.contains(why), "{name}: {e}");
        }
        let e = option_value("max_itr", &json!(5)).unwrap_err();
        assert!(e.contains("did you mean `max_iter`"), "{e}");
    }
}

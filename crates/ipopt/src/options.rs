//! IPOPT options: a builder with typed settings, documented defaults and a
//! raw escape hatch for everything else.

use std::fmt;
use std::path::{Path, PathBuf};

/// How the Hessian of the Lagrangian is obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum HessianApproximation {
    /// The problem's own [`hessian_values`](crate::ConstrainedProblem::hessian_values) (IPOPT's `exact`, the default).
    #[default]
    Exact,
    /// IPOPT's L-BFGS quasi-Newton approximation (`limited-memory`); the Hessian callbacks are never called.
    LimitedMemory,
}

impl HessianApproximation {
    /// IPOPT's value of the option `hessian_approximation`.
    pub fn ipopt_value(self) -> &'static str {
        match self {
            HessianApproximation::Exact => "exact",
            HessianApproximation::LimitedMemory => "limited-memory",
        }
    }
}

/// How the barrier parameter is updated (IPOPT's `mu_strategy`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MuStrategy {
    /// Fiacco-McCormick: decrease mu once a barrier problem is solved well enough (IPOPT's default).
    #[default]
    Monotone,
    /// Choose mu anew at every iteration; often fewer iterations on well-scaled problems.
    Adaptive,
}

impl MuStrategy {
    /// IPOPT's value of the option `mu_strategy`.
    pub fn ipopt_value(self) -> &'static str {
        match self {
            MuStrategy::Monotone => "monotone",
            MuStrategy::Adaptive => "adaptive",
        }
    }
}

/// The sparse symmetric indefinite solver for IPOPT's KKT systems (IPOPT's `linear_solver`).
///
/// The default is [`LinearSolver::Builtin`]. Debian's IPOPT ships MUMPS; the
/// HSL and WSMP solvers need their libraries and otherwise make the solve fail.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LinearSolver {
    /// This workspace's `ipopt-kkt` (supernodal LBLᵀ in Rust), loaded into
    /// IPOPT through its Pardiso interface: exact inertia, linear cost in the
    /// horizon of stage-wise problems, and thread-safe, so solves with it run
    /// in parallel. IPOPT's option value is `pardiso`.
    #[default]
    Builtin,
    /// MUMPS, sequential (Debian IPOPT's own default). Not thread-safe: solves
    /// with it are serialised; its analysis cannot be interrupted.
    Mumps,
    /// HSL MA27.
    Ma27,
    /// HSL MA57.
    Ma57,
    /// HSL MA77.
    Ma77,
    /// HSL MA86.
    Ma86,
    /// HSL MA97.
    Ma97,
    /// A Pardiso library (pardiso-project.org) found by the dynamic loader as
    /// `libpardiso.so` (the built-in solver never answers to that name
    /// outside its own solves). Its solves exclude the built-in ones: IPOPT
    /// keeps the loaded Pardiso in process-wide variables.
    Pardiso,
    /// WSMP.
    Wsmp,
}

impl LinearSolver {
    /// IPOPT's value of the option `linear_solver`.
    pub fn ipopt_value(self) -> &'static str {
        match self {
            LinearSolver::Builtin => "pardiso",
            LinearSolver::Mumps => "mumps",
            LinearSolver::Ma27 => "ma27",
            LinearSolver::Ma57 => "ma57",
            LinearSolver::Ma77 => "ma77",
            LinearSolver::Ma86 => "ma86",
            LinearSolver::Ma97 => "ma97",
            LinearSolver::Pardiso => "pardiso",
            LinearSolver::Wsmp => "wsmp",
        }
    }

    /// The name users write (`"builtin"`, `"mumps"`, ...): IPOPT's option
    /// value except for the built-in solver.
    pub fn name(self) -> &'static str {
        match self {
            LinearSolver::Builtin => "builtin",
            other => other.ipopt_value(),
        }
    }

    /// Every solver, in the order of [`LinearSolver::name`]'s documentation.
    pub const ALL: [LinearSolver; 9] = [
        LinearSolver::Builtin,
        LinearSolver::Mumps,
        LinearSolver::Ma27,
        LinearSolver::Ma57,
        LinearSolver::Ma77,
        LinearSolver::Ma86,
        LinearSolver::Ma97,
        LinearSolver::Pardiso,
        LinearSolver::Wsmp,
    ];

    /// The solver of this [`name`](Self::name), if any.
    pub fn from_name(name: &str) -> Option<LinearSolver> {
        Self::ALL.into_iter().find(|s| s.name() == name)
    }

    /// Whether solves with it may run in parallel threads.
    pub fn is_thread_safe(self) -> bool {
        self == LinearSolver::Builtin
    }
}

/// The value of one IPOPT option; IPOPT types options as string, number or integer.
#[derive(Debug, Clone, PartialEq)]
pub enum OptionValue {
    /// A string option (`AddIpoptStrOption`).
    Str(String),
    /// A real option (`AddIpoptNumOption`).
    Num(f64),
    /// An integer option (`AddIpoptIntOption`).
    Int(i32),
}

impl fmt::Display for OptionValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OptionValue::Str(s) => f.write_str(s),
            OptionValue::Num(v) => write!(f, "{v:e}"),
            OptionValue::Int(v) => write!(f, "{v}"),
        }
    }
}

impl From<&str> for OptionValue {
    fn from(s: &str) -> Self {
        OptionValue::Str(s.to_string())
    }
}
impl From<String> for OptionValue {
    fn from(s: String) -> Self {
        OptionValue::Str(s)
    }
}
impl From<f64> for OptionValue {
    fn from(v: f64) -> Self {
        OptionValue::Num(v)
    }
}
impl From<i32> for OptionValue {
    fn from(v: i32) -> Self {
        OptionValue::Int(v)
    }
}

/// Value of the warm-start push/fraction options: keep a warm start where it is
/// instead of pushing it 1e-2 into the interior (IPOPT's defaults).
pub const WARM_START_PUSH: f64 = 1e-9;

/// Solver options, built by chaining: `Options::new().tol(1e-9).max_iter(200)`.
///
/// Defaults: `tol` 1e-8, `max_iter` 3000, `print_level` 0 with IPOPT's banner
/// off (`sb yes`), exact Hessian, monotone mu, the built-in linear solver
/// ([`LinearSolver::Builtin`]), no warm start, no output file, no options file (IPOPT
/// would otherwise read `ipopt.opt` from the current folder, so that a stray
/// file changes results), no raw options.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    tol: f64,
    max_iter: i32,
    print_level: i32,
    hessian: HessianApproximation,
    mu_strategy: MuStrategy,
    linear_solver: LinearSolver,
    warm_start: bool,
    output_file: Option<PathBuf>,
    option_file: Option<PathBuf>,
    raw: Vec<(String, OptionValue)>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            tol: 1e-8,
            max_iter: 3000,
            print_level: 0,
            hessian: HessianApproximation::Exact,
            mu_strategy: MuStrategy::Monotone,
            linear_solver: LinearSolver::Builtin,
            warm_start: false,
            output_file: None,
            option_file: None,
            raw: Vec::new(),
        }
    }
}

/// Print level of the output file (IPOPT's default `file_print_level`).
pub const OUTPUT_FILE_PRINT_LEVEL: i32 = 5;

impl Options {
    /// The defaults listed on [`Options`].
    pub fn new() -> Self {
        Self::default()
    }

    /// Relative convergence tolerance of the scaled KKT error (`tol`, default 1e-8; must be > 0).
    pub fn tol(mut self, tol: f64) -> Self {
        self.tol = tol;
        self
    }

    /// Iteration limit (`max_iter`, default 3000); values above `i32::MAX` are clamped.
    pub fn max_iter(mut self, max_iter: usize) -> Self {
        self.max_iter = i32::try_from(max_iter).unwrap_or(i32::MAX);
        self
    }

    /// Console verbosity 0..=12 (`print_level`, default 0). At 0 IPOPT prints
    /// nothing, not even its banner; above 0 the banner is shown too.
    pub fn print_level(mut self, level: i32) -> Self {
        self.print_level = level;
        self
    }

    /// Exact Hessian (default) or L-BFGS.
    pub fn hessian_approximation(mut self, h: HessianApproximation) -> Self {
        self.hessian = h;
        self
    }

    /// Barrier parameter update (`mu_strategy`, default monotone).
    pub fn mu_strategy(mut self, s: MuStrategy) -> Self {
        self.mu_strategy = s;
        self
    }

    /// The linear solver (`linear_solver`; default [`LinearSolver::Builtin`]).
    pub fn linear_solver(mut self, s: LinearSolver) -> Self {
        self.linear_solver = s;
        self
    }

    /// The linear solver setting.
    pub fn linear_solver_choice(&self) -> LinearSolver {
        self.linear_solver
    }

    /// Start from the problem's initial point *and* multipliers
    /// ([`initial_bound_multipliers`](crate::BasicProblem::initial_bound_multipliers),
    /// [`initial_constraint_multipliers`](crate::ConstrainedProblem::initial_constraint_multipliers)).
    ///
    /// Sets `warm_start_init_point yes`, the push and fraction options
    /// (`warm_start_bound_push`, `warm_start_bound_frac`, `warm_start_slack_bound_push`,
    /// `warm_start_slack_bound_frac`, `warm_start_mult_bound_push`) to
    /// [`WARM_START_PUSH`], so that a converged point is not pushed back into
    /// the interior. `mu_init` is left alone (a start far from the optimum
    /// needs IPOPT's 0.1); from a known solution `.raw("mu_init", 1e-9)` may
    /// save a few more iterations. Raw options set afterwards override these.
    pub fn warm_start(mut self, on: bool) -> Self {
        self.warm_start = on;
        self
    }

    /// Also write IPOPT's log to `path` (at print level [`OUTPUT_FILE_PRINT_LEVEL`]).
    pub fn output_file(mut self, path: impl Into<PathBuf>) -> Self {
        self.output_file = Some(path.into());
        self
    }

    /// Read IPOPT options from this file (IPOPT's `option_file_name`); by
    /// default none is read, not even `./ipopt.opt`.
    pub fn option_file(mut self, path: impl Into<PathBuf>) -> Self {
        self.option_file = Some(path.into());
        self
    }

    /// Any IPOPT option by name, passed after (so overriding) the typed ones:
    /// `.raw("acceptable_tol", 1e-6)`, `.raw("max_soc", 0)`, `.raw("nlp_scaling_method", "none")`.
    /// The value's Rust type picks IPOPT's option type: `&str`/`String`, `f64`, `i32`.
    /// `hessian_approximation` given here updates the typed setting, so that
    /// the Hessian callbacks are skipped consistently; `linear_solver` with a
    /// [`LinearSolver::name`] (`"builtin"`, `"mumps"`, ...) sets the typed
    /// choice instead (so that MUMPS chosen here is still serialised).
    pub fn raw(mut self, name: impl Into<String>, value: impl Into<OptionValue>) -> Self {
        let name = name.into();
        let value = value.into();
        if name == "linear_solver" {
            // "builtin" is no IPOPT value: it only exists as the typed choice.
            if let OptionValue::Str(s) = &value {
                if let Some(solver) = LinearSolver::from_name(s) {
                    self.linear_solver = solver;
                    return self;
                }
            }
        }
        if name == "hessian_approximation" {
            match &value {
                OptionValue::Str(s) if s == "exact" => self.hessian = HessianApproximation::Exact,
                OptionValue::Str(s) if s == "limited-memory" => {
                    self.hessian = HessianApproximation::LimitedMemory
                }
                _ => {}
            }
        }
        self.raw.push((name, value));
        self
    }

    /// The Hessian setting.
    pub fn hessian(&self) -> HessianApproximation {
        self.hessian
    }

    /// Whether [`warm_start`](Self::warm_start) is on.
    pub fn is_warm_start(&self) -> bool {
        self.warm_start
    }

    /// The output file, if any.
    pub fn output_path(&self) -> Option<&Path> {
        self.output_file.as_deref()
    }

    /// The options handed to IPOPT, in the order they are set (later ones win):
    /// what to record next to a result to reproduce it.
    pub fn ipopt_options(&self) -> Vec<(String, OptionValue)> {
        let mut out: Vec<(String, OptionValue)> = Vec::new();
        let mut push = |name: &str, value: OptionValue| out.push((name.to_string(), value));
        if self.print_level <= 0 {
            // Without `sb yes` IPOPT prints its banner even at print_level 0.
            push("sb", "yes".into());
        }
        push("print_level", OptionValue::Int(self.print_level));
        // "" reads no file: results depend on these options only.
        let option_file = self
            .option_file
            .as_ref()
            .map(|p| p.to_string_lossy().into_owned());
        push(
            "option_file_name",
            OptionValue::Str(option_file.unwrap_or_default()),
        );
        push("tol", OptionValue::Num(self.tol));
        push("max_iter", OptionValue::Int(self.max_iter));
        push("hessian_approximation", self.hessian.ipopt_value().into());
        push("mu_strategy", self.mu_strategy.ipopt_value().into());
        push("linear_solver", self.linear_solver.ipopt_value().into());
        if self.warm_start {
            push("warm_start_init_point", "yes".into());
            for name in [
                "warm_start_bound_push",
                "warm_start_bound_frac",
                "warm_start_slack_bound_push",
                "warm_start_slack_bound_frac",
                "warm_start_mult_bound_push",
            ] {
                push(name, OptionValue::Num(WARM_START_PUSH));
            }
        }
        if self.linear_solver == LinearSolver::Builtin {
            // IPOPT refines every solve at least once by default. The built-in
            // solver's solves are backward stable well below IPOPT's
            // `residual_ratio_max` (1e-10; its tests check 1e-11 unrefined),
            // so that step only repeats the solve. IPOPT still checks every
            // residual and refines when it is too large. On the paper's task:
            // 35 solves instead of 52, 31 ms instead of 37, the same 17
            // iterations and objective. A raw option overrides this.
            push("min_refinement_steps", OptionValue::Int(0));
        }
        out.extend(self.raw.iter().cloned());
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_silence_ipopt_and_raw_comes_last() {
        let list = Options::new().raw("tol", 1e-3).ipopt_options();
        assert_eq!(list[0], ("sb".to_string(), OptionValue::Str("yes".into())));
        assert_eq!(list[1], ("print_level".to_string(), OptionValue::Int(0)));
        assert!(list.contains(&(
            "option_file_name".to_string(),
            OptionValue::Str(String::new())
        )));
        assert_eq!(
            list.last().unwrap(),
            &("tol".to_string(), OptionValue::Num(1e-3))
        );
        let loud = Options::new().print_level(5).ipopt_options();
        assert!(loud.iter().all(|(n, _)| n != "sb"));
    }

    #[test]
    fn the_builtin_solver_skips_the_mandatory_refinement_and_mumps_keeps_it() {
        let refinement = |o: Options| {
            o.ipopt_options()
                .into_iter()
                .rev()
                .find(|(n, _)| n == "min_refinement_steps")
                .map(|(_, v)| v)
        };
        assert_eq!(refinement(Options::new()), Some(OptionValue::Int(0)));
        assert_eq!(
            refinement(Options::new().linear_solver(LinearSolver::Mumps)),
            None
        );
        assert_eq!(
            refinement(Options::new().raw("min_refinement_steps", 1)),
            Some(OptionValue::Int(1))
        );
    }

    #[test]
    fn warm_start_sets_the_init_point_option() {
        let list = Options::new().warm_start(true).ipopt_options();
        assert!(list.contains(&(
            "warm_start_init_point".to_string(),
            OptionValue::Str("yes".into())
        )));
        assert!(list.contains(&(
            "warm_start_mult_bound_push".to_string(),
            OptionValue::Num(WARM_START_PUSH)
        )));
    }

    #[test]
    fn linear_solver_names_round_trip_and_raw_sets_the_typed_choice() {
        for s in LinearSolver::ALL {
            assert_eq!(LinearSolver::from_name(s.name()), Some(s));
        }
        assert_eq!(Options::new().linear_solver_choice(), LinearSolver::Builtin);
        let o = Options::new().raw("linear_solver", "mumps");
        assert_eq!(o.linear_solver_choice(), LinearSolver::Mumps);
        let list = o.ipopt_options();
        let solvers: Vec<_> = list.iter().filter(|(n, _)| n == "linear_solver").collect();
        assert_eq!(
            solvers,
            [&(
                "linear_solver".to_string(),
                OptionValue::Str("mumps".into())
            )]
        );
        let builtin = Options::new()
            .raw("linear_solver", "builtin")
            .ipopt_options();
        assert!(builtin.contains(&(
            "linear_solver".to_string(),
            OptionValue::Str("pardiso".into())
        )));
        assert!(!LinearSolver::Mumps.is_thread_safe() && LinearSolver::Builtin.is_thread_safe());
    }

    #[test]
    fn raw_hessian_approximation_updates_the_typed_setting() {
        let o = Options::new().raw("hessian_approximation", "limited-memory");
        assert_eq!(o.hessian(), HessianApproximation::LimitedMemory);
    }
}

//! One module per subcommand, and what they share.
pub mod batch;
pub mod doctor;
pub mod export;
pub mod hs071;
pub mod lqr;
pub mod pendulum;
pub mod plan;
pub mod replay;
pub mod report;
pub mod robot;
pub mod step;
pub mod track;

/// Exit code of a run stopped by Ctrl-C (128 + SIGINT, as shells report it).
pub const EXIT_INTERRUPTED: u8 = 130;

/// clap's parser of a library's choice (`--model implicit`): the choice's
/// names are the possible values (listed by --help and in clap's error), the
/// library's own type is the value.
pub fn choice<T: wip_model::Choice>() -> impl clap::builder::TypedValueParser<Value = T> {
    use clap::builder::TypedValueParser as _;
    clap::builder::PossibleValuesParser::new(T::NAMES).try_map(|name: String| T::from_name(&name))
}

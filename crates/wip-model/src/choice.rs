//! The named choices of files and command lines (`"model": "implicit"`,
//! `--linear-solver mumps`): one enum per choice, whose names are its serde
//! names, printed by `Display` and read back by `FromStr` from one list.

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

/// A choice of unit variants, each with one name (see [`named_choice!`](crate::named_choice)).
pub trait Choice: Copy + Send + Sync + 'static {
    /// Which choice it is, in messages (`"linear solver"`).
    const WHAT: &'static str;
    /// The names of the values, in the order of the documentation.
    const NAMES: &'static [&'static str];
    /// The value of a name.
    fn from_name(name: &str) -> Result<Self, UnknownChoice>;
}

/// `ALL`, `NAMES`, `name()`, [`Choice`], `Display` and `FromStr` of a choice
/// of unit variants, from its list of names (which must be its serde names).
#[macro_export]
macro_rules! named_choice {
    ($ty:ident, $what:literal, $($variant:ident => $name:literal),+ $(,)?) => {
        impl $ty {
            /// Every value, in the order of the documentation.
            pub const ALL: [$ty; [$($name),+].len()] = [$($ty::$variant),+];
            /// The names of [`Self::ALL`], in the same order.
            pub const NAMES: &'static [&'static str] = &[$($name),+];

            /// The name used in files and on the command line.
            pub fn name(self) -> &'static str {
                match self {
                    $($ty::$variant => $name),+
                }
            }
        }

        impl $crate::choice::Choice for $ty {
            const WHAT: &'static str = $what;
            const NAMES: &'static [&'static str] = $ty::NAMES;
            fn from_name(name: &str) -> Result<Self, $crate::choice::UnknownChoice> {
                $ty::ALL.into_iter().find(|k| k.name() == name).ok_or_else(|| {
                    $crate::choice::UnknownChoice {
                        what: $what,
                        got: name.to_string(),
                        expected: $ty::NAMES.join(", "),
                    }
                })
            }
        }

        impl ::std::fmt::Display for $ty {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.pad(self.name())
            }
        }

        impl ::std::str::FromStr for $ty {
            type Err = $crate::choice::UnknownChoice;
            fn from_str(s: &str) -> Result<Self, $crate::choice::UnknownChoice> {
                <$ty as $crate::choice::Choice>::from_name(s)
            }
        }
    };
}

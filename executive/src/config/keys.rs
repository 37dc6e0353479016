//! How a configuration key is declared: once, in `schema.rs`, by the
//! [`section!`](crate::section) macro, which gives from that one
//! declaration the serde type, its `Default`, the comment the default file
//! prints and the rule `validate` checks. This module holds the macro, the
//! table's types, and the order of the sections in the file. It must not
//! hold a key.

/// What a key's value must be, checked before anything is built from it
/// (every element, for an array), and said beside its value in the
/// default file. Rules that span keys, and enums, are `validate`'s own.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rule {
    /// Anything its type allows.
    Any,
    /// A finite number.
    Finite,
    /// A finite number > 0.
    Positive,
    /// A finite number >= 0.
    NonNegative,
    /// A number in (0, 1).
    Open01,
    /// A number > 0 and at most this.
    PositiveUpTo(f64),
    /// A number from the first to the second, both included.
    Between(f64, f64),
}

impl Rule {
    /// What the rule asks, in the words of an error (`must be ...`) and of
    /// the default file; `None` for [`Rule::Any`].
    #[must_use]
    pub fn asks(self) -> Option<String> {
        Some(match self {
            Self::Any => return None,
            Self::Finite => "finite".into(),
            Self::Positive => "finite, > 0".into(),
            Self::NonNegative => "finite, >= 0".into(),
            Self::Open01 => "in (0, 1)".into(),
            Self::PositiveUpTo(hi) => format!("in (0, {hi}]"),
            Self::Between(lo, hi) => format!("{lo} to {hi}"),
        })
    }

    /// True when `x` breaks the rule.
    #[must_use]
    pub fn refuses(self, x: f64) -> bool {
        let holds = match self {
            Self::Any => return false,
            Self::Finite => x.is_finite(),
            Self::Positive => x.is_finite() && x > 0.0,
            Self::NonNegative => x.is_finite() && x >= 0.0,
            Self::Open01 => x > 0.0 && x < 1.0,
            Self::PositiveUpTo(hi) => x > 0.0 && x <= hi,
            Self::Between(lo, hi) => (lo..=hi).contains(&x),
        };
        !holds
    }
}

/// A key of a section, as its declaration gives it.
pub struct Key {
    /// The key's name in its section.
    pub name: &'static str,
    /// What its value must be.
    pub rule: Rule,
    /// The declaration's doc lines: printed as the key's comment.
    pub doc: &'static [&'static str],
    /// For a key that is unset by default: the example printed, commented
    /// out, in its place (a TOML value, or `=path` for another key's
    /// default value).
    pub unset_example: Option<&'static str>,
}

/// A section of the file.
pub struct Section {
    /// The dotted section name (`controller.fdsm`).
    pub name: &'static str,
    /// The section's doc lines: printed under its header.
    pub doc: &'static [&'static str],
    /// Its keys, in the order declared.
    pub keys: &'static [Key],
}

/// A section type declared with [`section!`](crate::section).
pub trait Keyed {
    /// The section as the file has it.
    const SECTION: Section;
}

/// Declares a section of the file: a struct with one public field a key,
/// whose doc lines are both its rustdoc and its comment in the default
/// file, `= default` its default value, then its [`Rule`] (with its
/// bounds, `Between(1.0, 99.0)`) and, for an
/// `Option` unset by default, `unset = "example"`; a `#[serde(..)]` after
/// the doc goes to the field. A `tables { .. }` group
/// after it holds the section's sub-sections (fields whose type is itself a
/// section, defaulted). `into Type` adds `From<&Section> for Type` for a
/// core type with the same fields, each converted by `Into`.
#[macro_export]
macro_rules! section {
    (
        $(#[doc = $sdoc:literal])*
        $name:ident = $path:literal {
            $(
                $(#[doc = $doc:literal])+
                $(#[serde($($serde:tt)*)])?
                $key:ident : $ty:ty = $default:expr, $rule:ident $(($($rarg:expr),+))? $(, unset = $example:literal)? ;
            )*
        }
        $(tables { $( $(#[doc = $tdoc:literal])+ $table:ident : $tty:ty ),* $(,)? })?
        $(into $core:path)?
    ) => {
        $(#[doc = $sdoc])*
        #[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct $name {
            $( $(#[doc = $doc])+ $(#[serde($($serde)*)])? pub $key: $ty, )*
            $($( $(#[doc = $tdoc])+ pub $table: $tty, )*)?
        }

        impl Default for $name {
            fn default() -> Self {
                Self {
                    $( $key: $default, )*
                    $($( $table: <$tty>::default(), )*)?
                }
            }
        }

        impl $crate::config::keys::Keyed for $name {
            const SECTION: $crate::config::keys::Section = $crate::config::keys::Section {
                name: $path,
                doc: &[$($sdoc),*],
                keys: &[$(
                    $crate::config::keys::Key {
                        name: stringify!($key),
                        rule: $crate::config::keys::Rule::$rule $(($($rarg),+))?,
                        doc: &[$($doc),+],
                        unset_example: $crate::section!(@example $($example)?),
                    },
                )*],
            };
        }

        $crate::section!(@into $name [$($key),*] $($core)?);
    };
    (@into $name:ident [$($key:ident),*]) => {};
    (@into $name:ident [$($key:ident),*] $core:path) => {
        impl From<&$name> for $core {
            // A key whose type is the core's own converts to itself.
            #[allow(clippy::useless_conversion)]
            fn from(s: &$name) -> Self {
                Self { $( $key: s.$key.into(), )* }
            }
        }
    };
    (@example) => { None };
    (@example $e:literal) => { Some($e) };
}

/// Declares an enum whose values the file, the JSON and the command line
/// spell one way, given once beside each variant (`Fdsm = "fdsm"`): serde's
/// names, clap's values (each with its doc as help), `as_str` and `ALL`.
/// `into Type` after it adds `From` both ways for a core enum with the same
/// variants (so the core's value has the file's name).
#[macro_export]
macro_rules! named {
    (
        $(#[doc = $edoc:literal])*
        $(#[default = $dflt:ident])?
        pub enum $name:ident {
            $( $(#[doc = $doc:literal])+ $variant:ident = $text:literal, )+
        }
        $(into $core:path)?
    ) => {
        $(#[doc = $edoc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
        pub enum $name {
            $( $(#[doc = $doc])+ #[serde(rename = $text)] $variant, )+
        }

        impl $name {
            /// Every value, in the order declared.
            pub const ALL: [Self; [$(Self::$variant),+].len()] = [$(Self::$variant),+];

            /// The name in the file, the JSON and the command line.
            #[must_use]
            pub fn as_str(self) -> &'static str {
                match self { $( Self::$variant => $text, )+ }
            }
        }

        impl clap::ValueEnum for $name {
            fn value_variants<'a>() -> &'a [Self] {
                &Self::ALL
            }

            fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
                let help = match self { $( Self::$variant => concat!($($doc),+), )+ };
                Some(clap::builder::PossibleValue::new(self.as_str()).help(help.trim()))
            }
        }

        $(
            impl Default for $name {
                fn default() -> Self {
                    Self::$dflt
                }
            }
        )?

        $crate::named!(@into $name [$($variant),+] $($core)?);
    };
    (@into $name:ident [$($variant:ident),+]) => {};
    (@into $name:ident [$($variant:ident),+] $core:path) => {
        impl From<$name> for $core {
            fn from(v: $name) -> Self {
                match v { $( $name::$variant => Self::$variant, )+ }
            }
        }

        impl From<$core> for $name {
            fn from(v: $core) -> Self {
                match v { $( <$core>::$variant => Self::$variant, )+ }
            }
        }
    };
}

/// The lines at the top of the file.
pub const PREAMBLE: &[&str] = &[
    "octohil configuration: the paper's scenario (Table 3, eqs. 49-50).",
    "Every key is optional; a missing key keeps the value shown here.",
    "Unknown keys and out-of-range values are errors. Units are in the key names.",
    "The readings behind the defaults are in MATH.md (D-numbers below).",
];

/// The lines at the end of the file: the fault schedule, empty by
/// default, as a commented example (its keys are checked by `validate`).
pub const FAULTS_EXAMPLE: &[&str] = &[
    "A fault schedule, none by default (README \"Faults and wind\"); one table a fault:",
    "[[faults]]",
    "kind = \"rotor\"                  # or \"wind\", \"sensor\", \"link\"",
    "at_s = 5.0                      # when it starts",
    "until_s = 8.0                   # when it ends; unset: at the end of the run",
    "rotor = 1                       # rotor: the model rotor, 1-8",
    "efficiency = 0.0                # rotor: the share of its thrust it still makes, 0-1",
    "velocity_mps = [0.0, 5.0, 0.0]  # wind: the steady wind, inertial x, y, z",
    "turbulence = \"moderate\"        # wind: Dryden \"light\", \"moderate\" or \"severe\"; unset: none",
    "sensor = \"gyro\"                 # sensor: gyro, accel, mag, baro, gps (a board's) or pose",
    "mode = \"bias\"                   # sensor: bias, noise, freeze or loss",
    "value = 0.05                    # sensor: the bias, or the noise's sigma (rad/s, m/s^2, G, hPa)",
    "link = \"controller\"             # link: the link that carries nothing over the window,",
    "delay_ms = 5.0                  # link: or that carries each state this much late",
];

//! Command-line values of the libraries' enums. Each enum owns its names and one-line help (an
//! `ALL` list, `name()`, `help()`); this module only turns them into clap value parsers, so a
//! value is spelled in one place.

use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};

/// An enum the command line offers by name.
pub trait Choice: Copy + Send + Sync + 'static {
    /// Every value, in the order `--help` lists them.
    fn all() -> &'static [Self];
    /// The value's name on the command line.
    fn name(self) -> &'static str;
    /// One line on the value.
    fn help(self) -> &'static str;
}

macro_rules! choices {
    ($($t:ty),* $(,)?) => {
        $(impl Choice for $t {
            fn all() -> &'static [Self] {
                &<$t>::ALL
            }
            fn name(self) -> &'static str {
                <$t>::name(self)
            }
            fn help(self) -> &'static str {
                <$t>::help(self)
            }
        })*
    };
}

choices!(
    model::ModelSize,
    model::ScheduleKind,
    model::GuidePoint,
    sim::Protocol,
    sim::Engine,
    experiments::Experiment,
);

/// The parser of `T`'s names: `--help` lists each with its help line, anything else is refused
/// with the list.
pub fn parser<T: Choice>() -> impl TypedValueParser<Value = T> {
    PossibleValuesParser::new(
        T::all()
            .iter()
            .map(|v| PossibleValue::new(v.name()).help(v.help())),
    )
    .try_map(|name: String| {
        T::all()
            .iter()
            .copied()
            .find(|v| v.name() == name)
            .ok_or_else(|| format!("unknown value {name:?}"))
    })
}

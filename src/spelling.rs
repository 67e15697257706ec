//! One source of spellings: an enum with CLI names parses, in its `FromStr`, exactly the
//! names and aliases of its clap `ValueEnum`, and lists them in its error message.

use clap::ValueEnum;

/// The variant named `s` (a name or an alias, case-sensitive).
pub(crate) fn parse<T: ValueEnum>(s: &str) -> Option<T> {
    T::from_str(s, false).ok()
}

/// The names (aliases left out) as `a, b or c`, each between `quote`s.
pub(crate) fn one_of<T: ValueEnum>(quote: &str) -> String {
    let names: Vec<String> = T::value_variants()
        .iter()
        .filter_map(|v| v.to_possible_value())
        .map(|p| format!("{quote}{}{quote}", p.get_name()))
        .collect();
    match names.split_last() {
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
        None => String::new(),
    }
}

//! "Did you mean": the valid name nearest a misspelt one, for the messages of every file the
//! crate reads (experiments, studies, distribution problems).

/// `; did you mean `name`?` for the valid name nearest `word` (edit distance counting a swap of
/// two neighbouring letters as one edit, `gird` for `grid`; case ignored) when it is close: at
/// most a third of the word's letters (at least one) differ, or only the case does (`Euler`,
/// MJCF's spelling, for `euler`). Empty otherwise.
pub(crate) fn did_you_mean(word: &str, names: &[&str]) -> String {
    let lower = word.to_lowercase();
    let best = names.iter().map(|n| (strsim::osa_distance(&lower, &n.to_lowercase()), *n)).min_by_key(|(d, _)| *d);
    match best {
        Some((d, name)) if !word.is_empty() && d <= (word.chars().count() / 3).max(1) => format!("; did you mean `{name}`?"),
        _ => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::did_you_mean;

    #[test]
    fn a_close_misspelling_gets_a_suggestion_and_a_distant_one_none() {
        let names = ["pgs", "cg", "newton"];
        assert_eq!(did_you_mean("newtn", &names), "; did you mean `newton`?");
        assert_eq!(did_you_mean("gird", &["grid", "zip"]), "; did you mean `grid`?");
        assert_eq!(did_you_mean("Newton", &names), "; did you mean `newton`?");
        assert_eq!(did_you_mean("fast", &names), "");
        assert_eq!(did_you_mean("", &names), "");
        let ints = ["euler", "rk4", "implicit", "implicitfast"];
        assert_eq!(did_you_mean("implicitfst", &ints), "; did you mean `implicitfast`?");
        assert_eq!(did_you_mean("RK4", &ints), "; did you mean `rk4`?");
        let keys = ["solver", "iterations", "tolerance", "ls_iterations"];
        assert_eq!(did_you_mean("iteration", &keys), "; did you mean `iterations`?");
    }
}

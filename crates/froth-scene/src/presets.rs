//! Shipped parameter sets, merged under a scene that names one (`preset = "paper"`).

/// Names of the shipped sets.
pub const NAMES: &[&str] = &["paper"];

const PAPER: &str = include_str!("../presets/paper.toml");

/// The table of a shipped set.
pub fn named(name: &str) -> Option<toml::Table> {
    match name {
        "paper" => PAPER.parse().ok(),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn paper_set_parses() {
        let t = super::named("paper").expect("paper preset parses");
        assert!(t.contains_key("bubbles") && t.contains_key("liquid"));
    }
}

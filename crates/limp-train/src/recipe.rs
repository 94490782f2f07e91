//! Named training recipes: complete configs tuned for a kind of data, kept as TOML files in
//! `crates/limp-train/recipes/` and embedded in the crate.
//!
//! `limp train --recipe NAME` trains with one; without `--config` or `--recipe`, `limp train`
//! takes the recipe of the dataset's layout (`dataset.toml`'s `layout`) when there is one.

use crate::config::{ConfigError, TrainConfig};
use std::path::Path;

/// A named, complete training config.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Recipe {
    /// The procedural family (`cargo xtask train`).
    Procedural,
    /// Every phase and term of the procedural recipe, briefly (`cargo xtask train --quick`).
    ProceduralQuick,
    /// FAUST registrations (`limp prepare --layout faust`), the study of `docs/faust.md`.
    Faust,
}

impl Recipe {
    /// Every recipe.
    pub const ALL: [Recipe; 3] = [Recipe::Procedural, Recipe::ProceduralQuick, Recipe::Faust];

    /// The recipe's name, as `--recipe` takes it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Procedural => "procedural",
            Self::ProceduralQuick => "procedural-quick",
            Self::Faust => "faust",
        }
    }

    /// The recipe called `name`; the error lists the known names.
    pub fn from_name(name: &str) -> Result<Self, String> {
        Self::ALL.into_iter().find(|r| r.name() == name).ok_or_else(|| {
            let known: Vec<&str> = Self::ALL.iter().map(|r| r.name()).collect();
            format!("unknown recipe `{name}` (known: {})", known.join(", "))
        })
    }

    /// The recipe for a dataset of this layout (`dataset.toml`'s `layout`), if there is one.
    pub fn for_layout(layout: &str) -> Option<Self> {
        match layout {
            "procedural" => Some(Self::Procedural),
            "faust" => Some(Self::Faust),
            _ => None,
        }
    }

    /// The recipe's TOML text (the file in `crates/limp-train/recipes/`).
    pub fn text(self) -> &'static str {
        match self {
            Self::Procedural => include_str!("../recipes/procedural.toml"),
            Self::ProceduralQuick => include_str!("../recipes/procedural-quick.toml"),
            Self::Faust => include_str!("../recipes/faust.toml"),
        }
    }

    /// The recipe's config.
    pub fn config(self) -> Result<TrainConfig, ConfigError> {
        TrainConfig::from_toml(self.text(), Path::new(&format!("recipes/{}.toml", self.name())))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_recipe_parses_and_is_found_by_name() {
        for recipe in Recipe::ALL {
            let config = recipe.config().unwrap_or_else(|e| panic!("{}: {e}", recipe.name()));
            assert_eq!(Recipe::from_name(recipe.name()), Ok(recipe));
            // A recipe leaves the up axis to the dataset.
            assert_eq!(config.up_axis, None, "{}", recipe.name());
            assert!(recipe.text().starts_with(&format!("# Recipe `{}`", recipe.name())));
        }
        let e = Recipe::from_name("faster").unwrap_err();
        assert!(e.contains("faster") && e.contains("faust") && e.contains("procedural"), "{e}");
        assert_eq!(Recipe::for_layout("faust"), Some(Recipe::Faust));
        assert_eq!(Recipe::for_layout("procedural"), Some(Recipe::Procedural));
        assert_eq!(Recipe::for_layout("tosca"), None);
    }
}

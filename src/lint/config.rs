//! `luxlint.toml`: which rules run, at which severity, with which options, and where
//! assets are searched. Unknown keys are errors (exit 2), so a typo never silently
//! disables a check.
//!
//! ```toml
//! select = ["composition", "schema"]        # rule ids or categories; default: all
//! ignore = ["invalid-variant-selection"]
//! asset-paths = ["assets", "/studio/lib"]   # relative to this file's folder
//! fail-on = "warning"                       # error (default), warning or info
//!
//! [per-file-ignores]
//! "legacy/**" = ["schema"]                  # globs relative to this file's folder
//! "*_wip.usda" = ["unresolved-asset"]       # no `/`: matches the file name anywhere
//!
//! [rules.unresolved-asset]
//! severity = "warning"
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::{Category, RuleMeta, Severity};

/// The name of the configuration file, searched upward from each checked file.
pub const FILE_NAME: &str = "luxlint.toml";

/// `[rules.<id>]`: a severity override and the rule's own options.
#[derive(Clone, Debug, Default)]
pub struct RuleSettings {
    pub severity: Option<Severity>,
    pub options: BTreeMap<String, toml::Value>,
}

/// A parsed `luxlint.toml` (or the defaults when there is none).
#[derive(Clone, Debug, Default)]
pub struct Config {
    /// Rule ids or categories to run; empty means all.
    pub select: Vec<String>,
    pub ignore: Vec<String>,
    /// (glob, rule ids or categories) pairs; globs match canonical file paths.
    pub per_file_ignores: Vec<(globset::GlobMatcher, Vec<String>)>,
    pub rules: BTreeMap<String, RuleSettings>,
    pub asset_paths: Vec<PathBuf>,
    pub fail_on: Option<Severity>,
    /// Where the config was read from.
    pub path: Option<PathBuf>,
}

/// A configuration file that cannot be used, and why.
#[derive(Debug)]
pub struct ConfigError {
    pub path: PathBuf,
    pub message: String,
}

impl std::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.path.display(), self.message)
    }
}

impl std::error::Error for ConfigError {}

/// Every rule a config may name: the registry's and the engine's own.
pub fn rule_meta(id: &str) -> Option<&'static RuleMeta> {
    crate::rules::all()
        .iter()
        .map(|r| r.meta())
        .chain(crate::check::ENGINE_RULES.iter().copied())
        .find(|m| m.id == id)
}

/// Is `name` a rule id or a category?
pub fn known_selector(name: &str) -> bool {
    Category::ALL.iter().any(|c| c.as_str() == name) || rule_meta(name).is_some()
}

fn strings(value: &toml::Value, key: &str) -> Result<Vec<String>, String> {
    let array = value
        .as_array()
        .ok_or_else(|| format!("`{key}` must be a list of strings"))?;
    array
        .iter()
        .map(|v| {
            v.as_str()
                .map(str::to_string)
                .ok_or_else(|| format!("`{key}` must be a list of strings"))
        })
        .collect()
}

fn selectors(value: &toml::Value, key: &str) -> Result<Vec<String>, String> {
    let names = strings(value, key)?;
    if let Some(bad) = names.iter().find(|n| !known_selector(n)) {
        return Err(format!(
            "`{key}` names `{bad}`, which is neither a rule nor a category"
        ));
    }
    Ok(names)
}

fn severity(value: &toml::Value, key: &str) -> Result<Severity, String> {
    value
        .as_str()
        .and_then(Severity::parse)
        .ok_or_else(|| format!("`{key}` must be \"error\", \"warning\" or \"info\", not {value}"))
}

/// A per-file-ignores glob: relative to `base`; one without `/` matches a file name in
/// any folder, as in .gitignore. `*` stays within one folder, `**` crosses folders.
fn file_glob(base: &Path, glob: &str) -> Result<globset::GlobMatcher, String> {
    let relative = if glob.contains('/') {
        glob.trim_start_matches("./").to_string()
    } else {
        format!("**/{glob}")
    };
    let pattern = if Path::new(&relative).is_absolute() {
        relative
    } else {
        format!(
            "{}/{relative}",
            globset::escape(&base.to_string_lossy()).trim_end_matches('/')
        )
    };
    globset::GlobBuilder::new(&pattern)
        .literal_separator(true)
        .build()
        .map(|g| g.compile_matcher())
        .map_err(|e| format!("bad glob `{glob}` in `per-file-ignores`: {e}"))
}

impl Config {
    /// Finds `luxlint.toml` in `start` (a file's folder, or a folder) or its ancestors.
    pub fn discover(start: &Path) -> Option<PathBuf> {
        let start = std::fs::canonicalize(start).ok()?;
        let mut dir = if start.is_dir() {
            Some(start.as_path())
        } else {
            start.parent()
        };
        while let Some(d) = dir {
            let candidate = d.join(FILE_NAME);
            if candidate.is_file() {
                return Some(candidate);
            }
            dir = d.parent();
        }
        None
    }

    /// Reads and parses a config file; relative paths in it are taken from its folder.
    pub fn load(path: &Path) -> Result<Config, ConfigError> {
        let error = |message: String| ConfigError {
            path: path.to_path_buf(),
            message,
        };
        let text = std::fs::read_to_string(path).map_err(|e| error(e.to_string()))?;
        let canonical = std::fs::canonicalize(path).map_err(|e| error(e.to_string()))?;
        let base = canonical.parent().unwrap_or(Path::new("/"));
        let mut config = Config::parse(&text, base).map_err(error)?;
        config.path = Some(canonical);
        Ok(config)
    }

    /// Parses config text; relative paths and globs are taken from `base` (which should
    /// be canonical, since globs match canonical paths).
    pub fn parse(text: &str, base: &Path) -> Result<Config, String> {
        let table: toml::Table = text.parse().map_err(|e: toml::de::Error| e.to_string())?;
        let mut config = Config::default();
        for (key, value) in &table {
            match key.as_str() {
                "select" => config.select = selectors(value, key)?,
                "ignore" => config.ignore = selectors(value, key)?,
                "asset-paths" => {
                    config.asset_paths =
                        strings(value, key)?.iter().map(|p| base.join(p)).collect();
                }
                "fail-on" => config.fail_on = Some(severity(value, key)?),
                "per-file-ignores" => {
                    let t = value
                        .as_table()
                        .ok_or("`per-file-ignores` must be a table of glob = [rules]")?;
                    for (glob, rules) in t {
                        let key = format!("per-file-ignores.\"{glob}\"");
                        config
                            .per_file_ignores
                            .push((file_glob(base, glob)?, selectors(rules, &key)?));
                    }
                }
                "rules" => {
                    let t = value.as_table().ok_or("`rules` must be a table")?;
                    for (id, settings) in t {
                        config
                            .rules
                            .insert(id.clone(), rule_settings(id, settings)?);
                    }
                }
                other => return Err(format!("unknown key `{other}`")),
            }
        }
        Ok(config)
    }

    /// Does `select` / `ignore` let the rule run at all?
    pub fn selected(&self, id: &str, category: Category) -> bool {
        let matches = |names: &[String]| names.iter().any(|n| n == id || n == category.as_str());
        (self.select.is_empty() || matches(&self.select)) && !matches(&self.ignore)
    }

    /// Does a `per-file-ignores` entry turn the rule off in this (canonical) file?
    pub fn ignored_in(&self, id: &str, category: Category, file: &Path) -> bool {
        self.per_file_ignores.iter().any(|(glob, names)| {
            glob.is_match(file) && names.iter().any(|n| n == id || n == category.as_str())
        })
    }

    /// Is the rule on for this file: selected and not ignored for it?
    pub fn enabled(&self, id: &str, category: Category, file: &Path) -> bool {
        let canonical = std::fs::canonicalize(file).unwrap_or_else(|_| file.to_path_buf());
        self.selected(id, category) && !self.ignored_in(id, category, &canonical)
    }

    /// The rule's configured severity, or its default.
    pub fn severity(&self, id: &str, default: Severity) -> Severity {
        self.rules
            .get(id)
            .and_then(|r| r.severity)
            .unwrap_or(default)
    }
}

fn rule_settings(id: &str, value: &toml::Value) -> Result<RuleSettings, String> {
    let Some(meta) = rule_meta(id) else {
        return Err(format!("`rules.{id}`: there is no rule `{id}`"));
    };
    let table = value
        .as_table()
        .ok_or_else(|| format!("`rules.{id}` must be a table"))?;
    let mut settings = RuleSettings::default();
    for (key, v) in table {
        if key == "severity" {
            settings.severity = Some(severity(v, &format!("rules.{id}.severity"))?);
        } else if meta.options.contains(&key.as_str()) {
            settings.options.insert(key.clone(), v.clone());
        } else {
            return Err(format!("`rules.{id}` has no option `{key}`"));
        }
    }
    Ok(settings)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Config, String> {
        Config::parse(text, Path::new("/project"))
    }

    #[test]
    fn unknown_keys_and_names_are_errors() {
        assert!(
            parse("selct = []")
                .unwrap_err()
                .contains("unknown key `selct`")
        );
        assert!(parse("ignore = [\"no-such-rule\"]").is_err());
        assert!(parse("[rules.no-such-rule]\nseverity = \"error\"").is_err());
        assert!(parse("[rules.syntax-error]\nbogus = 1").is_err());
        assert!(parse("[rules.syntax-error]\nseverity = \"fatal\"").is_err());
        assert!(parse("fail-on = 3").is_err());
        assert!(parse("select = \"composition\"").is_err());
        assert!(parse("[per-file-ignores]\n\"a/[\" = [\"composition\"]").is_err());
    }

    #[test]
    fn selection_by_id_and_category() {
        let config = parse("select = [\"composition\"]\nignore = [\"syntax-error\"]").unwrap();
        assert!(config.selected("unresolved-asset", Category::Composition));
        assert!(!config.selected("syntax-error", Category::Composition));
        assert!(!config.selected("unused-suppression", Category::Suppression));
    }

    #[test]
    fn per_file_globs_are_relative_to_the_config_and_stay_in_one_folder() {
        let config = parse(
            "[per-file-ignores]\n\"legacy/*.usda\" = [\"schema\"]\n\"*_wip.usda\" = [\"syntax-error\"]",
        )
        .unwrap();
        let schema = |p: &str| config.ignored_in("x", Category::Schema, Path::new(p));
        assert!(schema("/project/legacy/a.usda"));
        assert!(!schema("/project/legacy/deep/a.usda"));
        assert!(!schema("/elsewhere/legacy/a.usda"));
        let wip = |p: &str| config.ignored_in("syntax-error", Category::Composition, Path::new(p));
        assert!(wip("/project/x/y/set_wip.usda"));
        assert!(!wip("/project/x/set.usda"));
    }
}

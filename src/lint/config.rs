//! `luxlint.toml`: which rules run, at which severity, with which options, and where
//! assets are searched. Unknown keys are errors (exit 2), so a typo never silently
//! disables a check.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::{Category, Severity};

pub const FILE_NAME: &str = "luxlint.toml";

#[derive(Clone, Debug, Default)]
pub struct RuleSettings {
    pub severity: Option<Severity>,
    pub options: BTreeMap<String, toml::Value>,
}

#[derive(Clone, Debug, Default)]
pub struct Config {
    /// Rule ids or categories to run; empty means all.
    pub select: Vec<String>,
    pub ignore: Vec<String>,
    /// (glob, rule ids or categories) pairs, globs relative to the config's directory.
    pub per_file_ignores: Vec<(globset::GlobMatcher, Vec<String>)>,
    pub rules: BTreeMap<String, RuleSettings>,
    pub asset_paths: Vec<PathBuf>,
    pub fail_on: Option<Severity>,
    /// Where the config was read from.
    pub path: Option<PathBuf>,
}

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

/// Is `name` a rule id or a category?
fn known_selector(name: &str) -> bool {
    Category::ALL.iter().any(|c| c.as_str() == name)
        || crate::rules::all().iter().any(|r| r.meta().id == name)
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

impl Config {
    /// Finds `luxlint.toml` in `start` or its ancestors.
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

    pub fn load(path: &Path) -> Result<Config, ConfigError> {
        let error = |message: String| ConfigError {
            path: path.to_path_buf(),
            message,
        };
        let text = std::fs::read_to_string(path).map_err(|e| error(e.to_string()))?;
        let mut config =
            Config::parse(&text, path.parent().unwrap_or(Path::new("."))).map_err(error)?;
        config.path = Some(path.to_path_buf());
        Ok(config)
    }

    /// Parses config text; relative paths and globs are taken from `base`.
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
                "fail-on" => {
                    let s = value.as_str().unwrap_or_default();
                    config.fail_on = Some(Severity::parse(s).ok_or_else(|| {
                        format!("`fail-on` must be error, warning or info, not `{value}`")
                    })?);
                }
                "per-file-ignores" => {
                    let t = value
                        .as_table()
                        .ok_or("`per-file-ignores` must be a table")?;
                    for (glob, rules) in t {
                        let pattern = base.join(glob).to_string_lossy().into_owned();
                        let matcher = globset::Glob::new(&pattern)
                            .map_err(|e| format!("bad glob `{glob}`: {e}"))?
                            .compile_matcher();
                        config
                            .per_file_ignores
                            .push((matcher, selectors(rules, glob)?));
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

    /// Is the rule enabled for this file?
    pub fn enabled(&self, id: &str, category: Category, file: &Path) -> bool {
        let matches = |names: &[String]| names.iter().any(|n| n == id || n == category.as_str());
        if !self.select.is_empty() && !matches(&self.select) {
            return false;
        }
        if matches(&self.ignore) {
            return false;
        }
        !self
            .per_file_ignores
            .iter()
            .any(|(glob, names)| glob.is_match(file) && matches(names))
    }

    pub fn severity(&self, id: &str, default: Severity) -> Severity {
        self.rules
            .get(id)
            .and_then(|r| r.severity)
            .unwrap_or(default)
    }
}

fn rule_settings(id: &str, value: &toml::Value) -> Result<RuleSettings, String> {
    let Some(rule) = crate::rules::all().iter().find(|r| r.meta().id == id) else {
        return Err(format!("`rules.{id}`: there is no rule `{id}`"));
    };
    let table = value
        .as_table()
        .ok_or_else(|| format!("`rules.{id}` must be a table"))?;
    let mut settings = RuleSettings::default();
    for (key, v) in table {
        if key == "severity" {
            let s = v.as_str().unwrap_or_default();
            settings.severity =
                Some(Severity::parse(s).ok_or_else(|| {
                    format!("`rules.{id}.severity` must be error, warning or info")
                })?);
        } else if rule.meta().options.contains(&key.as_str()) {
            settings.options.insert(key.clone(), v.clone());
        } else {
            return Err(format!("`rules.{id}` has no option `{key}`"));
        }
    }
    Ok(settings)
}

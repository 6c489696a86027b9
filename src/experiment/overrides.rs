//! The precedence `study defaults` < the spec's `[params]` < a profile (`--profile`, carried as
//! an `@profile=<name>` entry, [`super::profile`]) < `--set key=value` (ripgrep's "last one
//! wins"), on TOML values, done once for every study.
//!
//! `--set` keys are relative to `[params]`: `--set agent.select.starts=5` sets `params.agent.select.starts`
//! (a leading `params.` is accepted and stripped). A `--set` key must already exist in the merged
//! defaults + file table; the value is parsed as a TOML literal (number, bool, string, array,
//! inline table) and falls back to a plain string, so `--set model=other.xml` works unquoted.

use toml::Value;

use super::profile::{Profile, PROFILE_PREFIX};
use super::registry::MovedKey;
use super::{ExperimentError, Result};

/// `defaults` < `file` < `overrides` (`key=value` arguments and `@profile=<name>` entries,
/// applied in order).
pub fn resolve(
    defaults: &toml::Table,
    file: &toml::Table,
    overrides: &[String],
) -> Result<toml::Table> {
    resolve_with_inert(defaults, file, overrides, &|_| Vec::new())
}

/// [`resolve`], where a profile skips the keys that `inert` lists for the params it is applied
/// to (keys of a part the study does not run, which the harness refuses to see changed).
pub fn resolve_with_inert(
    defaults: &toml::Table,
    file: &toml::Table,
    overrides: &[String],
    inert: &dyn Fn(&toml::Table) -> Vec<String>,
) -> Result<toml::Table> {
    let mut params = defaults.clone();
    merge_tables(&mut params, file);
    for arg in overrides {
        if let Some(name) = arg.strip_prefix(PROFILE_PREFIX) {
            let skip = inert(&params);
            name.parse::<Profile>()?.apply(&mut params, &skip)?;
            continue;
        }
        let (key, value) = parse_override(arg)?;
        set_path(&mut params, &key, value)?;
    }
    Ok(params)
}

/// Rejects every moved key ([`MovedKey`]) that the spec's `[params]` (`file`, from `origin`) or
/// a `--set` in `overrides` still uses: the error names the key that holds the setting now.
pub fn reject_moved(
    file: &toml::Table,
    origin: &str,
    overrides: &[String],
    moved: &[MovedKey],
) -> Result<()> {
    let error = |origin: &str, old: &str, new: &str| ExperimentError::MovedKey {
        origin: origin.to_string(),
        key: format!("params.{old}"),
        new: format!("params.{new}"),
    };
    for m in moved {
        if has_path(file, &m.old) {
            return Err(error(origin, &m.old, &m.new));
        }
    }
    // An inline table's keys are dotted keys below the one it sets.
    let mut keys = Vec::new();
    for arg in overrides.iter().filter(|a| !Profile::is_profile_entry(a)) {
        let (key, value) = parse_override(arg)?;
        dotted_keys(&key, &value, &mut keys);
    }
    for key in keys {
        for m in moved {
            // The key itself, or one below it (`agent.model.rprop.step_init` under
            // `agent.model.rprop`): the new key keeps the part below.
            if let Some(rest) = key.strip_prefix(m.old.as_str()) {
                if rest.is_empty() || rest.starts_with('.') {
                    return Err(error("--set", &key, &format!("{}{rest}", m.new)));
                }
            }
        }
    }
    Ok(())
}

/// `key` and, below it, the dotted key of every entry of an inline table `value`.
fn dotted_keys(key: &str, value: &Value, out: &mut Vec<String>) {
    out.push(key.to_string());
    if let Value::Table(t) = value {
        for (k, v) in t {
            dotted_keys(&format!("{key}.{k}"), v, out);
        }
    }
}

/// Whether the dotted `key` exists in `table`.
pub(crate) fn has_path(table: &toml::Table, key: &str) -> bool {
    get_path(table, key).is_some()
}

/// The value at the dotted `key` of `table`, if there is one.
pub(crate) fn get_path<'a>(table: &'a toml::Table, key: &str) -> Option<&'a Value> {
    let (parent, last) = match key.rsplit_once('.') {
        Some((parent, last)) => (Some(parent), last),
        None => (None, key),
    };
    let mut t = table;
    for part in parent.into_iter().flat_map(|p| p.split('.')) {
        match t.get(part) {
            Some(Value::Table(inner)) => t = inner,
            _ => return None,
        }
    }
    t.get(last)
}

/// A value as an error message shows it: a table by its keys, anything else as TOML, cut after
/// [`SHOWN_CHARS`] characters (a default table or a pasted array can run to kilobytes).
fn shown(v: &Value) -> String {
    let text = match v {
        Value::Table(t) if !t.is_empty() => {
            let keys: Vec<&str> = t.keys().map(String::as_str).collect();
            format!("{{ {} }}", keys.join(", "))
        }
        other => other.to_string(),
    };
    match text.char_indices().nth(SHOWN_CHARS) {
        Some((cut, _)) => format!("{} ...", &text[..cut]),
        None => text,
    }
}

/// How much of a value an error message shows ([`shown`]).
const SHOWN_CHARS: usize = 120;

fn invalid(origin: &str, key: impl Into<String>, reason: impl Into<String>) -> ExperimentError {
    ExperimentError::InvalidKey {
        origin: origin.to_string(),
        key: key.into(),
        reason: reason.into(),
    }
}

/// The TOML type name of a value (for error messages).
pub fn type_name(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a float",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a datetime",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

/// Deep-merges `over` into `base`: tables merge key by key, anything else is replaced.
pub fn merge_tables(base: &mut toml::Table, over: &toml::Table) {
    for (k, v) in over {
        match (base.get_mut(k), v) {
            (Some(Value::Table(b)), Value::Table(o)) => merge_tables(b, o),
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

/// Parses a `--set` value as a TOML literal (number, bool, string, array, inline table);
/// anything that is not a TOML literal is taken as a plain string.
pub fn parse_value(s: &str) -> Value {
    let s = s.trim();
    let doc = format!("v = {s}");
    match doc.parse::<toml::Table>() {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or_else(|| Value::String(s.to_string())),
        Err(_) => Value::String(s.to_string()),
    }
}

/// Splits `key=value` and parses the value ([`parse_value`]). A leading `params.` is stripped.
pub fn parse_override(arg: &str) -> Result<(String, Value)> {
    let (key, value) = arg
        .split_once('=')
        .ok_or_else(|| ExperimentError::BadOverride {
            arg: arg.to_string(),
        })?;
    let key = normalise_key(key.trim());
    if key.is_empty() || key.split('.').any(|p| p.is_empty()) {
        return Err(ExperimentError::BadOverride {
            arg: arg.to_string(),
        });
    }
    Ok((key, parse_value(value)))
}

/// Strips a leading `params.` from a `--set` key.
pub fn normalise_key(key: &str) -> String {
    key.strip_prefix("params.").unwrap_or(key).to_string()
}

/// Sets the dotted `key` (relative to `[params]`) in `params`. The key must exist; the value
/// must have the existing value's type (an integer is accepted for a float). An inline table
/// (`--set 'agent.select={starts=3}'`) sets its keys one by one, as the dotted keys
/// `agent.select.starts=3` would: the table's other keys keep their values, and each key must
/// exist. A table that is empty by default (a map of names to values) takes the new one whole.
pub fn set_path(params: &mut toml::Table, key: &str, value: Value) -> Result<()> {
    if let Value::Table(entries) = &value {
        if matches!(get_path(params, key), Some(Value::Table(t)) if !t.is_empty()) {
            for (k, v) in entries {
                set_path(params, &format!("{key}.{k}"), v.clone())?;
            }
            return Ok(());
        }
    }
    let origin = "--set";
    let parts: Vec<&str> = key.split('.').collect();
    let mut table = params;
    for (i, part) in parts.iter().enumerate() {
        let so_far = parts[..=i].join(".");
        let valid: Vec<String> = table.keys().cloned().collect();
        let Some(slot) = table.get_mut(*part) else {
            return Err(ExperimentError::UnknownKey {
                origin: origin.to_string(),
                key: format!("params.{so_far}"),
                valid: if valid.is_empty() {
                    vec!["(none)".to_string()]
                } else {
                    valid
                },
            });
        };
        if i + 1 == parts.len() {
            *slot = coerce(origin, &format!("params.{key}"), slot, value)?;
            return Ok(());
        }
        match slot {
            Value::Table(t) => table = t,
            other => {
                return Err(invalid(
                    origin,
                    format!("params.{so_far}"),
                    format!(
                        "is {} (`{}`), not a table, so `{key}` does not exist",
                        type_name(other),
                        shown(other)
                    ),
                ))
            }
        }
    }
    Ok(())
}

fn coerce(origin: &str, key: &str, old: &Value, new: Value) -> Result<Value> {
    match (old, new) {
        (Value::Float(_), Value::Integer(i)) => Ok(Value::Float(i as f64)),
        (Value::Table(_), v @ Value::Table(_)) => Ok(v),
        (o, n) if std::mem::discriminant(o) == std::mem::discriminant(&n) => Ok(n),
        (o, n) => Err(invalid(
            origin,
            key,
            format!(
                "expected {} (like `{}`), got {} `{}`",
                type_name(o),
                shown(o),
                type_name(&n),
                shown(&n)
            ),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> toml::Table {
        text.parse().unwrap()
    }

    #[test]
    fn precedence_defaults_file_set() {
        let defaults = table("gain = 1.0\nrate = 7\n[control]\nstarts = 1\niters = 20\n");
        let file = table("gain = 2.0\n[control]\nstarts = 3\n");
        let p = resolve(
            &defaults,
            &file,
            &["control.iters=40".into(), "params.rate=9".into()],
        )
        .unwrap();
        assert_eq!(p["gain"].as_float(), Some(2.0)); // file over default
        assert_eq!(p["control"]["starts"].as_integer(), Some(3)); // file over default
        assert_eq!(p["control"]["iters"].as_integer(), Some(40)); // --set over default
        assert_eq!(p["rate"].as_integer(), Some(9));
        // Last --set wins; integers become floats for float keys.
        let p = resolve(&defaults, &file, &["gain=3".into(), "gain=4".into()]).unwrap();
        assert_eq!(p["gain"].as_float(), Some(4.0));
    }

    #[test]
    fn set_unknown_key_names_key_and_valid_keys() {
        let defaults = table("gain = 1.0\n[control]\nstarts = 1\niters = 20\n");
        let file = toml::Table::new();
        let err = |set: &str| {
            resolve(&defaults, &file, &[set.to_string()])
                .unwrap_err()
                .to_string()
        };
        let e = err("control.strats=2");
        assert!(e.contains("params.control.strats"), "{e}");
        assert!(e.contains("iters") && e.contains("starts"), "{e}");
        let e = err("gain.x=2");
        assert!(e.contains("not a table"), "{e}");
        let e = err("gain=fast");
        assert!(e.contains("params.gain") && e.contains("float"), "{e}");
        assert!(resolve(&defaults, &file, &["gain".into()]).is_err());
    }

    #[test]
    fn an_inline_table_merges_key_by_key_like_dotted_keys() {
        let defaults = table("[agent.select]\nstarts = 1\nmax_iters = 20\n[gains]\n");
        let file = table("[agent.select]\nmax_iters = 2\n");
        let p = resolve(&defaults, &file, &["agent.select={starts=3}".into()]).unwrap();
        assert_eq!(p["agent"]["select"]["starts"].as_integer(), Some(3));
        assert_eq!(p["agent"]["select"]["max_iters"].as_integer(), Some(2));
        let dotted = resolve(&defaults, &file, &["agent.select.starts=3".into()]).unwrap();
        assert_eq!(p, dotted);
        // Each key of the inline table is checked as its dotted key would be.
        let e = resolve(&defaults, &file, &["agent={select={strats=3}}".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("params.agent.select.strats"), "{e}");
        let e = resolve(&defaults, &file, &["agent.select={starts=\"x\"}".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("params.agent.select.starts"), "{e}");
        // A map that is empty by default takes the table whole.
        let p = resolve(&defaults, &file, &["gains={j1=2.0}".into()]).unwrap();
        assert_eq!(p["gains"]["j1"].as_float(), Some(2.0));
    }

    #[test]
    fn a_moved_key_inside_an_inline_table_is_rejected() {
        let moved = [MovedKey {
            old: "agent.model.fit_iters".into(),
            new: "agent.model.fit.rprop.max_iters".into(),
        }];
        let e = reject_moved(
            &toml::Table::new(),
            "spec",
            &["agent.model={fit_iters=3}".into()],
            &moved,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("params.agent.model.fit.rprop.max_iters"), "{e}");
    }

    #[test]
    fn a_table_in_a_message_is_shown_by_its_keys_and_long_values_are_cut() {
        let defaults = table("[select]\nstarts = 1\nmax_iters = 20\n");
        let e = resolve(&defaults, &toml::Table::new(), &["select=[1]".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("like `{ max_iters, starts }`"), "{e}");
        let long = format!("select.starts=\"{}\"", "x".repeat(5000));
        let e = resolve(&defaults, &toml::Table::new(), &[long])
            .unwrap_err()
            .to_string();
        assert!(e.len() < 400, "{} bytes: {e}", e.len());
    }

    #[test]
    fn set_values_are_toml_literals_with_string_fallback() {
        assert_eq!(parse_value("5"), Value::Integer(5));
        assert_eq!(parse_value("2.5"), Value::Float(2.5));
        assert_eq!(parse_value("true"), Value::Boolean(true));
        assert_eq!(parse_value("\"a b\""), Value::String("a b".into()));
        assert_eq!(
            parse_value("models/x.xml"),
            Value::String("models/x.xml".into())
        );
        assert_eq!(
            parse_value("[1, 2]"),
            Value::Array(vec![Value::Integer(1), Value::Integer(2)])
        );
    }
}

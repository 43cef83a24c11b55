//! Dotted overrides of a TOML run configuration from the command line (`--set ppo.learning_rate=3e-4`),
//! shared by `hover-train` and the coordinator so that both read `--set` the same way.

/// Why an override could not be applied; each names the `--set` argument.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum OverrideError {
    #[error("--set {assignment}: not of the form key.path=value")]
    NotAnAssignment { assignment: String },
    #[error("--set {assignment}: the key '{key}' has an empty part")]
    EmptyKey { assignment: String, key: String },
    #[error("--set {assignment}: '{parent}' in '{key}' is not a table")]
    NotATable {
        assignment: String,
        key: String,
        parent: String,
    },
    /// The configuration refused the value (unknown field, wrong type, out of range).
    #[error("--set {assignment}: {message}")]
    Rejected { assignment: String, message: String },
}

/// The `key.path` of `key.path=value`, trimmed.
pub fn override_key(assignment: &str) -> Option<&str> {
    assignment.split_once('=').map(|(key, _)| key.trim())
}

/// Sets `a.b.c = value` in `table`; the value is parsed as TOML (so `3e-4`, `true`, `"x"`, `[1, 2]`),
/// and taken as a string when it does not parse. A table on the way that `table` does not hold starts
/// as the same table of `defaults` (the configuration's defaults), so that one field of it can be set
/// alone: the others keep their defaults instead of going missing. Where `defaults` has none either, it
/// starts empty.
pub fn apply_override(table: &mut toml::Table, defaults: &toml::Table, assignment: &str) -> Result<(), OverrideError> {
    let (key, raw) = assignment
        .split_once('=')
        .ok_or_else(|| OverrideError::NotAnAssignment {
            assignment: assignment.to_string(),
        })?;
    let key = key.trim();
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(OverrideError::EmptyKey {
            assignment: assignment.to_string(),
            key: key.to_string(),
        });
    }
    let value = parse_value(raw.trim());
    let (last, parents) = parts.split_last().expect("split yields at least one part");
    let mut current = table;
    let mut default = Some(defaults);
    for parent in parents {
        default = default.and_then(|d| d.get(*parent)).and_then(toml::Value::as_table);
        let entry = current
            .entry(parent.to_string())
            .or_insert_with(|| toml::Value::Table(default.cloned().unwrap_or_default()));
        current = entry.as_table_mut().ok_or_else(|| OverrideError::NotATable {
            assignment: assignment.to_string(),
            key: key.to_string(),
            parent: parent.to_string(),
        })?;
    }
    current.insert(last.to_string(), value);
    Ok(())
}

/// Applies `overrides` in order to `table` (tables it lacks start from `defaults`, as in
/// [`apply_override`]), then runs `check` (the configuration's own parsing and
/// validation) on the result. When `check` refuses it, the error names the first override that `check`
/// refuses on its own; overrides valid only together (a minimum and a maximum moved past each other)
/// are accepted, since only the result is checked.
pub fn apply_overrides(
    table: &mut toml::Table,
    defaults: &toml::Table,
    overrides: &[String],
    mut check: impl FnMut(&toml::Table) -> Result<(), String>,
) -> Result<(), OverrideError> {
    if overrides.is_empty() {
        return Ok(());
    }
    let base = table.clone();
    for assignment in overrides {
        apply_override(table, defaults, assignment)?;
    }
    let Err(message) = check(table) else {
        return Ok(());
    };
    let culprit = check(&base).is_ok().then(|| {
        overrides.iter().find_map(|assignment| {
            let mut alone = base.clone();
            apply_override(&mut alone, defaults, assignment).ok()?;
            check(&alone).err().map(|message| (assignment.clone(), message))
        })
    });
    let (assignment, message) = culprit
        .flatten()
        .unwrap_or_else(|| (overrides.join(" --set "), message));
    Err(OverrideError::Rejected { assignment, message })
}

fn parse_value(raw: &str) -> toml::Value {
    let wrapped = format!("v = {raw}");
    match toml::from_str::<toml::Table>(&wrapped) {
        Ok(mut t) => t.remove("v").unwrap_or_else(|| toml::Value::String(raw.to_string())),
        Err(_) => toml::Value::String(raw.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> toml::Table {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn values_take_their_toml_types_and_tables_are_created() {
        let mut t = table("[ppo]\nlearning_rate = 1.0\n");
        for assignment in [
            "ppo.learning_rate=3e-4",
            "env.num_envs = 7",
            "name=run-a",
            "flag=true",
            "list=[1, 2]",
            "quoted=\"x y\"",
        ] {
            apply_override(&mut t, &toml::Table::new(), assignment).unwrap();
        }
        assert_eq!(t["ppo"]["learning_rate"].as_float(), Some(3e-4));
        assert_eq!(t["env"]["num_envs"].as_integer(), Some(7));
        assert_eq!(t["name"].as_str(), Some("run-a"));
        assert_eq!(t["flag"].as_bool(), Some(true));
        assert_eq!(t["list"].as_array().map(Vec::len), Some(2));
        assert_eq!(t["quoted"].as_str(), Some("x y"));
    }

    #[test]
    fn malformed_assignments_are_named() {
        let mut t = table("a = 1\n");
        let none = toml::Table::new();
        let e = apply_override(&mut t, &none, "novalue").unwrap_err();
        assert!(matches!(e, OverrideError::NotAnAssignment { .. }));
        assert!(e.to_string().contains("novalue"), "{e}");
        let e = apply_override(&mut t, &none, "a..b=1").unwrap_err();
        assert!(e.to_string().contains("a..b"), "{e}");
        let e = apply_override(&mut t, &none, "a.b=1").unwrap_err();
        assert!(
            matches!(&e, OverrideError::NotATable { parent, .. } if parent == "a"),
            "{e}"
        );
        assert_eq!(override_key(" x.y = 2"), Some("x.y"));
    }

    #[test]
    fn a_refused_value_names_its_override() {
        let check = |t: &toml::Table| match t.get("n").map(|v| v.as_integer()) {
            Some(None) => Err("n: expected an integer".to_string()),
            _ => Ok(()),
        };
        let mut t = table("n = 1\n");
        let e = apply_overrides(&mut t, &toml::Table::new(), &["m=2".into(), "n=abc".into()], check).unwrap_err();
        assert_eq!(
            e,
            OverrideError::Rejected {
                assignment: "n=abc".into(),
                message: "n: expected an integer".into()
            }
        );
        assert!(e.to_string().contains("n=abc"), "{e}");
        let mut t = table("n = 1\n");
        apply_overrides(&mut t, &toml::Table::new(), &["n=3".into()], check).unwrap();
        assert_eq!(t["n"].as_integer(), Some(3));
    }

    #[test]
    fn overrides_valid_only_together_are_accepted() {
        let check = |t: &toml::Table| {
            let (lo, hi) = (t["lo"].as_integer().unwrap(), t["hi"].as_integer().unwrap());
            if lo <= hi {
                Ok(())
            } else {
                Err(format!("lo {lo} > hi {hi}"))
            }
        };
        let mut t = table("lo = 0\nhi = 1\n");
        apply_overrides(&mut t, &toml::Table::new(), &["lo=5".into(), "hi=9".into()], check).unwrap();
        let mut t = table("lo = 0\nhi = 1\n");
        let e = apply_overrides(&mut t, &toml::Table::new(), &["lo=5".into()], check).unwrap_err();
        assert!(
            e.to_string().contains("lo=5") && e.to_string().contains("lo 5 > hi 1"),
            "{e}"
        );
    }

    #[test]
    fn regression_one_field_of_a_table_the_file_lacks_keeps_the_others_defaults() {
        // `--set env.randomization.friction.enabled=false` over a file without that table used to leave
        // `friction = { enabled = false }`, which the configuration refused for its missing `range`.
        let defaults = table("[env.friction]\nenabled = true\nrange = [0.7, 1.3]\n");
        let mut t = table("[env]\nnum_envs = 4\n");
        apply_override(&mut t, &defaults, "env.friction.enabled=false").unwrap();
        assert_eq!(t["env"]["num_envs"].as_integer(), Some(4));
        assert_eq!(t["env"]["friction"]["enabled"].as_bool(), Some(false));
        assert_eq!(t["env"]["friction"]["range"].as_array().map(Vec::len), Some(2));
        // A table the file holds is not filled in: the file's own choice stands.
        let mut t = table("[env.friction]\nenabled = true\n");
        apply_override(&mut t, &defaults, "env.friction.enabled=false").unwrap();
        assert!(t["env"]["friction"].get("range").is_none());
    }
}

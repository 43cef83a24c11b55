//! Names that become paths: only a safe character set, so no name can escape the store directory.

use super::StoreError;

const MAX_NAME_LEN: usize = 96;
/// Reserved for the manifest inside each checkpoint directory.
pub(super) const MANIFEST_FILE: &str = "manifest.json";

fn is_safe_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.'
}

/// Checks a run, phase or checkpoint id: `[A-Za-z0-9_.-]`, not starting with '.'.
pub(super) fn check_name(field: &'static str, value: &str) -> Result<(), StoreError> {
    let invalid = |reason| {
        Err(StoreError::InvalidName {
            field,
            value: value.to_string(),
            reason,
        })
    };
    if value.is_empty() {
        return invalid("is empty");
    }
    if value.len() > MAX_NAME_LEN {
        return invalid("is longer than 96 characters");
    }
    if value.starts_with('.') {
        return invalid("starts with '.'");
    }
    if !value.chars().all(is_safe_char) {
        return invalid("may contain only ASCII letters, digits, '_', '-' and '.'");
    }
    Ok(())
}

/// Checks a file name inside a checkpoint.
pub(super) fn check_file_name(value: &str) -> Result<(), StoreError> {
    check_name("file name", value)?;
    if value == MANIFEST_FILE {
        return Err(StoreError::InvalidName {
            field: "file name",
            value: value.to_string(),
            reason: "is reserved",
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_that_could_escape_the_store_are_refused() {
        for bad in ["", "..", ".hidden", "a/b", "a\\b", "ü", "a b"] {
            assert!(check_name("run", bad).is_err(), "{bad:?}");
        }
        assert!(check_name("run", "h1-ppo_2.v1").is_ok());
        assert!(check_file_name(MANIFEST_FILE).is_err());
    }
}

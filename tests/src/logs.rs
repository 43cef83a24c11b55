//! The roles' log events as a test reads them: run with `HOVER_LOG_FORMAT=json`, each event is one JSON
//! object per line with its fields at the top level. Tests look events up by message and read fields,
//! never free text.

use serde_json::{Map, Value};

/// Set on a role's environment to get JSON logs.
pub const FORMAT_VARIABLE: &str = "HOVER_LOG_FORMAT";

/// One log event: `message`, `level`, `target` and the event's own fields.
#[derive(Clone, Debug)]
pub struct Event(pub Map<String, Value>);

impl Event {
    pub fn message(&self) -> &str {
        self.str("message").unwrap_or_default()
    }

    /// A field as a string (a string field, or a number or boolean written as JSON).
    pub fn str(&self, field: &str) -> Option<&str> {
        self.0.get(field).and_then(Value::as_str)
    }

    pub fn u64(&self, field: &str) -> Option<u64> {
        self.0.get(field).and_then(Value::as_u64)
    }
}

/// The events of a log's text; lines that are not JSON objects (a panic message, a library's own print)
/// are skipped.
pub fn events(text: &str) -> Vec<Event> {
    text.lines()
        .filter_map(|line| match serde_json::from_str::<Value>(line) {
            Ok(Value::Object(fields)) => Some(Event(fields)),
            _ => None,
        })
        .collect()
}

/// The first event with this message.
pub fn find<'a>(events: &'a [Event], message: &str) -> Option<&'a Event> {
    events.iter().find(|e| e.message() == message)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn events_are_read_by_field_and_other_lines_skipped() {
        let text = concat!(
            "{\"timestamp\":\"t\",\"level\":\"INFO\",\"message\":\"listening\",\"address\":\"127.0.0.1:5\",\"epoch\":3,\"target\":\"c\"}\n",
            "thread 'main' panicked\n",
            "[1, 2]\n",
        );
        let events = events(text);
        assert_eq!(events.len(), 1);
        let listening = find(&events, "listening").unwrap();
        assert_eq!(listening.str("address"), Some("127.0.0.1:5"));
        assert_eq!(listening.u64("epoch"), Some(3));
        assert!(find(&events, "panicked").is_none());
    }
}

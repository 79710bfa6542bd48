//! A scenario as it was given, before it is read: the tree of a parsed TOML file or of a
//! Python dict, with numpy columns kept as columns. [`super::schema`] reads it.

use std::string::String;
use std::vec::Vec;

/// One value of a scenario file or dict.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// Python's `None`: a missing value (an optional key takes its default; a required
    /// one is refused as the wrong type).
    Null,
    /// `true` / `false`.
    Bool(bool),
    /// An integer that fits in 64 bits.
    Int(i64),
    /// An integer too large for 64 bits, as its decimal text (refused where read, with
    /// the field named).
    BigInt(String),
    /// A float.
    Float(f64),
    /// A string.
    Str(String),
    /// A list (TOML array, Python list or tuple).
    List(Vec<Value>),
    /// A table, keys in their order (TOML table, Python dict).
    Table(Vec<(String, Value)>),
    /// A column of floats (a 1-D float64 numpy array), read without one value per entry.
    Floats(Vec<f64>),
    /// A column of non-negative integers (a 1-D unsigned numpy array).
    Indices(Vec<u32>),
    /// Anything else (a Python object of another type), by its type name and a short
    /// text of it; refused where read.
    Other {
        /// The type's name.
        type_name: String,
        /// A short text of the value.
        text: String,
    },
}

impl Value {
    /// A table of the entries, in order.
    pub fn table<'a>(entries: impl IntoIterator<Item = (&'a str, Value)>) -> Value {
        Value::Table(
            entries
                .into_iter()
                .map(|(k, v)| (String::from(k), v))
                .collect(),
        )
    }

    /// `type value` for messages: `str '1e-3'`, `bool true`, `list of 3`.
    pub fn describe(&self) -> String {
        use std::format;
        match self {
            Value::Null => String::from("None"),
            Value::Bool(b) => format!("bool {}", if *b { "True" } else { "False" }),
            Value::Int(i) => format!("int {i}"),
            Value::BigInt(s) => {
                let digits = s.trim_start_matches('-').len();
                format!("an integer of {digits} digits")
            }
            Value::Float(x) => format!("float {x}"),
            Value::Str(s) => {
                let short: String = s.chars().take(40).collect();
                let more = if s.chars().count() > 40 { "..." } else { "" };
                format!("str {}{more}", quoted(&short))
            }
            Value::List(items) => format!("a list of {}", items.len()),
            Value::Table(_) => String::from("a table"),
            Value::Floats(c) => format!("a float array of {}", c.len()),
            Value::Indices(c) => format!("an integer array of {}", c.len()),
            Value::Other { type_name, text } => format!("{type_name} {text}"),
        }
    }

    /// The value of `key` in a table (`None` for a missing key or a non-table).
    pub fn get(&self, key: &str) -> Option<&Value> {
        match self {
            Value::Table(entries) => entries.iter().find(|(k, _)| k == key).map(|(_, v)| v),
            _ => None,
        }
    }

    /// A table's value of `key` to change (`None` for a missing key or a non-table).
    pub fn get_mut(&mut self, key: &str) -> Option<&mut Value> {
        match self {
            Value::Table(entries) => entries.iter_mut().find(|(k, _)| k == key).map(|(_, v)| v),
            _ => None,
        }
    }

    /// A table's value of `key`, inserted (at the end) when missing.
    pub(crate) fn entry(entries: &mut Vec<(String, Value)>, key: &str) -> usize {
        match entries.iter().position(|(k, _)| k == key) {
            Some(i) => i,
            None => {
                entries.push((String::from(key), Value::Table(Vec::new())));
                entries.len() - 1
            }
        }
    }
}

/// `'text'`, as Python writes a string (messages are read by Python users).
pub fn quoted(text: &str) -> String {
    std::format!("'{}'", text.replace('\\', "\\\\").replace('\'', "\\'"))
}

/// `['a', 'b']`, as Python writes a list of strings.
pub fn quoted_list(items: &[&str]) -> String {
    let inner: Vec<String> = items.iter().map(|s| quoted(s)).collect();
    std::format!("[{}]", inner.join(", "))
}

//! Where in a scenario a value sits: a path of keys and list positions, such as
//! `followers[2].trigger.c0`. Errors carry one; it is rendered to text once, where the
//! error is shown.

use std::fmt;
use std::string::String;
use std::vec::Vec;

/// One step of a [`FieldPath`]: a key of a table or a position in a list.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Seg {
    /// A table's key (`simulation`, `dt`).
    Key(String),
    /// A position in a list. Followers are numbered 1..N as in the frames; every other
    /// list (`graph.adjacency`, `graph.pinning`, `graph.edges`, vectors) from 0.
    Index(usize),
}

/// A path into a scenario (`[]` is the scenario itself).
#[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
pub struct FieldPath(Vec<Seg>);

impl FieldPath {
    /// The scenario itself.
    pub fn root() -> Self {
        FieldPath(Vec::new())
    }

    /// This path, then `key`.
    pub fn key(&self, key: &str) -> Self {
        let mut out = self.clone();
        out.0.push(Seg::Key(String::from(key)));
        out
    }

    /// This path, then position `index`.
    pub fn index(&self, index: usize) -> Self {
        let mut out = self.clone();
        out.0.push(Seg::Index(index));
        out
    }

    /// This path, then `other`.
    pub fn join(&self, other: &FieldPath) -> Self {
        let mut out = self.clone();
        out.0.extend(other.0.iter().cloned());
        out
    }

    /// The first `n` steps of this path.
    pub fn prefix(&self, n: usize) -> Self {
        FieldPath(self.0[..n.min(self.0.len())].to_vec())
    }

    /// The steps.
    pub fn segments(&self) -> &[Seg] {
        &self.0
    }

    /// True for the scenario itself.
    pub fn is_root(&self) -> bool {
        self.0.is_empty()
    }

    /// Reads the text form (`followers[2].x0`, `graph.edges[3][0]`): keys separated by
    /// dots, positions in brackets. `None` when it is not of that form (an empty key, an
    /// unclosed bracket, a position that is not a number).
    pub fn parse(text: &str) -> Option<Self> {
        let mut out = Vec::new();
        if text.is_empty() {
            return Some(FieldPath(out));
        }
        for part in text.split('.') {
            let (key, mut rest) = match part.find('[') {
                Some(b) => (&part[..b], &part[b..]),
                None => (part, ""),
            };
            if key.contains(']') || (key.is_empty() && (out.is_empty() || rest.is_empty())) {
                return None;
            }
            if !key.is_empty() {
                out.push(Seg::Key(String::from(key)));
            }
            while !rest.is_empty() {
                let close = rest.find(']')?;
                if !rest.starts_with('[') {
                    return None;
                }
                out.push(Seg::Index(rest[1..close].parse().ok()?));
                rest = &rest[close + 1..];
            }
        }
        Some(FieldPath(out))
    }
}

impl fmt::Display for FieldPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (k, seg) in self.0.iter().enumerate() {
            match seg {
                Seg::Key(key) if k == 0 => f.write_str(key)?,
                Seg::Key(key) => write!(f, ".{key}")?,
                Seg::Index(i) => write!(f, "[{i}]")?,
            }
        }
        Ok(())
    }
}

/// A path written as text in the code (`"simulation.dt"`); text that is not a path is
/// kept as one key.
impl From<&str> for FieldPath {
    fn from(text: &str) -> Self {
        FieldPath::parse(text).unwrap_or_else(|| FieldPath(std::vec![Seg::Key(String::from(text))]))
    }
}

impl From<String> for FieldPath {
    fn from(text: String) -> Self {
        FieldPath::from(text.as_str())
    }
}

impl From<&FieldPath> for FieldPath {
    fn from(path: &FieldPath) -> Self {
        path.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::string::ToString;

    #[test]
    fn text_and_segments_agree() {
        let p = FieldPath::root()
            .key("followers")
            .index(2)
            .key("trigger")
            .key("c0");
        assert_eq!(p.to_string(), "followers[2].trigger.c0");
        assert_eq!(FieldPath::parse("followers[2].trigger.c0"), Some(p));
        let q = FieldPath::root()
            .key("graph")
            .key("adjacency")
            .index(2)
            .index(1);
        assert_eq!(q.to_string(), "graph.adjacency[2][1]");
        assert_eq!(FieldPath::parse(&q.to_string()), Some(q));
        assert_eq!(FieldPath::parse(""), Some(FieldPath::root()));
        for bad in ["a..b", "a[", "a[x]", "[1]", "a]b"] {
            assert_eq!(FieldPath::parse(bad), None, "{bad}");
        }
    }
}

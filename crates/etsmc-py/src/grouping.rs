//! Numbering the kinds of a long list of followers (docs/scenario.md, "The follower
//! table (large swarms)"): a kind is a distinct `(dynamics, disturbance, trigger)`,
//! numbered in the order first seen. One routine for both lists ([`crate::followers`]):
//! Follower objects, whose fields are compared as Python compares them (`==` and hash),
//! and `[[followers]]` dicts, whose fields are compared as the trees the reader reads
//! ([`Value`], floats by their bits), so a trigger given as a dict groups too.
//!
//! A value seen before is found by its [`Identity`] (the same object, or a short tuple
//! or list of the same objects) without comparing it again: followers of a few kinds
//! share their strings, or tuples of the same strings.

use std::collections::HashMap;
use std::hash::{BuildHasher, Hash, Hasher};

use etsmc_core::sim::Value;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use crate::convert::value;

/// How the fields of followers are compared.
#[derive(Clone, Copy)]
pub enum Compare {
    /// As Python compares them (`==` and hash): a field that cannot be hashed cannot be
    /// grouped.
    Python,
    /// As the trees the reader reads ([`value`]), floats by their bits.
    Tree,
}

/// A list with more kinds than one per this many followers is not grouped: its
/// followers are nearly all different, and grouping them would save nothing.
pub const FOLLOWERS_PER_KIND: usize = 8;

/// Numbers the kinds in the order they are first seen, each field numbered by its
/// [`Values`]; at most [`FOLLOWERS_PER_KIND`]-th of the followers.
pub struct Kinds<'py> {
    /// The last kinds found, by the [`Identity`] of their three fields.
    recent: Recent<{ 3 * (1 + SHORT) }>,
    fields: [Values<'py>; 3],
    by_fields: HashMap<[u32; 3], u32, Addresses>,
    /// The fields of each kind's first follower.
    pub first: Vec<[Bound<'py, PyAny>; 3]>,
    /// The numbers of each kind's fields in their [`Values`].
    ids: Vec<[u32; 3]>,
    most: usize,
}

impl<'py> Kinds<'py> {
    /// The kinds of a list of `n` followers whose fields are compared by `compare`.
    pub fn new(py: Python<'py>, compare: Compare, n: usize) -> Self {
        Kinds {
            recent: Recent::new(),
            fields: [0; 3].map(|_| Values::new(py, compare)),
            by_fields: HashMap::default(),
            first: Vec::new(),
            ids: Vec::new(),
            most: n / FOLLOWERS_PER_KIND,
        }
    }

    /// The kind of a follower of fields `parts` (`dynamics`, `disturbance`, `trigger`),
    /// or `None` when they cannot be grouped (a field Python cannot hash) or the kinds
    /// would be too many. Raises what comparing two fields raises.
    pub fn of(&mut self, parts: [Bound<'py, PyAny>; 3]) -> PyResult<Option<u32>> {
        let ids = parts.each_ref().map(identity);
        let mut key = [0; 3 * (1 + SHORT)];
        for (slot, id) in key.chunks_exact_mut(1 + SHORT).zip(&ids) {
            slot.copy_from_slice(id);
        }
        if let Some(q) = self.recent.find(&key) {
            return Ok(Some(q));
        }
        let q = self.by_fields(parts, ids)?;
        if let Some(q) = q {
            self.recent.put(key, q);
        }
        Ok(q)
    }

    fn by_fields(
        &mut self,
        parts: [Bound<'py, PyAny>; 3],
        ids: [Identity; 3],
    ) -> PyResult<Option<u32>> {
        let mut numbers = [0; 3];
        for ((values, part), (id, number)) in
            (self.fields.iter_mut().zip(&parts)).zip(ids.into_iter().zip(&mut numbers))
        {
            let Some(found) = values.of(part, id)? else {
                return Ok(None);
            };
            *number = found;
        }
        let next = self.first.len() as u32;
        let q = *self.by_fields.entry(numbers).or_insert(next);
        if q == next {
            if self.first.len() >= self.most {
                return Ok(None);
            }
            self.first.push(parts);
            self.ids.push(numbers);
        }
        Ok(Some(q))
    }

    /// The trees of kind `q`'s fields (compared by [`Compare::Tree`]).
    pub fn trees(&self, q: usize) -> [&Value; 3] {
        let ids = self.ids[q];
        [0, 1, 2].map(|f| &self.fields[f].trees[ids[f] as usize])
    }
}

/// The last few keys found and their numbers, most recent first: followers of a few
/// kinds, often in a cycle, are found without hashing.
struct Recent<const W: usize>([([usize; W], u32); RECENT]);

/// How many keys a [`Recent`] holds.
const RECENT: usize = 8;

impl<const W: usize> Recent<W> {
    fn new() -> Self {
        // No key is all ones: an address is not, nor is a tuple's length.
        Recent([([usize::MAX; W], 0); RECENT])
    }

    fn find(&mut self, key: &[usize; W]) -> Option<u32> {
        // Word by word (comparing the arrays whole calls memcmp, which costs more here).
        let k = (self.0.iter()).position(|r| r.0.iter().zip(key).all(|(a, b)| a == b))?;
        self.0[..=k].rotate_right(1);
        Some(self.0[0].1)
    }

    fn put(&mut self, key: [usize; W], q: u32) {
        self.0.rotate_right(1);
        self.0[0] = (key, q);
    }
}

/// Numbers distinct values in the order they are first seen, compared by their
/// [`Compare`]. A value seen before is found by its [`Identity`], without comparing
/// it again.
struct Values<'py> {
    compare: Compare,
    by_value: Bound<'py, PyDict>,
    by_tree: HashMap<Exact, u32>,
    /// The tree of each value ([`Compare::Tree`]).
    trees: Vec<Value>,
    by_identity: HashMap<Identity, u32, Addresses>,
    recent: Recent<{ 1 + SHORT }>,
}

/// What makes two values one without comparing them: the same object, or for a short
/// tuple or list (the m expressions of a follower's dynamics, made anew for each
/// follower) the same objects in it. Addresses stay valid while the lists keep the
/// values alive.
type Identity = [usize; 1 + SHORT];

/// How many identities a [`Values`] keeps: values that are new objects for every
/// follower (the strings of a parsed file) are compared by value, not kept one by one.
const IDENTITIES: usize = 1024;

/// The longest tuple or list identified by its entries.
const SHORT: usize = 4;

fn identity(v: &Bound<'_, PyAny>) -> Identity {
    let mut key = [0; 1 + SHORT];
    let mut entries = |len: usize, items: &mut dyn Iterator<Item = usize>| {
        key[0] = len;
        for (slot, x) in key[1..].iter_mut().zip(items) {
            *slot = x;
        }
    };
    match (v.cast_exact::<PyTuple>(), v.cast_exact::<PyList>()) {
        (Ok(t), _) if t.len() <= SHORT => {
            entries(t.len(), &mut t.iter_borrowed().map(|x| x.as_ptr() as usize));
        }
        // A list's lengths after a tuple's: a list is never taken for a tuple.
        (_, Ok(l)) if l.len() <= SHORT => {
            entries(
                1 + SHORT + l.len(),
                &mut l.iter().map(|x| x.as_ptr() as usize),
            );
        }
        _ => {
            key[0] = usize::MAX;
            key[1] = v.as_ptr() as usize;
        }
    }
    key
}

impl<'py> Values<'py> {
    fn new(py: Python<'py>, compare: Compare) -> Self {
        Values {
            compare,
            by_value: PyDict::new(py),
            by_tree: HashMap::new(),
            trees: Vec::new(),
            by_identity: HashMap::default(),
            recent: Recent::new(),
        }
    }

    /// The number of `v`, whose [`identity`] is `key`; `None` when Python cannot hash it.
    fn of(&mut self, v: &Bound<'py, PyAny>, key: Identity) -> PyResult<Option<u32>> {
        if let Some(id) = self.recent.find(&key) {
            return Ok(Some(id));
        }
        let id = match self.by_identity.get(&key) {
            Some(&id) => id,
            None => {
                let Some(id) = self.by_value(v)? else {
                    return Ok(None);
                };
                if self.by_identity.len() < IDENTITIES {
                    self.by_identity.insert(key, id);
                }
                id
            }
        };
        self.recent.put(key, id);
        Ok(Some(id))
    }

    fn by_value(&mut self, v: &Bound<'py, PyAny>) -> PyResult<Option<u32>> {
        match self.compare {
            Compare::Python => match self.by_value.get_item(v) {
                Ok(Some(id)) => Ok(Some(id.extract()?)),
                Ok(None) => {
                    let id = self.by_value.len() as u32;
                    self.by_value.set_item(v, id)?;
                    Ok(Some(id))
                }
                Err(e) if e.is_instance_of::<PyTypeError>(v.py()) => Ok(None),
                Err(e) => Err(e),
            },
            Compare::Tree => {
                let tree = Exact(value(v));
                if let Some(&id) = self.by_tree.get(&tree) {
                    return Ok(Some(id));
                }
                let id = self.trees.len() as u32;
                self.trees.push(tree.0.clone());
                self.by_tree.insert(tree, id);
                Ok(Some(id))
            }
        }
    }
}

/// A tree compared entry by entry, floats by their bits (so a NaN is one value, and 0.0
/// and -0.0 two), and hashed alike.
struct Exact(Value);

impl PartialEq for Exact {
    fn eq(&self, other: &Exact) -> bool {
        same(&self.0, &other.0)
    }
}

impl Eq for Exact {}

impl Hash for Exact {
    fn hash<H: Hasher>(&self, h: &mut H) {
        hash_tree(&self.0, h);
    }
}

fn same(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Float(x), Value::Float(y)) => x.to_bits() == y.to_bits(),
        (Value::Floats(x), Value::Floats(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(x, y)| x.to_bits() == y.to_bits())
        }
        (Value::List(x), Value::List(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(x, y)| same(x, y))
        }
        (Value::Table(x), Value::Table(y)) => {
            x.len() == y.len() && (x.iter().zip(y)).all(|((kx, x), (ky, y))| kx == ky && same(x, y))
        }
        _ => a == b,
    }
}

fn hash_tree<H: Hasher>(v: &Value, h: &mut H) {
    std::mem::discriminant(v).hash(h);
    match v {
        Value::Null => {}
        Value::Bool(b) => b.hash(h),
        Value::Int(i) => i.hash(h),
        Value::BigInt(s) | Value::Str(s) => s.hash(h),
        Value::Float(x) => x.to_bits().hash(h),
        Value::List(items) => {
            items.len().hash(h);
            items.iter().for_each(|x| hash_tree(x, h));
        }
        Value::Table(entries) => {
            entries.len().hash(h);
            for (k, x) in entries {
                k.hash(h);
                hash_tree(x, h);
            }
        }
        Value::Floats(c) => c.iter().for_each(|x| x.to_bits().hash(h)),
        Value::Indices(c) => c.hash(h),
        Value::Other { type_name, text } => (type_name, text).hash(h),
    }
}

/// Hashes addresses by a multiply and rotate (std's default hasher guards against
/// chosen keys, which addresses are not, at several times the cost).
#[derive(Default, Clone, Copy)]
struct Addresses;

impl BuildHasher for Addresses {
    type Hasher = AddressHasher;
    fn build_hasher(&self) -> AddressHasher {
        AddressHasher(0)
    }
}

struct AddressHasher(u64);

impl Hasher for AddressHasher {
    fn finish(&self) -> u64 {
        // The product's high bits are mixed, its low ones not (addresses end in zeros):
        // folded, so that the table's buckets (picked by the low bits) are spread.
        self.0 ^ (self.0 >> 32)
    }
    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut word = [0u8; 8];
            word[..chunk.len()].copy_from_slice(chunk);
            self.write_u64(u64::from_le_bytes(word));
        }
    }
    fn write_usize(&mut self, i: usize) {
        self.write_u64(i as u64);
    }
    fn write_u64(&mut self, i: u64) {
        self.0 = (self.0.rotate_left(5) ^ i).wrapping_mul(0x517c_c1b7_2722_0a95);
    }
}

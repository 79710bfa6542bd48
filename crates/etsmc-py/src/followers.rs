//! A long list of followers read into the columns of a follower table
//! (docs/scenario.md), so that it is read and built as fast as the table: followers
//! whose dynamics, disturbance and trigger are equal (Python's `==`) share a kind, and
//! their initial states and offsets become two float columns. No Python object is made
//! per follower (each follower's fields come as one tuple, its `_row`), and nothing is
//! checked here: a list that the columns cannot hold (an `x0` or `offset` that is not a
//! tuple of floats, or not of the first follower's length; a field that cannot be
//! hashed) gives `None`, and the scenario's reader then reads the list as it is and
//! names what it refuses.

use std::collections::HashMap;
use std::hash::{BuildHasher, Hasher};

use numpy::PyArray1;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyFloat, PyList, PyTuple};

use crate::parts::TableArrays;

/// The kinds, each as the `(dynamics, disturbance, trigger)` of its first follower, and
/// the columns `kind` (uint32), `x0` and `offset` (float64, N m values row-major).
type Columns<'py> = (Bound<'py, PyList>, TableArrays<'py>);

/// The follower table of N followers given by their rows, each the tuple
/// `(dynamics, disturbance, trigger, x0, offset)` of one follower, or `None` when the
/// columns cannot hold them (a field that cannot be hashed among them). Raises what
/// comparing two fields raises.
#[pyfunction]
pub fn group_followers<'py>(
    py: Python<'py>,
    rows: &Bound<'py, PyList>,
) -> PyResult<Option<Columns<'py>>> {
    let n = rows.len();
    let row = |i: usize| -> PyResult<Option<Bound<'py, PyTuple>>> {
        let r = rows.get_item(i)?;
        Ok(r.cast_exact::<PyTuple>()
            .ok()
            .filter(|t| t.len() == 5)
            .cloned())
    };
    let Some(first) = (if n == 0 { None } else { row(0)? }) else {
        return Ok(None);
    };
    let Ok(m) = first.get_borrowed_item(3)?.len() else {
        return Ok(None);
    };
    let mut kinds = Kinds::new(py);
    let mut kind = Vec::with_capacity(n);
    let mut x0_col = Vec::with_capacity(n * m);
    let mut offset_col = Vec::with_capacity(n * m);
    for i in 0..n {
        let Some(r) = row(i)? else {
            return Ok(None);
        };
        let parts = [r.get_item(0)?, r.get_item(1)?, r.get_item(2)?];
        match kinds.of(parts) {
            Ok(q) => kind.push(q),
            // A field that cannot be hashed (a trigger given as a table): the reader reads it.
            Err(e) if e.is_instance_of::<PyTypeError>(py) => return Ok(None),
            Err(e) => return Err(e),
        }
        if !floats(&*r.get_borrowed_item(3)?, m, &mut x0_col)
            || !floats(&*r.get_borrowed_item(4)?, m, &mut offset_col)
        {
            return Ok(None);
        }
    }
    Ok(Some((
        kinds.first,
        (
            PyArray1::from_vec(py, kind),
            PyArray1::from_vec(py, x0_col),
            PyArray1::from_vec(py, offset_col),
        ),
    )))
}

/// Numbers the kinds in the order they are first seen: a kind is a distinct
/// `(dynamics, disturbance, trigger)`, each field numbered by its [`Values`].
struct Kinds<'py> {
    /// The last kinds found, by the [`Identity`] of their three fields (followers of a
    /// few kinds share the same objects, or tuples of the same strings).
    recent: Recent<{ 3 * (1 + SHORT) }>,
    fields: [Values<'py>; 3],
    by_fields: HashMap<[u32; 3], u32, Addresses>,
    first: Bound<'py, PyList>,
}

impl<'py> Kinds<'py> {
    fn new(py: Python<'py>) -> Self {
        Kinds {
            recent: Recent::new(),
            fields: [Values::new(py), Values::new(py), Values::new(py)],
            by_fields: HashMap::default(),
            first: PyList::empty(py),
        }
    }

    fn of(&mut self, parts: [Bound<'py, PyAny>; 3]) -> PyResult<u32> {
        let ids = parts.each_ref().map(identity);
        let mut key = [0; 3 * (1 + SHORT)];
        for (slot, id) in key.chunks_exact_mut(1 + SHORT).zip(&ids) {
            slot.copy_from_slice(id);
        }
        if let Some(q) = self.recent.find(&key) {
            return Ok(q);
        }
        let q = self.by_fields(parts, ids)?;
        self.recent.put(key, q);
        Ok(q)
    }

    fn by_fields(&mut self, parts: [Bound<'py, PyAny>; 3], ids: [Identity; 3]) -> PyResult<u32> {
        let [d, s, t] = &mut self.fields;
        let ids = [
            d.of(&parts[0], ids[0])?,
            s.of(&parts[1], ids[1])?,
            t.of(&parts[2], ids[2])?,
        ];
        let next = self.first.len() as u32;
        let q = *self.by_fields.entry(ids).or_insert(next);
        if q == next {
            self.first.append(PyTuple::new(self.first.py(), parts)?)?;
        }
        Ok(q)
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

/// Numbers distinct values (Python's `==` and hash) in the order they are first seen.
/// A value seen before is found by its [`Identity`], without hashing it again.
struct Values<'py> {
    by_value: Bound<'py, PyDict>,
    by_identity: HashMap<Identity, u32, Addresses>,
    recent: Recent<{ 1 + SHORT }>,
}

/// What makes two values one without comparing them: the same object, or for a short
/// tuple (the m expressions of a follower's dynamics, made anew for each follower) the
/// same objects in it. Addresses stay valid while the lists keep the values alive.
type Identity = [usize; 1 + SHORT];

/// The longest tuple identified by its entries.
const SHORT: usize = 4;

fn identity(v: &Bound<'_, PyAny>) -> Identity {
    let mut key = [0; 1 + SHORT];
    match v.cast_exact::<PyTuple>() {
        Ok(t) if t.len() <= SHORT => {
            key[0] = t.len();
            for (slot, x) in key[1..].iter_mut().zip(t.iter_borrowed()) {
                *slot = x.as_ptr() as usize;
            }
        }
        _ => {
            key[0] = usize::MAX;
            key[1] = v.as_ptr() as usize;
        }
    }
    key
}

impl<'py> Values<'py> {
    fn new(py: Python<'py>) -> Self {
        Values {
            by_value: PyDict::new(py),
            by_identity: HashMap::default(),
            recent: Recent::new(),
        }
    }

    /// The number of `v`, whose [`identity`] is `key`.
    fn of(&mut self, v: &Bound<'py, PyAny>, key: Identity) -> PyResult<u32> {
        if let Some(id) = self.recent.find(&key) {
            return Ok(id);
        }
        let id = self.find(v, key)?;
        self.recent.put(key, id);
        Ok(id)
    }

    fn find(&mut self, v: &Bound<'py, PyAny>, key: Identity) -> PyResult<u32> {
        if let Some(&id) = self.by_identity.get(&key) {
            return Ok(id);
        }
        let id = match self.by_value.get_item(v)? {
            Some(id) => id.extract()?,
            None => {
                let id = self.by_value.len() as u32;
                self.by_value.set_item(v, id)?;
                id
            }
        };
        self.by_identity.insert(key, id);
        Ok(id)
    }
}

/// Appends a tuple of `m` floats; false for anything else.
fn floats(v: &Bound<'_, PyAny>, m: usize, out: &mut Vec<f64>) -> bool {
    let Ok(t) = v.cast_exact::<PyTuple>() else {
        return false;
    };
    if t.len() != m {
        return false;
    }
    for c in 0..m {
        match t
            .get_borrowed_item(c)
            .map(|x| x.cast_exact::<PyFloat>().map(|x| x.value()))
        {
            Ok(Ok(x)) => out.push(x),
            _ => return false,
        }
    }
    true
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

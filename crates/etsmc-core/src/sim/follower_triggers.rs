//! The followers' trigger parameters as a scenario keeps them: the distinct parameters
//! and, per follower, the index of its own among them (a swarm of 10^6 followers on one
//! trigger holds one set of parameters and 4 bytes per follower, not 72).

use std::vec;
use std::vec::Vec;

use crate::rule::TriggerParams;

/// The trigger parameters of N followers: follower `i`'s are `kinds()[of()[i]]`, the
/// kinds distinct and in the order their first follower comes.
#[derive(Debug, Clone, PartialEq)]
pub struct FollowerTriggers {
    kinds: Vec<TriggerParams<f64>>,
    of: Vec<u32>,
}

impl FollowerTriggers {
    /// Followers whose parameters are `table[kind[i]]` (a follower table's kinds), with
    /// equal entries of `table` merged. `None` when a `kind` is `table.len()` or above.
    pub fn by_kind(table: &[TriggerParams<f64>], kind: &[u32]) -> Option<FollowerTriggers> {
        let mut out = FollowerTriggers {
            kinds: Vec::new(),
            of: Vec::with_capacity(kind.len()),
        };
        let mut index: Vec<Option<u32>> = vec![None; table.len()];
        for &k in kind {
            let slot = index.get_mut(k as usize)?;
            let q = *slot.get_or_insert_with(|| out.kind_of(&table[k as usize]));
            out.of.push(q);
        }
        Some(out)
    }

    /// The index of `p` among the kinds, appended if it is new.
    fn kind_of(&mut self, p: &TriggerParams<f64>) -> u32 {
        let q = self.kinds.iter().position(|k| k == p).unwrap_or_else(|| {
            self.kinds.push(*p);
            self.kinds.len() - 1
        });
        u32::try_from(q).unwrap_or(u32::MAX)
    }

    /// Number of followers.
    pub fn len(&self) -> usize {
        self.of.len()
    }

    /// `true` when there is no follower.
    pub fn is_empty(&self) -> bool {
        self.of.is_empty()
    }

    /// Follower `i`'s parameters (0-based).
    pub fn get(&self, i: usize) -> &TriggerParams<f64> {
        &self.kinds[self.of[i] as usize]
    }

    /// The distinct parameters.
    pub fn kinds(&self) -> &[TriggerParams<f64>] {
        &self.kinds
    }

    /// Each follower's index into [`FollowerTriggers::kinds`].
    pub fn of(&self) -> &[u32] {
        &self.of
    }

    /// Each follower's parameters, in order.
    pub fn iter(&self) -> impl Iterator<Item = &TriggerParams<f64>> + '_ {
        self.of.iter().map(|&q| &self.kinds[q as usize])
    }
}

/// One entry per follower. Runs of equal parameters and the last few distinct ones are
/// merged (a list of followers has a few kinds); anything else is kept as a new entry,
/// so the cost stays O(N).
impl From<Vec<TriggerParams<f64>>> for FollowerTriggers {
    fn from(triggers: Vec<TriggerParams<f64>>) -> FollowerTriggers {
        const RECENT: usize = 16;
        let mut kinds: Vec<TriggerParams<f64>> = Vec::new();
        let of = triggers
            .iter()
            .map(|p| {
                let from = kinds.len().saturating_sub(RECENT);
                let found = kinds[from..].iter().rposition(|k| k == p).map(|q| q + from);
                found.unwrap_or_else(|| {
                    kinds.push(*p);
                    kinds.len() - 1
                }) as u32
            })
            .collect();
        FollowerTriggers { kinds, of }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn periodic(h: f64) -> TriggerParams<f64> {
        TriggerParams::periodic(h).unwrap()
    }

    #[test]
    fn by_kind_merges_equal_kinds_in_order_of_first_follower() {
        let (a, b) = (periodic(0.1), periodic(0.2));
        let t = FollowerTriggers::by_kind(&[a, b, a], &[1, 2, 0, 1, 2]).unwrap();
        assert_eq!(t.kinds(), &[b, a]);
        assert_eq!(t.of(), &[0, 1, 1, 0, 1]);
        assert_eq!(t.iter().copied().collect::<Vec<_>>(), vec![b, a, a, b, a]);
        assert_eq!(t, FollowerTriggers::from(vec![b, a, a, b, a]));
    }

    #[test]
    fn by_kind_refuses_a_kind_out_of_range() {
        assert!(FollowerTriggers::by_kind(&[periodic(0.1)], &[0, 1]).is_none());
    }

    #[test]
    fn a_list_keeps_one_entry_per_follower() {
        let ps: Vec<_> = (1..40).map(|k| periodic(k as f64 * 0.01)).collect();
        let t = FollowerTriggers::from(ps.clone());
        assert_eq!(t.len(), ps.len());
        assert!(t.iter().eq(ps.iter()));
        assert_eq!(t.get(7), &ps[7]);
    }
}

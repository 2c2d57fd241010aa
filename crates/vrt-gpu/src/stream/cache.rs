//! The residency bookkeeping of streamed bricks, without the GPU: which brick holds which slot of
//! a fixed-size pool ([`SlotCache`], least recently used out), and decoded bricks kept on the
//! host within a byte budget ([`HostCache`]). Pure Rust, unit-tested.

use std::collections::HashMap;
use std::sync::Arc;

/// A brick of a level: `index` in that level's brick order (x fastest).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BrickKey {
    pub level: u32,
    pub index: u32,
}

#[derive(Clone, Copy, Debug)]
struct SlotEntry {
    slot: u32,
    last_used: u64,
    pinned: bool,
}

/// Pool slots `0..capacity` for bricks: a brick is put in a free slot, or in the one of the
/// least recently used brick that was not used in the current frame and is not pinned.
#[derive(Clone, Debug)]
pub struct SlotCache {
    capacity: u32,
    entries: HashMap<BrickKey, SlotEntry>,
    free: Vec<u32>,
}

impl SlotCache {
    pub fn new(capacity: u32) -> Self {
        Self { capacity, entries: HashMap::new(), free: (0..capacity).rev().collect() }
    }
    pub fn capacity(&self) -> u32 {
        self.capacity
    }
    pub fn len(&self) -> usize {
        self.entries.len()
    }
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
    pub fn pinned(&self) -> usize {
        self.entries.values().filter(|e| e.pinned).count()
    }
    /// The slot of `key` if resident.
    pub fn slot(&self, key: BrickKey) -> Option<u32> {
        self.entries.get(&key).map(|e| e.slot)
    }
    /// Marks `key` used in `frame`; false when it is not resident.
    pub fn touch(&mut self, key: BrickKey, frame: u64) -> bool {
        match self.entries.get_mut(&key) {
            Some(e) => {
                e.last_used = e.last_used.max(frame);
                true
            }
            None => false,
        }
    }
    /// Gives `key` a slot, used in `frame`: a free one, else the least recently used brick's
    /// (not used in `frame`, not pinned; ties by key, so the choice is deterministic). Returns
    /// the slot and the brick it replaced; `None` when every slot is pinned or used in `frame`.
    pub fn insert(&mut self, key: BrickKey, frame: u64, pinned: bool) -> Option<(u32, Option<BrickKey>)> {
        if let Some(e) = self.entries.get_mut(&key) {
            e.last_used = e.last_used.max(frame);
            e.pinned |= pinned;
            return Some((e.slot, None));
        }
        let (slot, evicted) = match self.free.pop() {
            Some(s) => (s, None),
            None => {
                let (&victim, e) = self.entries.iter().filter(|(_, e)| !e.pinned && e.last_used < frame).min_by_key(|(k, e)| (e.last_used, **k))?;
                let s = e.slot;
                self.entries.remove(&victim);
                (s, Some(victim))
            }
        };
        self.entries.insert(key, SlotEntry { slot, last_used: frame, pinned });
        Some((slot, evicted))
    }
    /// Every resident brick and its slot.
    pub fn resident(&self) -> impl Iterator<Item = (BrickKey, u32)> + '_ {
        self.entries.iter().map(|(k, e)| (*k, e.slot))
    }
}

/// Decoded bricks on the host, at most `budget` bytes, least recently used out. A brick larger
/// than the whole budget is not kept.
#[derive(Clone, Debug, Default)]
pub struct HostCache {
    budget: u64,
    bytes: u64,
    clock: u64,
    entries: HashMap<BrickKey, (Arc<Vec<u8>>, u64)>,
}

impl HostCache {
    pub fn new(budget: u64) -> Self {
        Self { budget, ..Default::default() }
    }
    /// Bytes held now (never above the budget).
    pub fn bytes(&self) -> u64 {
        self.bytes
    }
    pub fn budget(&self) -> u64 {
        self.budget
    }
    pub fn len(&self) -> usize {
        self.entries.len()
    }
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
    pub fn get(&mut self, key: BrickKey) -> Option<Arc<Vec<u8>>> {
        self.clock += 1;
        let c = self.clock;
        self.entries.get_mut(&key).map(|(d, t)| {
            *t = c;
            d.clone()
        })
    }
    /// Keeps `data` for `key`, dropping least recently used bricks until it fits.
    pub fn insert(&mut self, key: BrickKey, data: Arc<Vec<u8>>) {
        let n = data.len() as u64;
        if n > self.budget {
            return;
        }
        if let Some((old, _)) = self.entries.remove(&key) {
            self.bytes -= old.len() as u64;
        }
        while self.bytes + n > self.budget {
            let Some((&victim, _)) = self.entries.iter().min_by_key(|(k, (_, t))| (*t, **k)) else { break };
            let (d, _) = self.entries.remove(&victim).unwrap();
            self.bytes -= d.len() as u64;
        }
        self.clock += 1;
        self.bytes += n;
        self.entries.insert(key, (data, self.clock));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn k(i: u32) -> BrickKey {
        BrickKey { level: 0, index: i }
    }

    /// Free slots first; then the least recently used brick leaves, never one used this frame
    /// or pinned; a full cache of this frame's bricks refuses.
    #[test]
    fn lru_eviction() {
        let mut c = SlotCache::new(3);
        assert_eq!(c.insert(BrickKey { level: 2, index: 0 }, 0, true), Some((0, None)));
        assert_eq!(c.insert(k(1), 1, false), Some((1, None)));
        assert_eq!(c.insert(k(2), 2, false), Some((2, None)));
        // Frame 3: k(3) takes the slot of k(1) (last used 1), not of the pinned coarse brick.
        assert_eq!(c.insert(k(3), 3, false), Some((1, Some(k(1)))));
        assert_eq!(c.slot(k(1)), None);
        // k(2) is used in frame 4, so k(4) takes k(3)'s slot (used in 3), and k(5) finds none.
        assert!(c.touch(k(2), 4));
        assert_eq!(c.insert(k(4), 4, false), Some((1, Some(k(3)))));
        assert_eq!(c.insert(k(5), 4, false), None, "every unpinned brick is in use this frame");
        assert_eq!(c.len(), 3);
        assert_eq!(c.pinned(), 1);
        // Inserting a resident brick only touches it.
        assert_eq!(c.insert(k(4), 5, false), Some((1, None)));
        let mut slots: Vec<u32> = c.resident().map(|(_, s)| s).collect();
        slots.sort();
        assert_eq!(slots, vec![0, 1, 2], "no slot given twice");
    }

    /// A cache of n slots under a cyclic access pattern of n + 1 bricks misses every time (LRU's
    /// known worst case), while a pattern within n hits after the first round.
    #[test]
    fn lru_hits_and_misses() {
        for (bricks, want_misses) in [(4u32, 4 * 5), (3, 3)] {
            let mut c = SlotCache::new(3);
            let mut misses = 0;
            for frame in 0..(5 * bricks as u64) {
                let key = k((frame % bricks as u64) as u32);
                if !c.touch(key, frame) {
                    misses += 1;
                    c.insert(key, frame, false).expect("a slot");
                }
            }
            assert_eq!(misses, want_misses, "{bricks} bricks cycling through 3 slots");
        }
    }

    /// The host cache never holds more than its budget and drops the least recently read.
    #[test]
    fn host_cache_budget() {
        let mut h = HostCache::new(100);
        h.insert(k(0), Arc::new(vec![0; 40]));
        h.insert(k(1), Arc::new(vec![1; 40]));
        assert!(h.get(k(0)).is_some());
        h.insert(k(2), Arc::new(vec![2; 40]));
        assert!(h.bytes() <= 100);
        assert!(h.get(k(1)).is_none(), "k(1) was least recently used");
        assert!(h.get(k(0)).is_some() && h.get(k(2)).is_some());
        h.insert(k(3), Arc::new(vec![3; 101]));
        assert!(h.get(k(3)).is_none(), "larger than the budget: not kept");
        h.insert(k(0), Arc::new(vec![9; 10]));
        assert_eq!(h.bytes(), 50);
    }
}

//! The multi-threaded step: a team of workers that lives for a whole batch of steps. Each
//! step has two phases — build h (items: row bands of h), then advance the droplets (items:
//! boxes) — and on check steps a serial part (health checks, recentring). Every item has a
//! preferred worker: the row slab of the channel it lies in, so that a box's arrays and the h
//! rows it reads stay in one core's cache from step to step. A worker takes its own items
//! first, then any left in the other workers' queues, so a worker that the OS has preempted
//! (another process on its core) delays the others only by the one item it may hold: they
//! finish the rest of the phase without it. The
//! worker that completes a phase's last item runs the serial part and opens the next phase.
//!
//! Why not one rayon parallel loop per phase: on this project's 2-core machine each fork-join
//! cost 15–20 us against a 60–70 us half-step at L = 128, and work stealing moved boxes between
//! cores from one step to the next (measured in docs/performance.md). Who computes an item
//! never changes a result: every h sum runs over the boxes in index order, each box is advanced
//! from the same inputs, so the bytes are the same on any number of threads.

use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, Ordering};

use crate::subdomain::Geom;

/// A queue of `len` items for one phase, tagged with the phase's epoch: a claim succeeds only
/// while the queue belongs to the claimer's phase, so a worker that slept through a phase can
/// never take an item of a later one.
pub(crate) struct Queue(AtomicU64);

impl Queue {
    pub(crate) fn new() -> Self {
        Queue(AtomicU64::new(0))
    }

    /// Open the queue for phase `epoch` (item 0 next).
    pub(crate) fn open(&self, epoch: u32) {
        self.0.store(u64::from(epoch) << 32, Ordering::Release);
    }

    /// Take the next item of phase `epoch`, if any is left.
    pub(crate) fn claim(&self, epoch: u32, len: usize) -> Option<usize> {
        let mut cur = self.0.load(Ordering::Acquire);
        loop {
            let (e, k) = ((cur >> 32) as u32, (cur & 0xffff_ffff) as usize);
            if e != epoch || k >= len {
                return None;
            }
            match self
                .0
                .compare_exchange_weak(cur, cur + 1, Ordering::AcqRel, Ordering::Acquire)
            {
                Ok(_) => return Some(k),
                Err(x) => cur = x,
            }
        }
    }
}

/// Wait until `epoch` reaches `target`: spin briefly (a phase lasts tens of microseconds, less
/// than a futex wake-up), then yield the core (it may be needed by the worker we wait for, or
/// by someone else's process).
/// Returns false (at once) if `abort` is set: a worker panicked and will never open a phase.
pub(crate) fn wait_for(epoch: &AtomicU32, target: u32, abort: &AtomicBool) -> bool {
    let mut spins = 0u32;
    while epoch.load(Ordering::Acquire) < target {
        if abort.load(Ordering::Acquire) {
            return false;
        }
        if spins < 200 {
            std::hint::spin_loop();
            spins += 1;
        } else {
            std::thread::yield_now();
        }
    }
    true
}

/// Who prefers what in a multi-threaded step.
#[derive(Debug, Clone, Default)]
pub(crate) struct Layout {
    /// boxes worker t takes first (increasing index)
    pub owned: Vec<Vec<usize>>,
    /// bands of h worker t takes first
    pub bands: Vec<Vec<usize>>,
    /// per band: the boxes whose rows meet it (increasing index: the order of every h sum)
    pub touching: Vec<Vec<usize>>,
}

impl Layout {
    /// Split the channel into `t` row slabs with about N / t box centres each (cut on band
    /// boundaries); worker t prefers the boxes centred in slab t and the bands in it. `oy` are
    /// the boxes' row offsets, h is stored in bands of `band_rows` rows.
    pub(crate) fn new(oy: &[i64], t: usize, g: &Geom, band_rows: usize) -> Self {
        let n = oy.len();
        let t = t.clamp(1, n.max(1));
        let hh = g.h as i64;
        let nbands = g.l.div_ceil(band_rows);
        // centre rows, doubled to stay integral
        let mut order: Vec<(i64, usize)> = oy.iter().map(|&y| 2 * y + hh).zip(0..).collect();
        order.sort_unstable();
        let mut owned = vec![Vec::new(); t];
        for (rank, &(_, i)) in order.iter().enumerate() {
            owned[rank * t / n].push(i);
        }
        for o in &mut owned {
            o.sort_unstable();
        }
        // band cuts half-way between the last centre of one slab and the first of the next
        let mut cut_band = vec![0usize];
        for k in 1..t {
            let (a, b) = (order[k * n / t - 1].0, order[k * n / t].0);
            let row = ((a + b) / 4).max(0) as usize;
            let c = ((row + band_rows / 2) / band_rows).clamp(*cut_band.last().unwrap(), nbands);
            cut_band.push(c);
        }
        cut_band.push(nbands);
        let bands = (0..t)
            .map(|s| (cut_band[s]..cut_band[s + 1]).collect())
            .collect();
        let touching = (0..nbands)
            .map(|b| {
                let (r0, r1) = (b * band_rows, ((b + 1) * band_rows).min(g.l));
                (0..n)
                    .filter(|&i| {
                        let y0 = oy[i] as usize;
                        y0 < r1 && y0 + g.h > r0
                    })
                    .collect()
            })
            .collect();
        Layout {
            owned,
            bands,
            touching,
        }
    }

    pub(crate) fn workers(&self) -> usize {
        self.owned.len()
    }
}

/// Pad to two cache lines so that locks and box headers owned by different workers never share
/// a line (SPR adjacent-line prefetch pairs lines).
#[repr(align(128))]
pub(crate) struct Slot<T>(pub T);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::SubdomainBc;

    fn geom(l: usize) -> Geom {
        Geom {
            l,
            lx: l,
            w: 32,
            h: 32,
            bc: SubdomainBc::Periodic,
        }
    }

    #[test]
    fn layout_balances_and_covers() {
        let g = geom(128);
        let oy: Vec<i64> = (0..55).map(|i| (i * 37 % 97) as i64).collect();
        for t in 1..=4 {
            let lay = Layout::new(&oy, t, &g, 16);
            assert_eq!(lay.workers(), t);
            let mut all: Vec<usize> = lay.owned.iter().flatten().copied().collect();
            all.sort_unstable();
            assert_eq!(all, (0..55).collect::<Vec<_>>());
            let sizes: Vec<usize> = lay.owned.iter().map(|o| o.len()).collect();
            assert!(
                sizes.iter().max().unwrap() - sizes.iter().min().unwrap() <= 1,
                "{sizes:?}"
            );
            let bands: Vec<usize> = lay.bands.iter().flatten().copied().collect();
            assert_eq!(bands, (0..8).collect::<Vec<_>>());
            // every box is in the list of every band its rows meet, and only there
            for (b, list) in lay.touching.iter().enumerate() {
                for (i, &y) in oy.iter().enumerate() {
                    let meets = (y as usize) < 16 * (b + 1) && y as usize + 32 > 16 * b;
                    assert_eq!(list.contains(&i), meets);
                }
            }
        }
    }

    #[test]
    fn wait_returns_on_the_epoch_or_on_abort() {
        let (e, abort) = (AtomicU32::new(3), AtomicBool::new(false));
        assert!(wait_for(&e, 3, &abort));
        abort.store(true, Ordering::Release);
        // epoch 4 never comes: the abort flag ends the wait
        assert!(!wait_for(&e, 4, &abort));
    }

    #[test]
    fn queue_claims_each_item_once_and_only_in_its_epoch() {
        let q = Queue::new();
        q.open(3);
        assert_eq!(q.claim(2, 5), None);
        let got = std::sync::Mutex::new(Vec::new());
        std::thread::scope(|s| {
            for _ in 0..2 {
                s.spawn(|| {
                    while let Some(k) = q.claim(3, 1000) {
                        got.lock().unwrap().push(k);
                    }
                });
            }
        });
        let mut v = got.into_inner().unwrap();
        v.sort_unstable();
        assert_eq!(v, (0..1000).collect::<Vec<_>>());
        q.open(4);
        assert_eq!(q.claim(3, 1000), None);
        assert_eq!(q.claim(4, 1000), Some(0));
    }
}

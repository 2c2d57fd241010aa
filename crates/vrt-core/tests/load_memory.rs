//! Peak host memory of loading a map: an f32 MRC of 256³ (64 MiB of voxels) loads with at most
//! 1.25x its voxel bytes allocated at any time (measured by a counting global allocator), in the
//! file's own axis order and in a permuted one (MAPC/MAPR/MAPS = 3,1,2: read straight into the
//! grid order, no second copy), and the progress callback hears of the whole data.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

struct Counting;

static NOW: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(l) };
        if !p.is_null() {
            let now = NOW.fetch_add(l.size(), Ordering::SeqCst) + l.size();
            PEAK.fetch_max(now, Ordering::SeqCst);
        }
        p
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        let p = unsafe { System.alloc_zeroed(l) };
        if !p.is_null() {
            let now = NOW.fetch_add(l.size(), Ordering::SeqCst) + l.size();
            PEAK.fetch_max(now, Ordering::SeqCst);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) };
        NOW.fetch_sub(l.size(), Ordering::SeqCst);
    }
}

#[global_allocator]
static A: Counting = Counting;

const N: usize = 256;

/// A 1024-byte MRC header (mode 2, f32) for an N³ grid with the given axis order.
fn mrc(order: [i32; 3]) -> Vec<u8> {
    let mut h = vec![0u8; 1024];
    let mut set = |word: usize, b: [u8; 4]| h[4 * (word - 1)..4 * word].copy_from_slice(&b);
    for w in 1..=3 {
        set(w, (N as i32).to_le_bytes());
    }
    set(4, 2i32.to_le_bytes());
    for w in 8..=10 {
        set(w, (N as i32).to_le_bytes());
    }
    for w in 11..=13 {
        set(w, (N as f32).to_le_bytes());
    }
    for w in 14..=16 {
        set(w, 90f32.to_le_bytes());
    }
    for (k, w) in (17..=19).enumerate() {
        set(w, order[k].to_le_bytes());
    }
    set(20, 0f32.to_le_bytes());
    set(21, 1f32.to_le_bytes());
    set(53, *b"MAP ");
    set(54, [0x44, 0x44, 0, 0]);
    let mut out = h;
    out.reserve(N * N * N * 4);
    for i in 0..N * N * N {
        out.extend_from_slice(&((i % 977) as f32 / 977.0).to_le_bytes());
    }
    out
}

#[test]
fn an_f32_map_loads_within_a_quarter_more_than_its_voxels() {
    let dir = std::env::temp_dir().join(format!("vrt-load-memory-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let voxel_bytes = (N * N * N * 4) as f64;
    for (name, order) in [("xyz.mrc", [1, 2, 3]), ("zxy.mrc", [3, 1, 2])] {
        let path = dir.join(name);
        std::fs::write(&path, mrc(order)).unwrap();
        let seen = Arc::new(Mutex::new((0u64, 0u64, 0usize)));
        let s2 = seen.clone();
        let calls = Arc::new(AtomicU64::new(0));
        let c2 = calls.clone();
        let opts = vrt_core::io::LoadOptions {
            progress: vrt_core::io::Progress::new(move |done, total| {
                let mut g = s2.lock().unwrap();
                assert!(done >= g.0 && done <= total, "progress goes forward: {done} of {total}");
                *g = (done, total, g.2 + 1);
                c2.fetch_add(1, Ordering::Relaxed);
            }),
            ..Default::default()
        };
        let base = NOW.load(Ordering::SeqCst);
        PEAK.store(base, Ordering::SeqCst);
        let v = vrt_core::io::load_volume_with(&path, &opts).unwrap_or_else(|e| panic!("{name}: {e}"));
        let peak = (PEAK.load(Ordering::SeqCst) - base) as f64;
        eprintln!("{name}: peak {:.1} MiB while loading {:.1} MiB of voxels ({:.3}x)", peak / 1048576.0, voxel_bytes / 1048576.0, peak / voxel_bytes);
        assert!(peak <= 1.25 * voxel_bytes, "{name}: peak {peak} bytes for {voxel_bytes} bytes of voxels");
        let (done, total, _) = *seen.lock().unwrap();
        assert_eq!((done, total), (voxel_bytes as u64, voxel_bytes as u64), "{name}: progress reaches the whole data");
        assert!(calls.load(Ordering::Relaxed) >= 8, "{name}: progress in steps");
        assert_eq!(v.dims, [N as u32; 3]);
        // The permuted map holds the same values at the permuted positions.
        let file_index = |a: usize, b: usize, c: usize| a + N * (b + N * c);
        let expect = |i: usize| (i % 977) as f32 / 977.0;
        for &(a, b, c) in &[(1usize, 2usize, 3usize), (200, 17, 99), (255, 0, 128)] {
            // File axis k is grid axis order[k] - 1.
            let mut g = [0usize; 3];
            g[order[0] as usize - 1] = a;
            g[order[1] as usize - 1] = b;
            g[order[2] as usize - 1] = c;
            assert_eq!(v.value(g[0] as u32, g[1] as u32, g[2] as u32), expect(file_index(a, b, c)), "{name} at file ({a},{b},{c})");
        }
        drop(v);
        std::fs::remove_file(&path).ok();
    }
    std::fs::remove_dir_all(&dir).ok();
}

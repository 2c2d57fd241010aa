//! Bad trajectory input (issue 26): corrupt, cut and garbage XTC, DCD and GRO files give an
//! error naming the file (or load), never a panic and never a huge allocation. Files are
//! written here from a valid trajectory and then damaged byte by byte.

use std::path::{Path, PathBuf};

use glam::Vec3;
use vrt_core::molecule::trajectory::{dcd, xtc, Frame, Trajectory};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vrt-robust-traj-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn frames(atoms: usize, count: usize) -> Vec<Frame> {
    (0..count).map(|f| Frame { positions: (0..atoms).map(|i| Vec3::new(i as f32 * 0.3, (i % 7) as f32, f as f32)).collect(), ..Default::default() }).collect()
}

/// Opens `bytes` as a trajectory of `atoms` atoms and reads every frame; returns the first
/// error's message (or None). Panics fail the test (no catch here).
fn read_all(path: &Path, bytes: &[u8], atoms: usize) -> Option<String> {
    std::fs::write(path, bytes).unwrap();
    let t = match Trajectory::open(path, Path::new("top.pdb"), atoms) {
        Ok(t) => t,
        Err(e) => return Some(e.to_string()),
    };
    for f in 0..t.frame_count() {
        if let Err(e) = t.frame(f) {
            return Some(e.to_string());
        }
    }
    None
}

/// A small deterministic generator of damage positions and values.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        self.0 >> 33
    }
}

#[test]
fn damaged_xtc_and_dcd_files_give_errors_naming_the_file_never_panics() {
    let mut rng = Lcg(26);
    for ext in ["xtc", "dcd"] {
        let path = tmp(&format!("damaged.{ext}"));
        let good = tmp(&format!("good.{ext}"));
        if ext == "xtc" {
            xtc::write_xtc(&good, &frames(50, 3), 1000.0).unwrap();
        } else {
            dcd::write_dcd(&good, &frames(50, 3), ext.len() % 2 == 0, true).unwrap();
        }
        let bytes = std::fs::read(&good).unwrap();
        let mut errors = 0;
        for k in 0..300 {
            let mut b = bytes.clone();
            match k % 3 {
                0 => {
                    // Random bytes overwritten.
                    for _ in 0..1 + rng.next() % 4 {
                        let at = (rng.next() as usize) % b.len();
                        b[at] = rng.next() as u8;
                    }
                }
                1 => b.truncate((rng.next() as usize) % b.len()),
                _ => {
                    // A header word set to an extreme value.
                    let at = ((rng.next() as usize) % (b.len().min(120) / 4)) * 4;
                    b[at..at + 4].copy_from_slice(&[0x7f, 0xff, 0xff, 0xff]);
                }
            }
            if let Some(msg) = read_all(&path, &b, 50) {
                errors += 1;
                assert!(msg.contains(&format!("damaged.{ext}")), "{ext} variant {k}: the message names the file: {msg}");
                assert!(msg.len() < 400, "{ext} variant {k}: one short message: {msg}");
            }
        }
        assert!(errors > 100, "{ext}: most damaged files are refused ({errors} of 300)");
    }
}

#[test]
fn garbage_and_empty_trajectories_are_refused() {
    for (name, bytes) in
        [("empty.xtc", &b""[..]), ("empty.dcd", &b""[..]), ("text.xtc", &b"not a trajectory at all, just text\n"[..]), ("text.dcd", &[0u8; 200][..])]
    {
        let p = tmp(name);
        let msg = read_all(&p, bytes, 10).expect("refused");
        assert!(msg.contains(name), "{msg}");
    }
    let e = Trajectory::open(Path::new("/nonexistent/traj.xtc"), Path::new("top.pdb"), 1).unwrap_err().to_string();
    assert!(e.contains("/nonexistent/traj.xtc"), "{e}");
    let e = Trajectory::open(Path::new("traj.trr"), Path::new("top.pdb"), 1).unwrap_err().to_string();
    assert!(e.contains("traj.trr") && e.contains(".xtc"), "{e}");
}

#[test]
fn damaged_multi_model_and_gro_files_load_or_refuse_naming_the_file() {
    let mut pdb = String::new();
    for m in 1..=3 {
        pdb += &format!("MODEL     {m:4}\n");
        for i in 0..6 {
            pdb += &format!("ATOM  {:5}  CA  ALA A{:4}    {:8.3}{:8.3}{:8.3}  1.00  0.00           C\n", i + 1, i + 1, i as f32, m as f32, 0.5);
        }
        pdb += "ENDMDL\n";
    }
    let mut gro = String::from("t\n    4\n");
    for i in 0..4 {
        gro += &format!("{:5}{:<5}{:>5}{:5}{:8.3}{:8.3}{:8.3}\n", 1, "SOL", "OW", i + 1, i as f32 * 0.1, 0.2, 0.3);
    }
    gro += "   1.0 1.0 1.0\n";
    let gro2 = gro.clone() + &gro;
    let mut rng = Lcg(7);
    for (name, text) in [("damaged.pdb", pdb), ("damaged.gro", gro2)] {
        let p = tmp(name);
        let bytes = text.into_bytes();
        for k in 0..200 {
            let mut b = bytes.clone();
            if k % 2 == 0 {
                let at = (rng.next() as usize) % b.len();
                b[at] = b"0123456789.- \nXA"[(rng.next() % 16) as usize];
            } else {
                b.truncate((rng.next() as usize) % b.len());
            }
            std::fs::write(&p, &b).unwrap();
            match vrt_core::molecule::load_molecule(&p) {
                Ok(mut m) => {
                    for f in 0..m.frame_count() {
                        m.set_frame(f).unwrap();
                    }
                    assert!(m.set_frame(m.frame_count()).is_err());
                }
                Err(e) => assert!(e.to_string().contains(name), "{name} variant {k}: {e}"),
            }
        }
    }
}

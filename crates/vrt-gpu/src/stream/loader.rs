//! The loader pool: worker threads that cut (later: fetch and decode) bricks off the render
//! thread. Requests go in by [`Loader::request`]; finished bricks come back by
//! [`Loader::receive`]. A brick is asked for once while in flight.

use std::collections::HashSet;
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use vrt_core::pyramid::TexelPyramid;

use super::cache::BrickKey;

pub struct Loader {
    tx: Option<Sender<BrickKey>>,
    rx: Receiver<(BrickKey, Vec<u8>)>,
    in_flight: HashSet<BrickKey>,
    workers: Vec<JoinHandle<()>>,
}

impl Loader {
    /// `threads` workers cutting bricks of `brick` voxels out of `pyramid`.
    pub fn new(pyramid: Arc<TexelPyramid>, brick: u32, threads: usize) -> Self {
        let (tx, jobs) = channel::<BrickKey>();
        let (done, rx) = channel();
        let jobs = Arc::new(Mutex::new(jobs));
        let workers = (0..threads.max(1))
            .map(|_| {
                let (jobs, done, pyramid) = (jobs.clone(), done.clone(), pyramid.clone());
                std::thread::spawn(move || loop {
                    let job = jobs.lock().map(|j| j.recv());
                    let Ok(Ok(key)) = job else { break };
                    let bd = pyramid.brick_dims(key.level as usize, brick);
                    let i = key.index;
                    let b = [i % bd[0], (i / bd[0]) % bd[1], i / (bd[0] * bd[1])];
                    if done.send((key, pyramid.brick_texels(key.level as usize, b, brick))).is_err() {
                        break;
                    }
                })
            })
            .collect();
        Self { tx: Some(tx), rx, in_flight: HashSet::new(), workers }
    }

    /// Asks for `key` unless it is already on its way; true when asked now.
    pub fn request(&mut self, key: BrickKey) -> bool {
        if self.in_flight.contains(&key) {
            return false;
        }
        if self.tx.as_ref().is_some_and(|t| t.send(key).is_ok()) {
            self.in_flight.insert(key);
            return true;
        }
        false
    }

    pub fn in_flight(&self) -> usize {
        self.in_flight.len()
    }

    pub fn is_in_flight(&self, key: BrickKey) -> bool {
        self.in_flight.contains(&key)
    }

    /// Bricks finished so far; with `wait`, first waits (up to `timeout`) for one when none is
    /// ready and some are in flight.
    pub fn receive(&mut self, wait: bool, timeout: Duration) -> Vec<(BrickKey, Vec<u8>)> {
        let mut out: Vec<(BrickKey, Vec<u8>)> = self.rx.try_iter().collect();
        if out.is_empty() && wait && !self.in_flight.is_empty() {
            match self.rx.recv_timeout(timeout) {
                Ok(r) => {
                    out.push(r);
                    out.extend(self.rx.try_iter());
                }
                Err(RecvTimeoutError::Timeout | RecvTimeoutError::Disconnected) => {}
            }
        }
        for (k, _) in &out {
            self.in_flight.remove(k);
        }
        out
    }
}

impl Drop for Loader {
    fn drop(&mut self) {
        self.tx = None;
        for w in self.workers.drain(..) {
            let _ = w.join();
        }
    }
}

//! The loader pool: worker threads that cut bricks out of a pyramid built on load, or read and
//! decode them from a file's own levels, off the render thread. Requests go in by
//! [`Loader::request`]; finished bricks (or the error of one that failed) come back by
//! [`Loader::receive`]. A brick is asked for once while in flight.

use std::collections::HashSet;
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use super::cache::BrickKey;

/// What a loader thread does with a request: the brick's texels, or why it failed.
pub type BrickFn = Arc<dyn Fn(BrickKey) -> Result<Vec<u8>, String> + Send + Sync>;

/// A finished request.
pub type Loaded = (BrickKey, Result<Vec<u8>, String>);

pub struct Loader {
    tx: Option<Sender<BrickKey>>,
    rx: Receiver<Loaded>,
    in_flight: HashSet<BrickKey>,
    workers: Vec<JoinHandle<()>>,
}

impl Loader {
    /// `threads` workers making bricks with `make`.
    pub fn new(make: BrickFn, threads: usize) -> Self {
        let (tx, jobs) = channel::<BrickKey>();
        let (done, rx) = channel();
        let jobs = Arc::new(Mutex::new(jobs));
        let workers = (0..threads.max(1))
            .map(|_| {
                let (jobs, done, make) = (jobs.clone(), done.clone(), make.clone());
                std::thread::spawn(move || loop {
                    let job = jobs.lock().map(|j| j.recv());
                    let Ok(Ok(key)) = job else { break };
                    if done.send((key, make(key))).is_err() {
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
    pub fn receive(&mut self, wait: bool, timeout: Duration) -> Vec<Loaded> {
        let mut out: Vec<Loaded> = self.rx.try_iter().collect();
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

//! A tiny HTTP/1.1 file server for tests (std only): serves a directory on 127.0.0.1 at a
//! free port, one thread per connection, `Connection: close`, `Range: bytes=` answered with
//! 206; chosen paths answer 404 or stall (send nothing) for a while, to test a client's
//! error handling and timeouts. Every request path is logged.

#![allow(dead_code)]

use std::io::{BufRead, BufReader, Write};
use std::net::{TcpListener, TcpStream};
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// How a path is answered.
#[derive(Clone, Debug)]
pub enum Rule {
    NotFound,
    /// Accept the request, then send nothing for this long (and close).
    Stall(Duration),
}

pub struct Server {
    /// `http://127.0.0.1:PORT`
    pub base: String,
    /// Request paths (with any `Range` value after a space), in arrival order.
    pub log: Arc<Mutex<Vec<String>>>,
}

/// Serves `root`; a request path equal to a rule's path gets the rule's answer.
pub fn serve(root: &Path, rules: Vec<(String, Rule)>) -> Server {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let base = format!("http://{}", listener.local_addr().unwrap());
    let log = Arc::new(Mutex::new(Vec::new()));
    let (root, rules, log2) = (root.to_path_buf(), Arc::new(rules), log.clone());
    std::thread::spawn(move || {
        for s in listener.incoming().flatten() {
            let (root, rules, log) = (root.clone(), rules.clone(), log2.clone());
            std::thread::spawn(move || {
                let _ = answer(s, &root, &rules, &log);
            });
        }
    });
    Server { base, log }
}

fn answer(mut s: TcpStream, root: &Path, rules: &[(String, Rule)], log: &Mutex<Vec<String>>) -> std::io::Result<()> {
    let mut r = BufReader::new(s.try_clone()?);
    let mut line = String::new();
    r.read_line(&mut line)?;
    let path = line.split_whitespace().nth(1).unwrap_or("/").to_string();
    let mut range: Option<String> = None;
    loop {
        let mut h = String::new();
        if r.read_line(&mut h)? == 0 || h.trim().is_empty() {
            break;
        }
        if let Some((k, v)) = h.split_once(':') {
            if k.trim().eq_ignore_ascii_case("range") {
                range = Some(v.trim().to_string());
            }
        }
    }
    log.lock().unwrap().push(match &range {
        Some(r) => format!("{path} {r}"),
        None => path.clone(),
    });
    let status = |s: &mut TcpStream, code: &str, body: &[u8], extra: &str| -> std::io::Result<()> {
        write!(s, "HTTP/1.1 {code}\r\nContent-Length: {}\r\nConnection: close\r\n{extra}\r\n", body.len())?;
        s.write_all(body)
    };
    match rules.iter().find(|(p, _)| *p == path).map(|(_, r)| r) {
        Some(Rule::NotFound) => return status(&mut s, "404 Not Found", b"not here", ""),
        Some(Rule::Stall(d)) => {
            std::thread::sleep(*d);
            return Ok(());
        }
        None => {}
    }
    let file = root.join(path.trim_start_matches('/'));
    let Ok(bytes) = std::fs::read(&file) else { return status(&mut s, "404 Not Found", b"no such file", "") };
    let n = bytes.len() as u64;
    let Some(spec) = range.as_deref().and_then(|r| r.strip_prefix("bytes=")) else { return status(&mut s, "200 OK", &bytes, "") };
    let (a, b) = spec.split_once('-').unwrap_or((spec, ""));
    let (start, end) = match (a.parse::<u64>().ok(), b.parse::<u64>().ok()) {
        (Some(a), Some(b)) => (a, (b + 1).min(n)),
        (Some(a), None) => (a, n),
        (None, Some(k)) => (n.saturating_sub(k), n),
        (None, None) => (0, n),
    };
    if start >= end {
        return status(&mut s, "416 Range Not Satisfiable", b"", &format!("Content-Range: bytes */{n}\r\n"));
    }
    status(&mut s, "206 Partial Content", &bytes[start as usize..end as usize], &format!("Content-Range: bytes {start}-{}/{n}\r\n", end - 1))
}

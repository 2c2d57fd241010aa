//! A static file server on 127.0.0.1 for the page (`cargo xtask serve`): GET of files under
//! `web/` (and `--data DIR` under `/data/`), the right types for `.wasm` (streaming
//! compilation needs `application/wasm`) and `.js` modules; one connection at a time.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Component, Path, PathBuf};

struct Options {
    port: u16,
    data: Option<PathBuf>,
    result: Option<PathBuf>,
}

fn parse(args: &[String]) -> Result<Options, String> {
    let mut o = Options { port: 8000, data: None, result: None };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut val = || it.next().cloned().ok_or_else(|| format!("{a} needs a value"));
        match a.as_str() {
            "--port" => o.port = val()?.parse().map_err(|e| format!("--port: {e}"))?,
            "--data" => o.data = Some(PathBuf::from(val()?)),
            "--result" => o.result = Some(PathBuf::from(val()?)),
            _ => return Err(format!("serve: unknown argument {a:?}")),
        }
    }
    Ok(o)
}

pub fn run(args: &[String]) -> Result<(), String> {
    let o = parse(args)?;
    let web = super::root().join("web");
    if !web.join("pkg/vrt_web.js").is_file() {
        return Err("web/pkg is not built: run `cargo xtask web` first".into());
    }
    let listener = TcpListener::bind(("127.0.0.1", o.port)).map_err(|e| format!("127.0.0.1:{}: {e}", o.port))?;
    println!("serving {} on http://127.0.0.1:{}/", web.display(), o.port);
    for stream in listener.incoming() {
        let Ok(mut s) = stream else { continue };
        match handle(&mut s, &web, &o) {
            Ok(true) => return Ok(()),
            Ok(false) => {}
            Err(e) => eprintln!("serve: {e}"),
        }
    }
    Ok(())
}

/// A file path under `base` for a URL path, refusing `..` and absolute parts.
fn under(base: &Path, url: &str) -> Option<PathBuf> {
    let rel = Path::new(url.trim_start_matches('/'));
    rel.components().all(|c| matches!(c, Component::Normal(_))).then(|| base.join(rel))
}

fn content_type(p: &Path) -> &'static str {
    match p.extension().and_then(|e| e.to_str()).unwrap_or("") {
        "html" => "text/html; charset=utf-8",
        "js" => "text/javascript",
        "wasm" => "application/wasm",
        "css" => "text/css",
        "json" => "application/json",
        "png" => "image/png",
        _ => "application/octet-stream",
    }
}

/// Answers one request; `Ok(true)` when the test result came and the server should stop.
fn handle(s: &mut TcpStream, web: &Path, o: &Options) -> Result<bool, String> {
    let mut r = BufReader::new(s.try_clone().map_err(|e| e.to_string())?);
    let mut line = String::new();
    r.read_line(&mut line).map_err(|e| e.to_string())?;
    let mut parts = line.split_whitespace();
    let (method, target) = (parts.next().unwrap_or(""), parts.next().unwrap_or("/"));
    let mut len = 0usize;
    loop {
        let mut h = String::new();
        if r.read_line(&mut h).map_err(|e| e.to_string())? == 0 || h.trim().is_empty() {
            break;
        }
        if let Some(v) = h.to_ascii_lowercase().strip_prefix("content-length:") {
            len = v.trim().parse().unwrap_or(0);
        }
    }
    let path = target.split('?').next().unwrap_or("/");
    if method == "POST" && path == "/result" {
        let Some(out) = &o.result else { return reply(s, 404, "text/plain", b"no --result file").map(|_| false) };
        let mut body = vec![0u8; len];
        r.read_exact(&mut body).map_err(|e| e.to_string())?;
        std::fs::write(out, &body).map_err(|e| format!("{}: {e}", out.display()))?;
        reply(s, 200, "text/plain", b"ok")?;
        return Ok(true);
    }
    if method == "POST" && path == "/log" {
        // The test page's progress lines, printed as they come (a slow SwiftShader compile
        // shows where it is).
        let mut body = vec![0u8; len];
        r.read_exact(&mut body).map_err(|e| e.to_string())?;
        println!("page: {}", String::from_utf8_lossy(&body));
        return reply(s, 200, "text/plain", b"ok").map(|_| false);
    }
    if method != "GET" {
        return reply(s, 405, "text/plain", b"GET only").map(|_| false);
    }
    let file = match (path.strip_prefix("/data/"), &o.data) {
        (Some(rest), Some(d)) => under(d, rest),
        _ if path.ends_with('/') => under(web, &format!("{path}index.html")),
        _ => under(web, path),
    };
    match file.map(|f| (std::fs::read(&f), f)) {
        Some((Ok(body), f)) => reply(s, 200, content_type(&f), &body)?,
        _ => reply(s, 404, "text/plain", format!("not found: {path}").as_bytes())?,
    }
    Ok(false)
}

fn reply(s: &mut TcpStream, code: u16, ty: &str, body: &[u8]) -> Result<(), String> {
    let head = format!(
        "HTTP/1.1 {code} {}\r\nContent-Type: {ty}\r\nContent-Length: {}\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n",
        if code == 200 { "OK" } else { "Error" },
        body.len()
    );
    s.write_all(head.as_bytes()).and_then(|_| s.write_all(body)).map_err(|e| e.to_string())
}

//! `cargo xtask serve [--port N] [--dist]`: builds the web app and serves it on http://127.0.0.1:8080.
//!
//! The server is a small static file server on `std::net`: GET and HEAD only, files under one folder
//! only, the MIME types a browser needs (`application/wasm` for streaming compilation), and
//! `Cache-Control: no-store` so a rebuild shows at the next reload. It listens on 127.0.0.1 only.

use crate::Outcome;
use crate::dist::build_dist;
use crate::tools::{build_pkg, repo_root};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Component, Path, PathBuf};
use std::time::Duration;

pub fn run(args: &[String]) -> Outcome {
    let mut port: u16 = 8080;
    let mut serve_dist = false;
    let mut rest = args.iter();
    while let Some(arg) = rest.next() {
        match arg.as_str() {
            "--port" => {
                let value = rest.next().ok_or("--port needs a number")?;
                port = value.parse().map_err(|_| format!("--port: {value:?} is not a port number"))?;
            }
            "--dist" => serve_dist = true,
            other => {
                return Err(format!(
                    "unexpected argument {other:?}; usage: cargo xtask serve [--port N] [--dist]"
                ));
            }
        }
    }
    let root = repo_root();
    let folder = if serve_dist {
        build_dist()?
    } else {
        build_pkg(&root)?;
        root.join("web")
    };
    let listener = TcpListener::bind(("127.0.0.1", port))
        .map_err(|e| format!("cannot listen on 127.0.0.1:{port}: {e}"))?;
    println!("serving {} on http://127.0.0.1:{port}/ (Ctrl-C stops)", folder.display());
    serve_forever(listener, folder);
    Ok(())
}

/// Starts the server on a background thread at an ephemeral port; returns the base URL.
pub fn spawn(folder: PathBuf) -> Result<String, String> {
    let listener =
        TcpListener::bind(("127.0.0.1", 0)).map_err(|e| format!("cannot listen on 127.0.0.1: {e}"))?;
    let address = listener.local_addr().map_err(|e| format!("no local address: {e}"))?;
    std::thread::spawn(move || serve_forever(listener, folder));
    Ok(format!("http://{address}/"))
}

fn serve_forever(listener: TcpListener, folder: PathBuf) {
    for stream in listener.incoming() {
        let Ok(stream) = stream else { continue };
        let folder = folder.clone();
        std::thread::spawn(move || {
            match handle(stream, &folder) {
                Ok(()) => {}
                // An idle keep-alive connection timing out, or the browser going away, is normal.
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock
                            | std::io::ErrorKind::TimedOut
                            | std::io::ErrorKind::ConnectionReset
                            | std::io::ErrorKind::BrokenPipe
                    ) => {}
                Err(e) => eprintln!("serve: {e}"),
            }
        });
    }
}

fn handle(stream: TcpStream, folder: &Path) -> std::io::Result<()> {
    stream.set_read_timeout(Some(Duration::from_secs(30)))?;
    let mut reader = BufReader::new(stream.try_clone()?);
    let mut writer = stream;
    loop {
        let mut request_line = String::new();
        if reader.by_ref().take(8192).read_line(&mut request_line)? == 0 {
            return Ok(());
        }
        // Headers: only Connection matters here.
        let mut keep_alive = request_line.contains("HTTP/1.1");
        loop {
            let mut header = String::new();
            if reader.by_ref().take(8192).read_line(&mut header)? == 0 {
                return Ok(());
            }
            let header = header.trim_end();
            if header.is_empty() {
                break;
            }
            if let Some((name, value)) = header.split_once(':')
                && name.eq_ignore_ascii_case("connection")
            {
                keep_alive = !value.trim().eq_ignore_ascii_case("close");
            }
        }
        let mut parts = request_line.split_whitespace();
        let method = parts.next().unwrap_or("");
        let target = parts.next().unwrap_or("/");
        let response = respond(method, target, folder);
        writer.write_all(&response)?;
        writer.flush()?;
        if !keep_alive {
            return Ok(());
        }
    }
}

/// The full HTTP response for one request.
fn respond(method: &str, target: &str, folder: &Path) -> Vec<u8> {
    if method != "GET" && method != "HEAD" {
        return simple(405, "Method Not Allowed", "only GET and HEAD\n");
    }
    let Some(path) = resolve(folder, target) else {
        return simple(404, "Not Found", "not found\n");
    };
    let body = match std::fs::read(&path) {
        Ok(body) => body,
        Err(_) => return simple(404, "Not Found", "not found\n"),
    };
    let mut response = format!(
        "HTTP/1.1 200 OK\r\nContent-Type: {}\r\nContent-Length: {}\r\nCache-Control: no-store\r\n\
         X-Content-Type-Options: nosniff\r\n\r\n",
        mime_type(&path),
        body.len()
    )
    .into_bytes();
    if method == "GET" {
        response.extend_from_slice(&body);
    }
    response
}

fn simple(code: u16, reason: &str, body: &str) -> Vec<u8> {
    format!(
        "HTTP/1.1 {code} {reason}\r\nContent-Type: text/plain; charset=utf-8\r\nContent-Length: {}\r\n\r\n{body}",
        body.len()
    )
    .into_bytes()
}

/// Maps a request target to a file under `folder`; `None` for anything that would leave it.
fn resolve(folder: &Path, target: &str) -> Option<PathBuf> {
    let path = target.split(['?', '#']).next().unwrap_or("/");
    let decoded = percent_decode(path)?;
    let mut resolved = folder.to_path_buf();
    for component in Path::new(decoded.trim_start_matches('/')).components() {
        match component {
            Component::Normal(part) => resolved.push(part),
            Component::CurDir => {}
            _ => return None,
        }
    }
    if resolved.is_dir() {
        resolved.push("index.html");
    }
    resolved.is_file().then_some(resolved)
}

fn percent_decode(text: &str) -> Option<String> {
    let bytes = text.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    let decoded = String::from_utf8(out).ok()?;
    (!decoded.contains('\0')).then_some(decoded)
}

fn mime_type(path: &Path) -> &'static str {
    match path.extension().and_then(|e| e.to_str()).unwrap_or("") {
        "html" => "text/html; charset=utf-8",
        "js" | "mjs" => "text/javascript; charset=utf-8",
        "css" => "text/css; charset=utf-8",
        "wasm" => "application/wasm",
        "svg" => "image/svg+xml",
        "json" => "application/json",
        "png" => "image/png",
        "ts" => "text/plain; charset=utf-8",
        "csv" | "txt" => "text/plain; charset=utf-8",
        _ => "application/octet-stream",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resolve_stays_inside_the_folder() {
        let folder = repo_root().join("web");
        for target in ["/../Cargo.toml", "/%2e%2e/Cargo.toml", "/..%2fCargo.toml", "/%00"] {
            assert_eq!(resolve(&folder, target), None, "{target}");
        }
        assert_eq!(resolve(&folder, "/?x=1"), Some(folder.join("index.html")));
        assert_eq!(resolve(&folder, "/index.html#frag"), Some(folder.join("index.html")));
    }

    #[test]
    fn wasm_has_its_mime_type() {
        assert_eq!(mime_type(Path::new("pkg/a_bg.wasm")), "application/wasm");
        assert_eq!(mime_type(Path::new("app.js")), "text/javascript; charset=utf-8");
    }
}

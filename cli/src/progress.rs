//! A byte progress bar on stderr for long files; hidden when stderr is not a terminal or with `--quiet`.

use crate::failure::CliResult;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::cell::RefCell;
use std::io::IsTerminal;

/// What a library caller sees of a bar on its thread: bytes read and the file's size.
type Hook = Box<dyn FnMut(u64, u64) -> CliResult>;

thread_local! {
    static HOOK: RefCell<Option<Hook>> = const { RefCell::new(None) };
}

/// Runs `body` with `hook` told the position of every byte bar that moves on this thread (the
/// Python package's `progress=`); an error of the hook stops the reading with that error.
pub fn with_hook<T>(hook: Hook, body: impl FnOnce() -> T) -> T {
    let previous = HOOK.with(|cell| cell.replace(Some(hook)));
    let outcome = body();
    HOOK.with(|cell| cell.replace(previous));
    outcome
}

/// Tells the hook of this thread, if any, where `bar` is. The hook is out of its cell while it runs,
/// so a hook that reads a file itself is not told about that file.
pub fn report(bar: &ProgressBar) -> CliResult {
    let Some(mut hook) = HOOK.with(|cell| cell.borrow_mut().take()) else {
        return Ok(());
    };
    let outcome = hook(bar.position(), bar.length().unwrap_or(0));
    HOOK.with(|cell| {
        cell.borrow_mut().get_or_insert(hook);
    });
    outcome
}

/// Files shorter than this finish too fast for a bar to help.
const MIN_BYTES_FOR_BAR: u64 = 32 << 20;

pub fn bytes_bar(total_bytes: u64, quiet: bool, what: &str) -> ProgressBar {
    if quiet || total_bytes < MIN_BYTES_FOR_BAR || !std::io::stderr().is_terminal() {
        // Hidden, but it still counts for the hook.
        let bar = ProgressBar::hidden();
        bar.set_length(total_bytes);
        return bar;
    }
    let bar = ProgressBar::with_draw_target(Some(total_bytes), ProgressDrawTarget::stderr());
    let style = ProgressStyle::with_template(
        "{msg} [{bar:40}] {bytes}/{total_bytes} {binary_bytes_per_sec} eta {eta}",
    )
    .map(|style| style.progress_chars("=> "))
    .unwrap_or_else(|_| ProgressStyle::default_bar());
    bar.set_style(style);
    bar.set_message(what.to_string());
    bar
}

/// A bar counting samples (or other items) when `total` is large enough to be worth showing.
pub fn count_bar(total: u64, quiet: bool, what: &str) -> ProgressBar {
    if quiet || total < 1_000_000 || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
    let style = ProgressStyle::with_template("{msg} [{bar:40}] {human_pos}/{human_len} eta {eta}")
        .map(|style| style.progress_chars("=> "))
        .unwrap_or_else(|_| ProgressStyle::default_bar());
    bar.set_style(style);
    bar.set_message(what.to_string());
    bar
}

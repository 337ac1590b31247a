//! Work spread over threads, and how a long study reports its progress.
use std::io::IsTerminal;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use indicatif::{ProgressBar, ProgressStyle};

use crate::error::StudyError;

/// How a study reports its progress: called from the worker threads.
pub trait Progress: Sync {
    /// `total` more items are coming.
    fn add(&self, total: u64);
    /// One item is done.
    fn done(&self);
    /// Everything is done.
    fn finish(&self);
}

/// No progress reporting.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl Progress for Silent {
    fn add(&self, _: u64) {}
    fn done(&self) {}
    fn finish(&self) {}
}

/// A progress bar on standard error, drawn only when it is a terminal (a log file gets nothing).
#[derive(Debug)]
pub struct TerminalBar(ProgressBar);

impl TerminalBar {
    /// A bar counting `what` (e.g. "runs").
    pub fn new(what: &str) -> Self {
        if !std::io::stderr().is_terminal() {
            return Self(ProgressBar::hidden());
        }
        let bar = ProgressBar::new(0);
        let template = format!(
            "{{spinner}} [{{elapsed_precise}}] {{bar:40}} {{pos}}/{{len}} {what} (eta {{eta}})"
        );
        if let Ok(style) = ProgressStyle::with_template(&template) {
            bar.set_style(style);
        }
        Self(bar)
    }
}

impl Progress for TerminalBar {
    fn add(&self, total: u64) {
        self.0.inc_length(total);
    }
    fn done(&self) {
        self.0.inc(1);
    }
    fn finish(&self) {
        self.0.finish_and_clear();
    }
}

/// `f` over `items` on `threads` workers, the results in item order. After the first failure no new item
/// starts; the error returned is the first in item order (every earlier item has finished by then).
pub fn parallel_map<T: Sync, R: Send, E: Send + From<StudyError>>(
    items: &[T],
    threads: usize,
    progress: &dyn Progress,
    f: impl Fn(&T) -> Result<R, E> + Sync,
) -> Result<Vec<R>, E> {
    let next = AtomicUsize::new(0);
    let failed = AtomicBool::new(false);
    let slots: Mutex<Vec<Option<Result<R, E>>>> =
        Mutex::new((0..items.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..threads.clamp(1, items.len().max(1)) {
            scope.spawn(|| {
                while !failed.load(Ordering::Relaxed) {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(item) = items.get(k) else { break };
                    let r = f(item);
                    if r.is_err() {
                        failed.store(true, Ordering::Relaxed);
                    }
                    progress.done();
                    if let Ok(mut s) = slots.lock() {
                        s[k] = Some(r);
                    }
                }
            });
        }
    });
    let slots = slots.into_inner().unwrap_or_else(|p| p.into_inner());
    let mut out = Vec::with_capacity(items.len());
    for slot in slots {
        match slot {
            Some(Ok(v)) => out.push(v),
            Some(Err(e)) => return Err(e),
            None => return Err(StudyError::Unfinished.into()),
        }
    }
    Ok(out)
}

/// The machine's cores: the default number of workers.
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, usize::from)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_come_in_item_order_and_the_first_error_wins() {
        let items: Vec<u32> = (0..50).collect();
        let squares = parallel_map(&items, 4, &Silent, |&k| Ok::<_, StudyError>(k * k)).unwrap();
        assert_eq!(squares, items.iter().map(|k| k * k).collect::<Vec<_>>());
        let err = parallel_map(&items, 3, &Silent, |&k| {
            if k == 7 || k == 30 {
                Err(StudyError::Spec(format!("item {k}")))
            } else {
                Ok(k)
            }
        })
        .unwrap_err();
        assert_eq!(err.to_string(), "item 7");
    }
}

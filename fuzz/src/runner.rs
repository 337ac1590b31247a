//! Running a target for a number of inputs: each input under `catch_unwind`, timed, and classified; a
//! watchdog that stops the run on an input that never returns; the report and its table.
use std::cell::Cell;
use std::collections::BTreeMap;
use std::panic::{self, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Mutex, Once};
use std::time::{Duration, Instant};

use serde::Serialize;

use crate::mutate::Rng;

/// What one input did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Outcome {
    /// Accepted, and every number of the result is finite (or is a documented ±∞).
    Ok,
    /// Refused, with the class of its error (the message without its numbers and quoted parts).
    Err(String),
    /// Accepted, but the result holds a value it must not: NaN, an unexpected ±∞, a broken limit.
    Bad(String),
}

impl Outcome {
    /// A refusal of class `message` (normalised).
    pub fn err(message: impl std::fmt::Display) -> Self {
        Outcome::Err(class(&message.to_string()))
    }
}

/// One target's state in one thread.
pub trait Worker {
    /// Runs input `index`, drawing everything from `rng`; keeps the input for [`Worker::last_input`].
    fn run(&mut self, rng: &mut Rng, index: u64) -> Outcome;
    /// The last input run, as written to a crash file.
    fn last_input(&self) -> Vec<u8>;
    /// Called after a panic, when the worker's state may be half-updated.
    fn recover(&mut self) {}
    /// Counters the target keeps besides the outcomes (faults injected, fallbacks, allocations).
    fn counters(&self) -> Vec<(&'static str, u64)> {
        Vec::new()
    }
}

/// A fuzz target: the seeds it built once, shared by its workers.
pub trait Target: Sync {
    fn name(&self) -> &'static str;
    fn worker(&self, thread: usize) -> anyhow::Result<Box<dyn Worker + '_>>;
}

/// How a run goes.
#[derive(Debug, Clone)]
pub struct RunOptions {
    pub count: u64,
    pub seed: u64,
    pub threads: usize,
    /// An input that takes longer is a hang.
    pub time_limit: Duration,
    /// An input still running after this long stops the process (it cannot be interrupted).
    pub abort_after: Duration,
    pub crash_dir: Option<PathBuf>,
    pub progress: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            count: 1000,
            seed: 1,
            threads: 1,
            time_limit: Duration::from_secs(2),
            abort_after: Duration::from_secs(60),
            crash_dir: None,
            progress: false,
        }
    }
}

/// A crash or a hang: the input's index (with the seed, enough to replay it) and what happened.
#[derive(Debug, Clone, Serialize)]
pub struct Finding {
    pub index: u64,
    pub kind: String,
    pub message: String,
    pub file: Option<PathBuf>,
}

/// One target's run.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Report {
    pub target: String,
    pub seed: u64,
    pub inputs: u64,
    /// Count per outcome class (`ok`, `err: …`, `bad: …`, `panic: …`, `hang`).
    pub outcomes: BTreeMap<String, u64>,
    pub panics: u64,
    pub hangs: u64,
    pub non_finite: u64,
    pub seconds: f64,
    /// The slowest input \[s\].
    pub slowest: f64,
    pub counters: BTreeMap<String, u64>,
    /// The first findings (at most 20).
    pub findings: Vec<Finding>,
}

impl Report {
    pub fn distinct(&self) -> usize {
        self.outcomes.len()
    }

    pub fn clean(&self) -> bool {
        self.panics == 0 && self.hangs == 0 && self.non_finite == 0
    }
}

/// The class of a message: numbers become `#` and quoted parts `…`, so that one check failing on
/// different values is one outcome.
pub fn class(message: &str) -> String {
    let mut out = String::new();
    let mut quote: Option<char> = None;
    let mut last_digit = false;
    for c in message.chars() {
        if let Some(q) = quote {
            if c == q {
                quote = None;
            }
            continue;
        }
        match c {
            '\'' | '"' | '`' => {
                quote = Some(c);
                out.push('…');
            }
            c if c.is_ascii_digit() => {
                if !last_digit {
                    out.push('#');
                }
            }
            '\n' => out.push(' '),
            c => out.push(c),
        }
        last_digit = c.is_ascii_digit();
    }
    out.chars().take(120).collect()
}

thread_local! {
    static SILENT: Cell<bool> = const { Cell::new(false) };
}

/// Panics inside a fuzz run are expected findings, counted and saved: the default hook would print
/// each. Outside a run (tests in the same process) the previous hook still reports.
fn install_quiet_hook() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let previous = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            if !SILENT.with(Cell::get) {
                previous(info);
            }
        }));
    });
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "non-string panic".into()
    }
}

/// Where each worker is: the start of its input (ns since the run began, 0 when idle) and its index.
struct Slot {
    started: AtomicU64,
    index: AtomicU64,
}

/// Runs `target` for `opts.count` inputs over `opts.threads` threads.
pub fn run(target: &dyn Target, opts: &RunOptions) -> anyhow::Result<Report> {
    install_quiet_hook();
    let threads = opts.threads.max(1);
    let t0 = Instant::now();
    let bar = if opts.progress {
        let b = indicatif::ProgressBar::new(opts.count);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{prefix:>16} [{bar:40}] {pos}/{len} {per_sec} eta {eta}",
            )
            .map_err(|e| anyhow::anyhow!("{e}"))?
            .progress_chars("=> "),
        );
        b.set_prefix(target.name());
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    let slots: Vec<Slot> = (0..threads)
        .map(|_| Slot {
            started: AtomicU64::new(0),
            index: AtomicU64::new(0),
        })
        .collect();
    let done = AtomicBool::new(false);
    let total = Mutex::new(Report {
        target: target.name().to_string(),
        seed: opts.seed,
        ..Report::default()
    });
    // Workers are built in their threads: a controller is not `Send`.
    let failed: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    std::thread::scope(|s| {
        s.spawn(|| watchdog(target.name(), opts, &slots, &done, t0));
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let (slots, total, bar, failed) = (&slots, &total, &bar, &failed);
                s.spawn(move || {
                    let mut w = match target.worker(t) {
                        Ok(w) => w,
                        Err(e) => {
                            *failed.lock().unwrap_or_else(|e| e.into_inner()) = Some(e);
                            return;
                        }
                    };
                    SILENT.with(|f| f.set(true));
                    let r = work(&mut *w, t, threads, target.name(), opts, &slots[t], t0, bar);
                    SILENT.with(|f| f.set(false));
                    merge(&mut total.lock().unwrap_or_else(|e| e.into_inner()), r);
                })
            })
            .collect();
        for h in handles {
            let _ = h.join();
        }
        done.store(true, Ordering::Relaxed);
    });
    if let Some(e) = failed.into_inner().unwrap_or_else(|e| e.into_inner()) {
        return Err(e);
    }
    bar.finish_and_clear();
    let mut report = total.into_inner().unwrap_or_else(|e| e.into_inner());
    report.seconds = t0.elapsed().as_secs_f64();
    report.findings.sort_by_key(|f| f.index);
    report.findings.truncate(20);
    Ok(report)
}

fn merge(into: &mut Report, r: Report) {
    into.inputs += r.inputs;
    into.panics += r.panics;
    into.hangs += r.hangs;
    into.non_finite += r.non_finite;
    into.slowest = into.slowest.max(r.slowest);
    for (k, v) in r.outcomes {
        *into.outcomes.entry(k).or_default() += v;
    }
    for (k, v) in r.counters {
        *into.counters.entry(k).or_default() += v;
    }
    into.findings.extend(r.findings);
}

#[allow(clippy::too_many_arguments)]
fn work(
    w: &mut dyn Worker,
    thread: usize,
    threads: usize,
    name: &str,
    opts: &RunOptions,
    slot: &Slot,
    t0: Instant,
    bar: &indicatif::ProgressBar,
) -> Report {
    let mut r = Report::default();
    let mut since_tick = 0;
    let mut index = thread as u64;
    while index < opts.count {
        let mut rng = Rng::for_case(opts.seed, name, index);
        slot.index.store(index, Ordering::Relaxed);
        let start = Instant::now();
        slot.started
            .store((start - t0).as_nanos().max(1) as u64, Ordering::Relaxed);
        let result = panic::catch_unwind(AssertUnwindSafe(|| w.run(&mut rng, index)));
        let took = start.elapsed();
        slot.started.store(0, Ordering::Relaxed);
        r.inputs += 1;
        r.slowest = r.slowest.max(took.as_secs_f64());
        let record = |r: &mut Report, kind: &str, message: String, w: &dyn Worker| {
            let file = opts.crash_dir.as_ref().and_then(|d| {
                std::fs::create_dir_all(d).ok()?;
                let p = d.join(format!("{name}-{kind}-seed{}-{index}", opts.seed));
                std::fs::write(&p, w.last_input()).ok()?;
                Some(p)
            });
            if r.findings.len() < 20 {
                r.findings.push(Finding {
                    index,
                    kind: kind.into(),
                    message,
                    file,
                });
            }
        };
        let key = match result {
            Ok(Outcome::Ok) => "ok".to_string(),
            Ok(Outcome::Err(c)) => format!("err: {c}"),
            Ok(Outcome::Bad(c)) => {
                r.non_finite += 1;
                record(&mut r, "bad", c.clone(), w);
                format!("bad: {c}")
            }
            Err(payload) => {
                let m = panic_message(&*payload);
                r.panics += 1;
                record(&mut r, "panic", m.clone(), w);
                w.recover();
                format!("panic: {}", class(&m))
            }
        };
        if took > opts.time_limit {
            r.hangs += 1;
            record(&mut r, "hang", format!("{:.3} s", took.as_secs_f64()), w);
            *r.outcomes.entry("hang".into()).or_default() += 1;
        }
        *r.outcomes.entry(key).or_default() += 1;
        since_tick += 1;
        if since_tick == 64 {
            bar.inc(since_tick);
            since_tick = 0;
        }
        index += threads as u64;
    }
    bar.inc(since_tick);
    for (k, v) in w.counters() {
        *r.counters.entry(k.to_string()).or_default() += v;
    }
    r
}

/// An input that never returns cannot be interrupted from outside its thread: say which it was and
/// stop the process, since the run cannot finish.
fn watchdog(name: &str, opts: &RunOptions, slots: &[Slot], done: &AtomicBool, t0: Instant) {
    while !done.load(Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(50));
        let now = t0.elapsed().as_nanos() as u64;
        for s in slots {
            let started = s.started.load(Ordering::Relaxed);
            if started > 0 && now.saturating_sub(started) > opts.abort_after.as_nanos() as u64 {
                eprintln!(
                    "tact-fuzz: {name}: input {} (seed {}) has run for over {:.0} s: a hang; replay it \
                     with --target {name} --seed {} --replay {}",
                    s.index.load(Ordering::Relaxed),
                    opts.seed,
                    opts.abort_after.as_secs_f64(),
                    opts.seed,
                    s.index.load(Ordering::Relaxed),
                );
                std::process::exit(3);
            }
        }
    }
}

/// The table of reports, as Markdown.
pub fn table(reports: &[Report]) -> String {
    let mut s = String::from(
        "| target | inputs | distinct outcomes | panics | hangs | non-finite | inputs/s | slowest input |\n\
         | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n",
    );
    for r in reports {
        s += &format!(
            "| {} | {} | {} | {} | {} | {} | {:.0} | {:.1} ms |\n",
            r.target,
            r.inputs,
            r.distinct(),
            r.panics,
            r.hangs,
            r.non_finite,
            r.inputs as f64 / r.seconds.max(1e-9),
            r.slowest * 1e3,
        );
    }
    s
}

/// The targets' own counters, one line per target that has any.
pub fn counters(reports: &[Report]) -> String {
    let mut s = String::new();
    for r in reports.iter().filter(|r| !r.counters.is_empty()) {
        let list: Vec<String> = r.counters.iter().map(|(k, v)| format!("{k} {v}")).collect();
        s += &format!("{}: {}\n", r.target, list.join(", "));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classes_drop_numbers_and_quoted_parts() {
        assert_eq!(
            class("line 12: field 'mass' = 1e9 is not in (0, 10]"),
            "line #: field … = #e# is not in (#, #]"
        );
    }
}

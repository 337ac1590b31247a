//! The CI's short fuzz run: every target for a few thousand inputs, none of which may panic, hang or
//! give a non-finite result. `tact-fuzz --target all --count 1000000` is the full run.
use std::time::Duration;

use tact_fuzz::{RunOptions, TARGETS, runner};

#[global_allocator]
static GLOBAL: tact_alloc_count::CountingAllocator = tact_alloc_count::CountingAllocator;

fn short(name: &str, count: u64) {
    let t = tact_fuzz::target(name).unwrap();
    let opts = RunOptions {
        count,
        // Another seed than the full run's, so that CI tries inputs the full run did not.
        seed: 20_260_101,
        threads: 1,
        time_limit: Duration::from_secs(5),
        ..RunOptions::default()
    };
    let r = runner::run(&*t, &opts).unwrap();
    print!("{}", runner::table(std::slice::from_ref(&r)));
    print!("{}", runner::counters(std::slice::from_ref(&r)));
    assert_eq!(r.inputs, count);
    assert!(r.clean(), "{name}: {:#?}", r.findings);
    // The mutants reach past the tokenizers: several error classes, and some accepted.
    assert!(r.distinct() >= 2, "{name}: {:?}", r.outcomes);
    assert!(
        r.outcomes.get("ok").copied().unwrap_or(0) > 0,
        "{name}: {:?}",
        r.outcomes
    );
    if name.starts_with("states-mode-b") {
        let c = &r.counters;
        let injected: u64 = [
            "injected solver failures",
            "injected time-outs",
            "injected NaN outputs",
        ]
        .iter()
        .map(|k| c[*k])
        .sum();
        assert!(injected > count / 20, "{name}: {c:?}");
        assert_eq!(c["injected faults caught"], injected, "{name}");
        assert!(c["at rate limit (joint-cycles)"] > 0, "{name}");
    }
    if name.starts_with("states") {
        assert_eq!(r.counters["allocation counting on"], 1);
        assert_eq!(r.counters["cycles allocating outside Clarabel"], 0);
    }
}

#[test]
fn file_targets() {
    for name in &TARGETS[..8] {
        short(name, 3000);
    }
}

#[test]
fn state_targets() {
    for name in &TARGETS[8..] {
        short(name, 3000);
    }
}

#[test]
fn the_binary_prints_its_table() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_tact-fuzz"))
        .args([
            "--target",
            "scenario,states-mode-a",
            "--count",
            "500",
            "--quiet",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("| target | inputs | distinct outcomes | panics | hangs | non-finite |"));
    assert!(text.contains("| scenario | 500 |"), "{text}");
    assert!(text.contains("| states-mode-a | 500 |"), "{text}");
}

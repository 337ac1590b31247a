//! The network head source over loopback, against the tracker fed directly: datagrams with loss,
//! reordering (across cycles and within one) and a repeat reach the tracker as the same samples; a
//! bounded flood of malformed datagrams from the allowed sender and of valid-looking ones from foreign
//! senders, interleaved with them, leaves every head estimate equal bit for bit, and no poll allocates.
//!
//! The control loop here is the test's own thread: before each cycle that a datagram is due in, it sends
//! the datagrams and waits until the reader thread has judged them (its `valid` counter), so that what
//! each poll finds is fixed by the schedule and not by thread timing. Cycle times are printed
//! (`cargo test --release -p tact-risk --test udp_source -- --nocapture`), not asserted.
use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use tact_alloc_count::{CountingAllocator, count_allocations};
use tact_risk::source::{DatagramLimits, HeadDatagram, UdpMonitor, unix_now};
use tact_risk::{
    HeadEstimate, HeadSample, HeadSource, HeadTracker, TrackerSettings, TrackingStatus,
    UdpHeadSource, UdpSettings,
};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// Control period \[s\] (a power of two, so that cycle times are exact).
const DT: f64 = 1.0 / 1024.0;
/// Frame period, 32 cycles (~31 Hz), and the delivery delay, 20 cycles (~20 ms).
const FRAME_CYCLES: usize = 32;
const DELAY_CYCLES: usize = 20;
const FRAMES: usize = 48;

/// Frame k: stamp k/32 s after the epoch (exact in f64 beside a Unix time), a head walking and turning.
fn frame(epoch: f64, k: usize) -> HeadDatagram {
    let q = UnitQuaternion::from_euler_angles(0.0, 0.0, 0.03 * k as f64);
    HeadDatagram {
        stamp: epoch + k as f64 / 32.0,
        position: [0.9 - 0.01 * k as f64, 0.6 - 0.02 * k as f64, 1.1],
        orientation: [q.w, q.i, q.j, q.k],
    }
}

/// The sample frame k is on the controller's clock, built as the source builds it.
fn sample(k: usize) -> HeadSample {
    let d = frame(0.0, k);
    let [w, x, y, z] = d.orientation;
    HeadSample {
        time: k as f64 / 32.0,
        position: Vector3::from(d.position),
        orientation: UnitQuaternion::new_unchecked(Quaternion::new(w, x, y, z)),
    }
}

/// Which frames are sent in which cycle, in sending order: the frames k with k mod 7 = 3 and frames 40
/// to 44 (a gap longer than the tracker's 0.1 s timeout) lost; 12 held back and sent alone 8 cycles
/// after 13; 21 and 20 sent in the same cycle, the newer first; 30 sent twice.
fn schedule() -> Vec<(usize, Vec<usize>)> {
    let due = |k: usize| k * FRAME_CYCLES + DELAY_CYCLES;
    let mut out: Vec<(usize, Vec<usize>)> = Vec::new();
    for k in 0..FRAMES {
        let frames = match k {
            _ if k % 7 == 3 || (40..=44).contains(&k) => vec![],
            12 | 20 => vec![],
            21 => vec![21, 20],
            30 => vec![30, 30],
            _ => vec![k],
        };
        if !frames.is_empty() {
            out.push((due(k), frames));
        }
    }
    out.push((due(13) + 8, vec![12]));
    out.sort_by_key(|(cycle, _)| *cycle);
    out
}

/// Frames lost (k mod 7 = 3: 7 of them; 40 to 44: 5 more).
const LOST: u64 = 12;

fn cycles() -> usize {
    FRAMES * FRAME_CYCLES + 200
}

/// The estimate's numbers as bits, with the status, for an exact comparison.
fn bits(e: &HeadEstimate) -> Vec<u64> {
    let mut v = vec![e.status as u64, e.assume_max_risk as u64];
    if let Some(p) = &e.pose {
        v.extend(p.position.iter().map(|x| x.to_bits()));
        v.extend(p.orientation.coords.iter().map(|x| x.to_bits()));
    }
    v.extend(e.velocity.iter().map(|x| x.to_bits()));
    v.push(e.sigma.to_bits());
    v.extend(e.age.map(f64::to_bits));
    v
}

/// The tracker fed the schedule directly, each cycle the newest (by stamp) frame delivered in it.
fn direct() -> (Vec<Vec<u64>>, HeadTracker) {
    let mut tracker = HeadTracker::new(TrackerSettings::default()).unwrap();
    let sched = schedule();
    let mut estimates = Vec::new();
    for j in 0..cycles() {
        let newest = sched
            .iter()
            .find(|(c, _)| *c == j)
            .and_then(|(_, frames)| frames.iter().max().copied());
        estimates.push(bits(&tracker.update(j as f64 * DT, newest.map(sample))));
    }
    (estimates, tracker)
}

/// An epoch near this host's clock at a whole second, so that every stamp is exact.
fn epoch() -> f64 {
    unix_now().floor()
}

fn limits() -> DatagramLimits {
    // The schedule's stamps span 1.5 s from a whole second: generous bounds (the parser's own are
    // tested in its module).
    DatagramLimits {
        future: 10.0,
        max_age: 10.0,
        ..DatagramLimits::default()
    }
}

fn wait_for(
    monitor: &UdpMonitor,
    what: &str,
    done: impl Fn(&tact_risk::source::UdpCounters) -> bool,
) {
    let start = Instant::now();
    while !done(&monitor.counters()) {
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "{what}: {:?}",
            monitor.counters()
        );
        std::thread::yield_now();
    }
}

struct Run {
    estimates: Vec<Vec<u64>>,
    tracker: HeadTracker,
    counters: tact_risk::source::UdpCounters,
    allocations: u64,
    busy_reads: u64,
    cycle_ns: Vec<u64>,
    flood_sent: u64,
}

/// Datagrams a flood sends: from the allowed sender, each kind of malformed one; from foreign senders,
/// valid-looking frames newer than every real one and elsewhere.
fn flood_datagram(epoch: f64, n: u64) -> (bool, Vec<u8>) {
    let mut d = frame(epoch, 47);
    d.position = [0.1, 0.1, 0.1];
    let foreign = n.is_multiple_of(3);
    if foreign {
        d.stamp = epoch + 1.6 + n as f64 * 1e-6;
        return (true, d.encode().to_vec());
    }
    let mut b = d.encode().to_vec();
    match n % 11 {
        0 => b.truncate((n % 72) as usize),
        1 => b.extend(std::iter::repeat_n(0u8, 1 + (n % 200) as usize)),
        2 => b[0] ^= 1 << (n % 8),
        3 => b[4] = 2,
        4 => b[6] = 1,
        5 => b[8 + 8 * (n % 8) as usize..16 + 8 * (n % 8) as usize]
            .copy_from_slice(&[f64::NAN, f64::INFINITY][(n % 2) as usize].to_le_bytes()),
        6 => b[16..24].copy_from_slice(&1e6f64.to_le_bytes()),
        7 => b[40..48].copy_from_slice(&0.5f64.to_le_bytes()),
        8 => b[8..16].copy_from_slice(&(epoch + 100.0).to_le_bytes()),
        9 => b[8..16].copy_from_slice(&(epoch - 100.0).to_le_bytes()),
        _ => {
            // Random bytes of the right size, with the right header now and then.
            let mut x = n.wrapping_mul(0x9E37_79B9_7F4A_7C15);
            for byte in b.iter_mut() {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                *byte = x as u8;
            }
            if n.is_multiple_of(2) {
                b[..8].copy_from_slice(&[b'T', b'K', b'H', b'D', 1, 0, 0, 0]);
            }
        }
    }
    (false, b)
}

/// Datagrams the flood sends in all, and at least between two cycles with datagrams.
const FLOOD: u64 = 24_000;
const FLOOD_PER_FRAME: u64 = 400;
/// Flood datagrams queued and not yet received, at most (the socket's buffer holds a few hundred).
const IN_FLIGHT: u64 = 64;

fn run_over_loopback(flood: bool) -> Run {
    let sender = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut settings = UdpSettings::loopback(0);
    settings.senders = vec![sender.local_addr().unwrap()];
    settings.limits = limits();
    let mut source = UdpHeadSource::start(settings).unwrap();
    let to: SocketAddr = source.local_addr();
    assert!(to.ip().is_loopback());
    let epoch = epoch();
    source.set_epoch(epoch);
    let monitor = source.monitor();
    let mut tracker = HeadTracker::new(TrackerSettings::default()).unwrap();
    let sched = schedule();
    let flood_sent = AtomicU64::new(0);
    let stop = AtomicBool::new(false);
    let (mut estimates, mut cycle_ns) = (Vec::new(), Vec::new());
    let (mut allocations, mut valid_sent) = (0u64, 0u64);

    std::thread::scope(|scope| {
        let flooder = flood.then(|| {
            let (sender, monitor, flood_sent, stop) = (&sender, &monitor, &flood_sent, &stop);
            scope.spawn(move || {
                let foreign_port = UdpSocket::bind("127.0.0.1:0").unwrap();
                let foreign_host = UdpSocket::bind("127.0.0.2:0").unwrap();
                let mut foreign = 0u64;
                for n in 0..FLOOD {
                    if stop.load(Ordering::Relaxed) {
                        break;
                    }
                    // Back-pressure: the socket's buffer never overflows, so no real frame is lost.
                    while n.saturating_sub(monitor.counters().received) > IN_FLIGHT
                        && !stop.load(Ordering::Relaxed)
                    {
                        std::thread::yield_now();
                    }
                    let (is_foreign, bytes) = flood_datagram(epoch, n);
                    let socket = match (is_foreign, n % 2) {
                        (false, _) => sender,
                        (true, 0) => &foreign_port,
                        (true, _) => &foreign_host,
                    };
                    socket.send_to(&bytes, to).unwrap();
                    foreign += is_foreign as u64;
                    flood_sent.fetch_add(1, Ordering::Release);
                }
                foreign
            })
        });
        let mut batch = 0u64;
        for j in 0..cycles() {
            if let Some((_, frames)) = sched.iter().find(|(c, _)| *c == j) {
                batch += 1;
                if flood {
                    // Between two cycles with datagrams, at least FLOOD_PER_FRAME flood datagrams.
                    let want = (batch * FLOOD_PER_FRAME).min(FLOOD);
                    while flood_sent.load(Ordering::Acquire) < want {
                        std::thread::yield_now();
                    }
                }
                for &k in frames {
                    sender.send_to(&frame(epoch, k).encode(), to).unwrap();
                }
                valid_sent += frames.len() as u64;
                wait_for(&monitor, "the frames judged", |c| c.valid >= valid_sent);
            }
            let t = j as f64 * DT;
            let started = Instant::now();
            let (n, estimate) = count_allocations(|| {
                let s = source.poll(t);
                tracker.update(t, s)
            });
            cycle_ns.push(started.elapsed().as_nanos() as u64);
            allocations += n;
            estimates.push(bits(&estimate));
        }
        stop.store(true, Ordering::Relaxed);
        let foreign = flooder.map_or(0, |f| f.join().unwrap());
        if flood {
            let sent = flood_sent.load(Ordering::Acquire);
            wait_for(&monitor, "the flood received", |c| {
                c.received >= sent + valid_sent
            });
            let c = monitor.counters();
            assert_eq!(c.foreign, foreign, "{c:?}");
            assert_eq!(c.refused_total(), sent - foreign, "{c:?}");
            assert!(
                c.refused.iter().all(|&n| n > 0),
                "every class refused: {c:?}"
            );
        }
    });
    Run {
        estimates,
        tracker,
        counters: source.counters(),
        allocations,
        busy_reads: source.busy_reads(),
        cycle_ns,
        flood_sent: flood_sent.load(Ordering::Acquire),
    }
}

fn quantiles(ns: &[u64]) -> String {
    let mut v = ns.to_vec();
    v.sort_unstable();
    let q = |p: f64| v[((v.len() - 1) as f64 * p) as usize];
    format!(
        "p50 {} ns, p99 {} ns, max {} ns",
        q(0.5),
        q(0.99),
        v[v.len() - 1]
    )
}

#[test]
fn datagrams_with_loss_and_reordering_reach_the_tracker_as_samples() {
    let (expected, reference) = direct();
    let run = run_over_loopback(false);
    // Frames sent: 48 less the lost, plus one repeat; 12 (after 13), 20 (after 21) and the repeat of
    // 30 are not newer than one already received.
    let c = run.counters;
    let frames = FRAMES as u64;
    assert_eq!(c.valid, frames - LOST + 1, "{c:?}");
    assert_eq!(c.not_newer, 3, "{c:?}");
    assert_eq!(c.published, frames - LOST - 2, "{c:?}");
    assert_eq!(c.foreign + c.refused_total() + c.socket_errors, 0, "{c:?}");
    assert_eq!(run.tracker.counters().accepted, c.published);
    // The direct tracker saw 12 after 13 and ignored it; its estimates are the same.
    assert_eq!(reference.counters().accepted, c.published);
    assert_eq!(reference.counters().ignored_out_of_order, 1);
    let first_difference = run
        .estimates
        .iter()
        .zip(&expected)
        .position(|(a, b)| a != b);
    assert_eq!(first_difference, None, "cycle of the first difference");
    // The schedule exercised the tracker: tracking, holding, and stale twice (the gap of frames 40 to
    // 45, and after the last frame).
    assert_eq!(run.tracker.counters().stale_episodes, 2);
    assert_eq!(run.tracker.status(), TrackingStatus::Stale);
    assert_eq!(run.allocations, 0);
    println!(
        "no flood: poll + tracker {}, {} busy reads",
        quantiles(&run.cycle_ns),
        run.busy_reads
    );
}

#[test]
fn a_flood_of_malformed_and_foreign_datagrams_changes_no_estimate() {
    let quiet = run_over_loopback(false);
    let flooded = run_over_loopback(true);
    assert!(flooded.flood_sent >= FRAMES as u64 * FLOOD_PER_FRAME / 2);
    assert_eq!(flooded.counters.published, quiet.counters.published);
    assert_eq!(flooded.counters.valid, quiet.counters.valid);
    let first_difference = flooded
        .estimates
        .iter()
        .zip(&quiet.estimates)
        .position(|(a, b)| a != b);
    assert_eq!(first_difference, None, "cycle of the first difference");
    assert_eq!(flooded.estimates.len(), quiet.estimates.len());
    assert_eq!(flooded.tracker.counters(), quiet.tracker.counters());
    assert_eq!(flooded.allocations, 0);
    println!(
        "flood of {} datagrams ({:?}): poll + tracker {}, {} busy reads; without: {}, {} busy reads",
        flooded.flood_sent,
        flooded.counters,
        quantiles(&flooded.cycle_ns),
        flooded.busy_reads,
        quantiles(&quiet.cycle_ns),
        quiet.busy_reads
    );
}

#[test]
fn only_configured_senders_on_the_loopback_by_default() {
    let settings = UdpSettings::loopback(0);
    assert!(settings.bind.ip().is_loopback());
    assert!(settings.senders.iter().all(|s| s.ip().is_loopback()));
    let mut empty = UdpSettings::loopback(0);
    empty.senders.clear();
    let e = UdpHeadSource::start(empty).unwrap_err();
    assert!(e.to_string().contains("no sender allowed"), "{e}");
    let mut bad = UdpSettings::loopback(0);
    bad.limits.max_age = f64::NAN;
    assert!(UdpHeadSource::start(bad).is_err());
    // A port taken: the error names the address.
    let taken = UdpHeadSource::start(UdpSettings::loopback(0)).unwrap();
    let e = UdpHeadSource::start(UdpSettings::loopback(taken.local_addr().port())).unwrap_err();
    assert!(
        e.to_string().contains(&taken.local_addr().to_string()),
        "{e}"
    );
}

/// A live sender at ~30 Hz stamping with this host's clock, against the default limits: the samples
/// arrive within a cycle or two and the tracker tracks.
#[test]
fn a_live_sender_with_the_default_limits() {
    let sender = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut source = UdpHeadSource::start(UdpSettings::loopback(0)).unwrap();
    let to = source.local_addr();
    source.set_epoch_now();
    let epoch = source.epoch();
    let mut tracker = HeadTracker::new(TrackerSettings::default()).unwrap();
    let start = Instant::now();
    let mut next_frame = 0.0;
    let mut tracking = 0;
    while start.elapsed() < Duration::from_millis(300) {
        let now = unix_now();
        if now - epoch >= next_frame {
            let mut d = frame(0.0, 0);
            d.stamp = now;
            sender.send_to(&d.encode(), to).unwrap();
            next_frame += 1.0 / 30.0;
        }
        let e = tracker.update(now - epoch, source.poll(now - epoch));
        tracking += (e.status == TrackingStatus::Tracking) as usize;
        std::thread::sleep(Duration::from_micros(500));
    }
    let c = source.counters();
    assert!(c.published >= 5, "{c:?}");
    assert_eq!(c.refused_total(), 0, "{c:?}");
    assert!(tracking >= 5, "{tracking}");
    assert_ne!(tracker.status(), TrackingStatus::NeverSeen);
}

//! The network head source: head datagrams ([`super::datagram`]) over UDP from a motion-capture bridge.
//!
//! A reader thread of its own receives the datagrams, drops those from a sender not in
//! [`UdpSettings::senders`] unread, checks the others ([`super::datagram::parse`], against this host's
//! clock), and writes the newest valid sample (by stamp) into a single-slot exchange ([`super::slot`]).
//! The control loop's [`HeadSource::poll`] reads that slot: a few atomic loads, no lock, no system call,
//! no allocation, never waiting for the reader thread.
//!
//! The stamps are on the Unix clock; the samples handed to the tracker are on the controller's clock:
//! `time = stamp − epoch`, where the epoch is the Unix time of controller time 0 ([`Self::set_epoch`];
//! by default the time the source started).
use std::io;
use std::net::{IpAddr, Ipv4Addr, SocketAddr, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use super::HeadSource;
use super::datagram::{self, DatagramError, DatagramLimits, HeadDatagram};
use super::slot::{Read, Slot};
use crate::tracking::HeadSample;

/// Settings of a [`UdpHeadSource`].
#[derive(Debug, Clone, PartialEq)]
pub struct UdpSettings {
    /// The address to listen on. [`UdpSettings::loopback`] gives 127.0.0.1: no other host can reach it.
    pub bind: SocketAddr,
    /// The senders accepted: a datagram from any other address is dropped unread. A port of 0 accepts
    /// every port of that address. Default: 127.0.0.1, any port.
    pub senders: Vec<SocketAddr>,
    /// What a datagram must meet besides its layout.
    pub limits: DatagramLimits,
}

impl UdpSettings {
    /// Listening on 127.0.0.1:`port` (0: a free port), accepting local senders only.
    pub fn loopback(port: u16) -> Self {
        let local = IpAddr::V4(Ipv4Addr::LOCALHOST);
        Self {
            bind: SocketAddr::new(local, port),
            senders: vec![SocketAddr::new(local, 0)],
            limits: DatagramLimits::default(),
        }
    }

    fn allows(&self, from: &SocketAddr) -> bool {
        self.senders
            .iter()
            .any(|s| s.ip() == from.ip() && (s.port() == 0 || s.port() == from.port()))
    }
}

/// Counts of what the reader thread received, by what became of each datagram.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct UdpCounters {
    /// Datagrams received from any sender.
    pub received: u64,
    /// Dropped unread: from a sender not in [`UdpSettings::senders`].
    pub foreign: u64,
    /// Refused by the parser, per [`DatagramError::CLASSES`].
    pub refused: [u64; 9],
    /// Valid (counted once the slot shows what became of it: a poll after `valid` reached n sees the
    /// n-th valid datagram's effect).
    pub valid: u64,
    /// Valid but not newer than the newest valid one (out of order or repeated): not handed on, since
    /// the tracker would ignore it.
    pub not_newer: u64,
    /// Written into the slot for the control loop.
    pub published: u64,
    /// Errors of the socket other than its read time-out.
    pub socket_errors: u64,
}

impl UdpCounters {
    /// Datagrams refused by the parser, all classes.
    pub fn refused_total(&self) -> u64 {
        self.refused.iter().sum()
    }
}

#[derive(Debug, Default)]
struct Shared {
    slot: Slot,
    stop: AtomicBool,
    received: AtomicU64,
    foreign: AtomicU64,
    refused: [AtomicU64; 9],
    valid: AtomicU64,
    not_newer: AtomicU64,
    published: AtomicU64,
    socket_errors: AtomicU64,
}

/// The reader thread's read time-out: how long [`UdpHeadSource`]'s drop may wait for it.
const READ_TIMEOUT: Duration = Duration::from_millis(20);

/// Head samples received over UDP (see the module's doc). Dropping it stops its reader thread.
#[derive(Debug)]
pub struct UdpHeadSource {
    shared: Arc<Shared>,
    local: SocketAddr,
    epoch: f64,
    seen: u64,
    busy_reads: u64,
    reader: Option<JoinHandle<()>>,
}

/// This host's clock, s since the Unix epoch.
pub fn unix_now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(f64::NAN, |d| d.as_secs_f64())
}

impl UdpHeadSource {
    /// Binds the socket and starts the reader thread. Refused: limits that cannot be used, an empty
    /// list of senders, an address that cannot be bound.
    pub fn start(settings: UdpSettings) -> io::Result<Self> {
        let invalid = |m: String| io::Error::new(io::ErrorKind::InvalidInput, m);
        settings
            .limits
            .validate()
            .map_err(|e| invalid(format!("head datagram limits: {e}")))?;
        if settings.senders.is_empty() {
            return Err(invalid(
                "no sender allowed: give the motion-capture bridge's address".into(),
            ));
        }
        let socket = UdpSocket::bind(settings.bind).map_err(|e| {
            io::Error::new(
                e.kind(),
                format!("binding {} for head datagrams: {e}", settings.bind),
            )
        })?;
        socket.set_read_timeout(Some(READ_TIMEOUT))?;
        let local = socket.local_addr()?;
        let shared = Arc::new(Shared::default());
        let reader = {
            let shared = shared.clone();
            std::thread::Builder::new()
                .name("tact-head-udp".into())
                .spawn(move || receive(&socket, &settings, &shared))?
        };
        Ok(Self {
            shared,
            local,
            epoch: unix_now(),
            seen: 0,
            busy_reads: 0,
            reader: Some(reader),
        })
    }

    /// The address the socket is bound to (with the port chosen, when 0 was asked for).
    pub fn local_addr(&self) -> SocketAddr {
        self.local
    }

    /// Controller time 0 is Unix time `epoch` \[s\] from now on.
    pub fn set_epoch(&mut self, epoch: f64) {
        self.epoch = epoch;
    }

    /// Controller time 0 is now.
    pub fn set_epoch_now(&mut self) {
        self.epoch = unix_now();
    }

    /// The Unix time of controller time 0 \[s\].
    pub fn epoch(&self) -> f64 {
        self.epoch
    }

    /// What the reader thread received so far.
    pub fn counters(&self) -> UdpCounters {
        self.shared.counters()
    }

    /// A handle on the counters for another thread (a supervisor, a log).
    pub fn monitor(&self) -> UdpMonitor {
        UdpMonitor {
            shared: self.shared.clone(),
        }
    }

    /// Polls that found the reader thread writing the slot at every try (the sample is taken at the
    /// next poll).
    pub fn busy_reads(&self) -> u64 {
        self.busy_reads
    }
}

impl Shared {
    fn counters(&self) -> UdpCounters {
        let load = |a: &AtomicU64| a.load(Ordering::Acquire);
        UdpCounters {
            received: load(&self.received),
            foreign: load(&self.foreign),
            refused: std::array::from_fn(|k| load(&self.refused[k])),
            valid: load(&self.valid),
            not_newer: load(&self.not_newer),
            published: load(&self.published),
            socket_errors: load(&self.socket_errors),
        }
    }
}

/// The counters of a [`UdpHeadSource`], readable from any thread.
#[derive(Debug, Clone)]
pub struct UdpMonitor {
    shared: Arc<Shared>,
}

impl UdpMonitor {
    /// What the reader thread received so far.
    pub fn counters(&self) -> UdpCounters {
        self.shared.counters()
    }
}

impl HeadSource for UdpHeadSource {
    fn start_clock(&mut self) {
        self.set_epoch_now();
    }

    fn poll(&mut self, _now: f64) -> Option<HeadSample> {
        match self.shared.slot.read(self.seen) {
            Read::Unchanged => None,
            Read::Busy => {
                self.busy_reads += 1;
                None
            }
            Read::Fresh(seen, words) => {
                self.seen = seen;
                let d = HeadDatagram::from_words(words);
                let [w, x, y, z] = d.orientation;
                Some(HeadSample {
                    time: d.stamp - self.epoch,
                    position: Vector3::from(d.position),
                    orientation: UnitQuaternion::new_unchecked(Quaternion::new(w, x, y, z)),
                })
            }
        }
    }
}

impl Drop for UdpHeadSource {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        if let Some(reader) = self.reader.take() {
            let _ = reader.join();
        }
    }
}

/// The reader thread: until stopped, receive, filter, check, publish the newest.
fn receive(socket: &UdpSocket, settings: &UdpSettings, shared: &Shared) {
    // Larger than a datagram, so that a longer one is seen as longer (and refused), not truncated.
    let mut buffer = [0u8; 2 * datagram::DATAGRAM_LEN];
    let mut newest = f64::NEG_INFINITY;
    // Release: a counter read with Acquire ([`UdpHeadSource::counters`]) shows the slot as written.
    let bump = |a: &AtomicU64| a.fetch_add(1, Ordering::Release);
    while !shared.stop.load(Ordering::Relaxed) {
        let (len, from) = match socket.recv_from(&mut buffer) {
            Ok(r) => r,
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) =>
            {
                continue;
            }
            Err(_) => {
                bump(&shared.socket_errors);
                // A persistent error must not spin a core.
                std::thread::sleep(READ_TIMEOUT);
                continue;
            }
        };
        bump(&shared.received);
        if !settings.allows(&from) {
            bump(&shared.foreign);
            continue;
        }
        match datagram::parse(&buffer[..len], unix_now(), &settings.limits) {
            Err(e) => {
                bump(&shared.refused[DatagramError::class(&e)]);
            }
            Ok(d) => {
                if d.stamp > newest {
                    newest = d.stamp;
                    shared.slot.write(&d.words());
                    bump(&shared.published);
                } else {
                    bump(&shared.not_newer);
                }
                // Last: `valid` counts datagrams whose fate the slot already shows.
                bump(&shared.valid);
            }
        }
    }
}

//! Where the head samples come from: the [`HeadSource`] interface, and its network implementation
//! [`UdpHeadSource`] for a motion-capture bridge (the scenario plan's implementation, for the
//! simulation, is `tact_sim::mocap::PlannedHead`).
//!
//! A control loop calls [`HeadSource::poll`] once per cycle and hands the result to the
//! [`crate::HeadTracker`] (or [`crate::RiskMonitor`], or a tact-control controller's `CycleInput::head`):
//! the tracker judges loss, latency, jumps and order, whatever the source.
//!
//! # The network source
//!
//! The socket is a way into a robot's control loop, so it lets in only what belongs there:
//!
//! - it binds to the loopback interface unless another address is given ([`UdpSettings::loopback`],
//!   [`UdpSettings::bind`]);
//! - it drops unread every datagram from a sender not in [`UdpSettings::senders`];
//! - it checks each datagram before the tracker can see it ([`datagram::parse`]): its size, magic,
//!   layout version, finite values, a position within reach, a unit quaternion, and a plausible time
//!   stamp (not ahead of this host's clock by more than [`DatagramLimits::future`], not older than
//!   [`DatagramLimits::max_age`]);
//! - it is read by a thread of its own, outside the control cycle, which hands the newest valid sample
//!   to the control loop through a lock-free single slot: `poll` never blocks, never makes a system
//!   call and never allocates, however many datagrams arrive.
//!
//! The layout (72 bytes, little-endian) is in [`datagram`] and docs/robots.md; a sender in Python:
//!
//! ```text
//! import socket, struct, time
//! s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
//! s.sendto(b"TKHD" + struct.pack("<HH8d", 1, 0, time.time(), x, y, z, qw, qx, qy, qz),
//!          ("127.0.0.1", 9870))
//! ```
pub mod datagram;
mod slot;
pub mod udp;

pub use datagram::{DatagramError, DatagramLimits, HeadDatagram};
pub use udp::{UdpCounters, UdpHeadSource, UdpMonitor, UdpSettings, unix_now};

use crate::tracking::HeadSample;

/// A source of head samples for a control loop.
pub trait HeadSource {
    /// The sample that arrived since the previous call, if any, for the cycle at controller time `now`
    /// \[s\], its stamp on the controller's clock. Called once per control cycle: it returns at once,
    /// without blocking or allocating. The sample is not checked against the tracker's rules (order,
    /// freshness): the tracker does that.
    fn poll(&mut self, now: f64) -> Option<HeadSample>;

    /// Controller time 0 is now: a source whose samples carry another clock's stamps (a network
    /// source's Unix time) maps them onto the controller's clock from here on. Called once, when the
    /// control loop starts. Default: nothing (the source's stamps are the controller's time already).
    fn start_clock(&mut self) {}
}

impl<S: HeadSource + ?Sized> HeadSource for &mut S {
    fn poll(&mut self, now: f64) -> Option<HeadSample> {
        (**self).poll(now)
    }

    fn start_clock(&mut self) {
        (**self).start_clock()
    }
}

impl<S: HeadSource + ?Sized> HeadSource for Box<S> {
    fn poll(&mut self, now: f64) -> Option<HeadSample> {
        (**self).poll(now)
    }

    fn start_clock(&mut self) {
        (**self).start_clock()
    }
}

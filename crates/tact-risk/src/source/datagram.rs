//! The head datagram: its binary layout, its writer and its checked parser.
//!
//! One datagram carries one head pose, 72 bytes, every field little-endian:
//!
//! | bytes | field | type | meaning |
//! | --- | --- | --- | --- |
//! | 0..4 | magic | 4 bytes | `TKHD` (0x54 0x4B 0x48 0x44) |
//! | 4..6 | version | u16 | layout version, [`VERSION`] = 1 |
//! | 6..8 | reserved | u16 | 0 |
//! | 8..16 | stamp | f64 | capture time, s since the Unix epoch (UTC), on a clock shared with the controller's host |
//! | 16..40 | x_U | 3 × f64 | head position x, y, z in the world frame \[m\] |
//! | 40..72 | R_U | 4 × f64 | head orientation as a unit quaternion w, x, y, z (the gaze u = R_U e_1) |
//!
//! [`parse`] refuses a datagram that is not exactly [`DATAGRAM_LEN`] bytes, whose magic, version or
//! reserved field differ, that holds a value that is not finite, whose position lies farther than
//! [`DatagramLimits::max_position`] from the origin, whose quaternion's norm is off 1 by more than
//! [`DatagramLimits::norm_tolerance`], or whose stamp lies more than [`DatagramLimits::future`] ahead of
//! the receiver's clock or more than [`DatagramLimits::max_age`] behind it. Order (a stamp older than one
//! already received) is not judged here. The parser does not allocate.

use crate::error::{SettingsError, require_positive};

/// The magic at the start of every head datagram.
pub const MAGIC: [u8; 4] = *b"TKHD";
/// The layout version this parser reads.
pub const VERSION: u16 = 1;
/// The size of a head datagram \[bytes\].
pub const DATAGRAM_LEN: usize = 72;

/// The names of the f64 fields, in their order in the datagram (for errors).
pub const FIELDS: [&str; 8] = ["stamp", "x", "y", "z", "qw", "qx", "qy", "qz"];

/// One head pose as a datagram carries it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadDatagram {
    /// Capture time, s since the Unix epoch.
    pub stamp: f64,
    /// x_U \[m\], world frame.
    pub position: [f64; 3],
    /// R_U as (w, x, y, z).
    pub orientation: [f64; 4],
}

impl HeadDatagram {
    /// The datagram's bytes in the layout of the module's table.
    pub fn encode(&self) -> [u8; DATAGRAM_LEN] {
        let mut out = [0u8; DATAGRAM_LEN];
        out[0..4].copy_from_slice(&MAGIC);
        out[4..6].copy_from_slice(&VERSION.to_le_bytes());
        for (k, v) in self.words().iter().enumerate() {
            out[8 + 8 * k..16 + 8 * k].copy_from_slice(&v.to_le_bytes());
        }
        out
    }

    /// The eight numbers in the datagram's order: stamp, x, y, z, qw, qx, qy, qz.
    pub fn words(&self) -> [f64; 8] {
        let (p, q) = (self.position, self.orientation);
        [self.stamp, p[0], p[1], p[2], q[0], q[1], q[2], q[3]]
    }

    /// From the eight numbers of [`Self::words`].
    pub fn from_words(w: [f64; 8]) -> Self {
        Self {
            stamp: w[0],
            position: [w[1], w[2], w[3]],
            orientation: [w[4], w[5], w[6], w[7]],
        }
    }
}

/// What the parser accepts besides the layout.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DatagramLimits {
    /// How far a stamp may lie ahead of the receiver's clock (clock offset between the hosts) \[s\].
    /// Default 0.05.
    pub future: f64,
    /// How far a stamp may lie behind the receiver's clock \[s\]. Default 1 (the tracker's own timeout,
    /// 0.1 s by default, judges freshness; this bound only refuses what cannot be a live capture).
    pub max_age: f64,
    /// The largest distance of a head from the world origin \[m\]. Default 100.
    pub max_position: f64,
    /// How far the quaternion's norm may be from 1. Default 0.01 (the tracker renormalises).
    pub norm_tolerance: f64,
}

impl Default for DatagramLimits {
    fn default() -> Self {
        Self {
            future: 0.05,
            max_age: 1.0,
            max_position: 100.0,
            norm_tolerance: 0.01,
        }
    }
}

impl DatagramLimits {
    /// Checks that every bound is finite and > 0 (`norm_tolerance` also < 1).
    pub fn validate(&self) -> Result<(), SettingsError> {
        require_positive("future", self.future)?;
        require_positive("max_age", self.max_age)?;
        require_positive("max_position", self.max_position)?;
        require_positive("norm_tolerance", self.norm_tolerance)?;
        if self.norm_tolerance >= 1.0 {
            return Err(SettingsError::NotPositive {
                name: "1 - norm_tolerance",
                value: 1.0 - self.norm_tolerance,
            });
        }
        Ok(())
    }
}

/// Why a datagram was refused. Every variant is `Copy`: refusing allocates nothing.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum DatagramError {
    /// Not [`DATAGRAM_LEN`] bytes.
    #[error("a head datagram is {DATAGRAM_LEN} bytes, this one is {len}")]
    Size {
        /// The datagram's length.
        len: usize,
    },
    /// Bytes 0..4 are not [`MAGIC`].
    #[error("bytes 0..4 are {found:?}, expected the magic `TKHD`")]
    Magic {
        /// The bytes found.
        found: [u8; 4],
    },
    /// Another layout version.
    #[error("layout version {found}, expected {VERSION}")]
    Version {
        /// The version found.
        found: u16,
    },
    /// Bytes 6..8 are not zero.
    #[error("the reserved bytes 6..8 are {found}, expected 0")]
    Reserved {
        /// The value found.
        found: u16,
    },
    /// A field is NaN or ±∞.
    #[error("field `{field}` is {value}, expected a finite number")]
    NonFinite {
        /// The field's name ([`FIELDS`]).
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// The position is implausibly far.
    #[error("the head lies {distance} m from the origin, at most {limit} m expected")]
    Position {
        /// |x_U| \[m\].
        distance: f64,
        /// [`DatagramLimits::max_position`].
        limit: f64,
    },
    /// The quaternion is not of norm 1.
    #[error("the orientation's norm is {norm}, expected 1 ± {tolerance}")]
    Orientation {
        /// Its norm.
        norm: f64,
        /// [`DatagramLimits::norm_tolerance`].
        tolerance: f64,
    },
    /// The stamp lies ahead of the receiver's clock.
    #[error("the stamp lies {ahead} s ahead of this host's clock, at most {limit} s expected")]
    Future {
        /// Stamp − receiver's time \[s\].
        ahead: f64,
        /// [`DatagramLimits::future`].
        limit: f64,
    },
    /// The stamp is too old to be a live capture.
    #[error("the stamp is {age} s old, at most {limit} s expected")]
    TooOld {
        /// Receiver's time − stamp \[s\].
        age: f64,
        /// [`DatagramLimits::max_age`].
        limit: f64,
    },
}

impl DatagramError {
    /// The refusal's class as an index into [`DatagramError::CLASSES`] (for counters).
    pub fn class(&self) -> usize {
        match self {
            Self::Size { .. } => 0,
            Self::Magic { .. } => 1,
            Self::Version { .. } => 2,
            Self::Reserved { .. } => 3,
            Self::NonFinite { .. } => 4,
            Self::Position { .. } => 5,
            Self::Orientation { .. } => 6,
            Self::Future { .. } => 7,
            Self::TooOld { .. } => 8,
        }
    }

    /// The names of the refusal classes.
    pub const CLASSES: [&'static str; 9] = [
        "size",
        "magic",
        "version",
        "reserved",
        "non-finite",
        "position",
        "orientation",
        "future",
        "too-old",
    ];
}

fn f64_at(bytes: &[u8], at: usize) -> f64 {
    let mut b = [0u8; 8];
    b.copy_from_slice(&bytes[at..at + 8]);
    f64::from_le_bytes(b)
}

/// Reads and checks a datagram received when the receiver's clock read `now` (s since the Unix epoch).
/// A `now` that is not finite refuses every stamp (as too old).
pub fn parse(
    bytes: &[u8],
    now: f64,
    limits: &DatagramLimits,
) -> Result<HeadDatagram, DatagramError> {
    if bytes.len() != DATAGRAM_LEN {
        return Err(DatagramError::Size { len: bytes.len() });
    }
    let magic = [bytes[0], bytes[1], bytes[2], bytes[3]];
    if magic != MAGIC {
        return Err(DatagramError::Magic { found: magic });
    }
    let version = u16::from_le_bytes([bytes[4], bytes[5]]);
    if version != VERSION {
        return Err(DatagramError::Version { found: version });
    }
    let reserved = u16::from_le_bytes([bytes[6], bytes[7]]);
    if reserved != 0 {
        return Err(DatagramError::Reserved { found: reserved });
    }
    let mut words = [0.0; 8];
    for (k, w) in words.iter_mut().enumerate() {
        *w = f64_at(bytes, 8 + 8 * k);
        if !w.is_finite() {
            return Err(DatagramError::NonFinite {
                field: FIELDS[k],
                value: *w,
            });
        }
    }
    let d = HeadDatagram::from_words(words);
    // Scaled norms: finite components up to f64::MAX do not overflow in the squares (the norm itself
    // may be +inf, which is refused). Every value compared below is a number, not NaN.
    let distance = scaled_norm(&d.position);
    if distance > limits.max_position {
        return Err(DatagramError::Position {
            distance,
            limit: limits.max_position,
        });
    }
    let norm = scaled_norm(&d.orientation);
    if (norm - 1.0).abs() > limits.norm_tolerance {
        return Err(DatagramError::Orientation {
            norm,
            tolerance: limits.norm_tolerance,
        });
    }
    if !now.is_finite() {
        return Err(DatagramError::TooOld {
            age: f64::NAN,
            limit: limits.max_age,
        });
    }
    let ahead = d.stamp - now;
    if ahead > limits.future {
        return Err(DatagramError::Future {
            ahead,
            limit: limits.future,
        });
    }
    if -ahead > limits.max_age {
        return Err(DatagramError::TooOld {
            age: -ahead,
            limit: limits.max_age,
        });
    }
    Ok(d)
}

/// |v| of finite components, without overflow: scaled by the largest magnitude first.
fn scaled_norm(v: &[f64]) -> f64 {
    let scale = v.iter().fold(0.0f64, |m, c| m.max(c.abs()));
    if scale == 0.0 {
        return 0.0;
    }
    scale * v.iter().map(|c| (c / scale).powi(2)).sum::<f64>().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    const NOW: f64 = 1.8e9;

    fn good() -> HeadDatagram {
        HeadDatagram {
            stamp: NOW - 0.02,
            position: [0.9, 0.6, 1.1],
            orientation: [0.0, 0.0, 0.0, 1.0],
        }
    }

    #[test]
    fn round_trip_is_exact() {
        let d = good();
        let bytes = d.encode();
        assert_eq!(&bytes[0..4], b"TKHD");
        assert_eq!(&bytes[4..8], &[1, 0, 0, 0]);
        assert_eq!(bytes[8..16], (NOW - 0.02).to_le_bytes());
        assert_eq!(parse(&bytes, NOW, &DatagramLimits::default()), Ok(d));
    }

    #[test]
    fn refuses_each_fault_by_name() {
        let limits = DatagramLimits::default();
        let bytes = good().encode();
        let class = |b: &[u8], now: f64| parse(b, now, &limits).unwrap_err().class();
        assert_eq!(class(&bytes[..71], NOW), 0);
        let mut long = bytes.to_vec();
        long.push(0);
        assert_eq!(class(&long, NOW), 0);
        let mut b = bytes;
        b[0] = b'X';
        assert_eq!(class(&b, NOW), 1);
        let mut b = bytes;
        b[4] = 2;
        assert_eq!(
            parse(&b, NOW, &limits),
            Err(DatagramError::Version { found: 2 })
        );
        let mut b = bytes;
        b[7] = 1;
        assert_eq!(class(&b, NOW), 3);
        let mut d = good();
        d.position[1] = f64::NAN;
        let e = parse(&d.encode(), NOW, &limits).unwrap_err();
        assert!(e.to_string().contains("field `y` is NaN"), "{e}");
        let mut d = good();
        d.position = [f64::MAX, f64::MAX, 0.0];
        assert_eq!(class(&d.encode(), NOW), 5);
        let mut d = good();
        d.orientation = [0.0; 4];
        assert_eq!(class(&d.encode(), NOW), 6);
        d.orientation = [1.02, 0.0, 0.0, 0.0];
        assert_eq!(class(&d.encode(), NOW), 6);
        // Stamps: 0.05 s ahead is accepted, more is not; 1 s old is accepted, more is not.
        let mut d = good();
        d.stamp = NOW + 0.049;
        assert!(parse(&d.encode(), NOW, &limits).is_ok());
        d.stamp = NOW + 0.06;
        assert_eq!(class(&d.encode(), NOW), 7);
        d.stamp = NOW - 0.99;
        assert!(parse(&d.encode(), NOW, &limits).is_ok());
        d.stamp = NOW - 1.01;
        assert_eq!(class(&d.encode(), NOW), 8);
        assert_eq!(class(&good().encode(), f64::NAN), 8);
    }

    #[test]
    fn limits_are_checked() {
        assert!(DatagramLimits::default().validate().is_ok());
        for bad in [0.0, -1.0, f64::NAN] {
            let l = DatagramLimits {
                max_age: bad,
                ..Default::default()
            };
            assert!(l.validate().is_err());
        }
        let l = DatagramLimits {
            norm_tolerance: 1.0,
            ..Default::default()
        };
        assert!(l.validate().is_err());
    }
}

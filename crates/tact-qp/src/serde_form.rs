//! How tact-qp's types are written with serde (feature `serde`). [`crate::QpProblem`],
//! [`crate::CycleInput`] and their parts ([`crate::BarrierParams`], [`crate::PostureGains`],
//! [`crate::TaskInput`], [`crate::SafetyInput`], [`crate::BarrierInput`],
//! [`crate::PostureInput`]) derive `Serialize` and `Deserialize` field by field, under their Rust
//! names (a problem also holds its dimensions `n` and `task_dim`), with
//!
//! * a vector as the sequence of its entries: `[0.1, -0.2]` ([`vector`]);
//! * a matrix as the sequence of its rows: `[[2.0, 0.1], [0.1, 1.0]]` ([`matrix`]; every row as
//!   long as the first; `[]` is the empty matrix and reads back as 0 × 0);
//! * a number as itself when finite, else as the string `"inf"`, `"-inf"` or `"nan"` ([`number`]):
//!   absent limits are ±∞, which JSON has no number for (serde_json writes them as `null`, which
//!   does not read back).
//!
//! Reading needs a self-describing format (JSON, for one), since a number may be a string.
//! Finite numbers are written as the serializer writes an `f64`; serde_json's shortest form reads
//! back to the same `f64` (with its `float_roundtrip` feature, bit for bit). nalgebra's own
//! `serde-serialize` feature is not used: it writes a matrix as `[[column-major entries], nrows,
//! ncols]` and ±∞ as `null`.
//!
//! A deserialized [`crate::QpProblem`] is checked like any other by [`crate::QpController::new`]
//! (a limit whose length is not `n` is [`crate::BuildError::BadProblem`]); a deserialized
//! [`crate::CycleInput`] of the wrong shape makes its cycle fall back, as any other
//! ([`crate::CycleInput::has_shape`] tells beforehand).
//!
//! ```
//! use tact_qp::{CycleInput, QpProblem};
//! let mut problem = QpProblem::new(2, 3);
//! problem.tau_max[0] = 20.0;
//! let text = serde_json::to_string(&problem).unwrap();
//! assert!(text.starts_with(r#"{"n":2,"task_dim":3,"barrier_points":0,"dt":0.001,"tau_min":["-inf","-inf"],"tau_max":[20.0,"inf"]"#));
//! assert_eq!(serde_json::from_str::<QpProblem>(&text).unwrap(), problem);
//!
//! let mut input = CycleInput::new(2, 3);
//! input.mass[(0, 1)] = 0.1;
//! let text = serde_json::to_string(&input).unwrap();
//! assert!(text.starts_with(r#"{"mass":[[1.0,0.1],[0.0,1.0]],"bias":[0.0,0.0]"#));
//! assert_eq!(serde_json::from_str::<CycleInput>(&text).unwrap(), input);
//! ```
//!
//! The modules are the `#[serde(with = ...)]` helpers of those fields, public so that other
//! records can store their vectors and matrices the same way:
//!
//! ```
//! #[derive(serde::Serialize, serde::Deserialize)]
//! struct State {
//!     #[serde(with = "tact_qp::serde_form::vector")]
//!     q: nalgebra::DVector<f64>,
//! }
//! let s = State { q: nalgebra::DVector::from_column_slice(&[0.5, f64::INFINITY]) };
//! assert_eq!(serde_json::to_string(&s).unwrap(), r#"{"q":[0.5,"inf"]}"#);
//! ```
use std::fmt;

use nalgebra::{DMatrix, DVector};
use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::ser::{Serialize, Serializer};

/// One number: itself when finite, else `"inf"`, `"-inf"` or `"nan"`.
struct Num(f64);

impl Serialize for Num {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let v = self.0;
        if v.is_finite() {
            s.serialize_f64(v)
        } else if v == f64::INFINITY {
            s.serialize_str("inf")
        } else if v == f64::NEG_INFINITY {
            s.serialize_str("-inf")
        } else {
            s.serialize_str("nan")
        }
    }
}

struct NumVisitor;

impl Visitor<'_> for NumVisitor {
    type Value = f64;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(r#"a number, "inf", "-inf" or "nan""#)
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<f64, E> {
        Ok(v)
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<f64, E> {
        Ok(v as f64)
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<f64, E> {
        Ok(v as f64)
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<f64, E> {
        match v {
            "inf" => Ok(f64::INFINITY),
            "-inf" => Ok(f64::NEG_INFINITY),
            "nan" => Ok(f64::NAN),
            _ => Err(E::invalid_value(de::Unexpected::Str(v), &self)),
        }
    }
}

/// Reads one [`Num`].
struct NumIn(f64);

impl<'de> serde::Deserialize<'de> for NumIn {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(NumVisitor).map(NumIn)
    }
}

/// A sequence of numbers.
struct Numbers(Vec<f64>);

impl<'de> serde::Deserialize<'de> for Numbers {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Vec<f64>;

            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(r#"a sequence of numbers ("inf", "-inf" or "nan" where not finite)"#)
            }

            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<f64>, A::Error> {
                let mut out = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(4096));
                while let Some(NumIn(v)) = seq.next_element()? {
                    out.push(v);
                }
                Ok(out)
            }
        }
        d.deserialize_seq(V).map(Numbers)
    }
}

/// Row `.1` of the matrix `.0`, as a sequence of numbers.
struct Row<'a>(&'a DMatrix<f64>, usize);

impl Serialize for Row<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.0.row(self.1).iter().map(|&v| Num(v)))
    }
}

/// A number `f64`: itself when finite, else `"inf"`, `"-inf"` or `"nan"`. Reads JSON integers too.
pub mod number {
    use super::*;

    /// Writes `v`.
    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        Num(*v).serialize(s)
    }

    /// Reads a number.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        d.deserialize_any(NumVisitor)
    }
}

/// A `DVector<f64>` as the sequence of its entries, each a [`number`](mod@number).
pub mod vector {
    use super::*;

    /// Writes `v`.
    pub fn serialize<S: Serializer>(v: &DVector<f64>, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(v.iter().map(|&x| Num(x)))
    }

    /// Reads a vector.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<DVector<f64>, D::Error> {
        let Numbers(v) = serde::Deserialize::deserialize(d)?;
        Ok(DVector::from_vec(v))
    }
}

/// A `DMatrix<f64>` as the sequence of its rows, each a sequence of
/// [`number`](mod@number)s; every row as long as the first (`[]`: 0 × 0).
pub mod matrix {
    use super::*;

    /// Writes `m`.
    pub fn serialize<S: Serializer>(m: &DMatrix<f64>, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq((0..m.nrows()).map(|i| Row(m, i)))
    }

    /// Reads a matrix.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<DMatrix<f64>, D::Error> {
        let rows: Vec<Numbers> = serde::Deserialize::deserialize(d)?;
        let ncols = rows.first().map_or(0, |r| r.0.len());
        if let Some((i, r)) = rows.iter().enumerate().find(|(_, r)| r.0.len() != ncols) {
            return Err(de::Error::custom(format!(
                "matrix row {i} has {} entries, row 0 has {ncols}",
                r.0.len()
            )));
        }
        Ok(DMatrix::from_row_iterator(
            rows.len(),
            ncols,
            rows.iter().flat_map(|r| r.0.iter().copied()),
        ))
    }
}

#[cfg(test)]
mod tests {
    use crate::{BuildError, CycleInput, QpController, QpProblem, QpSettings};

    #[test]
    fn problem_and_input_round_trip_bit_for_bit() {
        let mut inp = CycleInput::new(3, 6);
        for i in 0..3 {
            inp.q[i] = 0.1 * (i as f64 + 1.0) / 3.0;
            inp.mass[(i, i)] = 1.0 / 7.0 + i as f64;
            inp.mass[(0, i)] += 1e-300 * i as f64;
            inp.task.jacobian[(5, i)] = std::f64::consts::PI * i as f64;
        }
        inp.task.weight[(2, 4)] = -1.0 / 3.0;
        inp.safety.activity = 0.7;
        inp.barrier.enabled = true;
        inp.barrier.distance = f64::INFINITY;
        let input_text = serde_json::to_string(&inp).unwrap();
        let back: CycleInput = serde_json::from_str(&input_text).unwrap();
        assert_eq!(back, inp);
        assert!(back.has_shape(3, 6));
        assert!(input_text.contains(r#""distance":"inf""#), "{input_text}");

        let mut p = QpProblem::new(3, 6);
        p.dt = 1.0 / 3.0 * 1e-2;
        p.tau_max[1] = 12.345_678_901_234_567;
        p.tau_rate_max[2] = 1e3 / 7.0;
        p.posture.damping[0] = 0.1;
        p.barrier.k0 = 99.0;
        let text = serde_json::to_string(&p).unwrap();
        let back: QpProblem = serde_json::from_str(&text).unwrap();
        assert_eq!(back, p);
        assert_eq!((back.n(), back.task_dim()), (3, 6));
        assert_eq!(back.tau_min[0], f64::NEG_INFINITY);

        // NaN reads back as NaN, integers as numbers.
        let v = super::vector::deserialize(serde_json::json!(["nan", 2, -1.5])).unwrap();
        assert!(v[0].is_nan() && v[1] == 2.0 && v[2] == -1.5);
        // A limit of the wrong length reads, and the controller refuses it.
        let short = text.replacen(r#""tau_min":["-inf","#, r#""tau_min":["#, 1);
        let short: QpProblem = serde_json::from_str(&short).unwrap();
        assert_eq!(
            QpController::new(short, QpSettings::default()).err(),
            Some(BuildError::BadProblem("tau_min"))
        );
        // A ragged matrix or a word is an error that says so.
        fn error<T: serde::de::DeserializeOwned + std::fmt::Debug>(text: &str) -> String {
            serde_json::from_str::<T>(text).unwrap_err().to_string()
        }
        let ragged = input_text.replacen(r#""mass":[["#, r#""mass":[[0.0,"#, 1);
        let e = error::<CycleInput>(&ragged);
        assert!(e.contains("matrix row 1 has 3 entries, row 0 has 4"), "{e}");
        let e = error::<QpProblem>(&text.replacen(r#""-inf""#, r#""big""#, 1));
        assert!(
            e.contains(r#"expected a number, "inf", "-inf" or "nan""#),
            "{e}"
        );
    }
}

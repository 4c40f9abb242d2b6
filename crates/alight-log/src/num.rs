//! Numbers in JSON that read back to exactly the same `f64`.
//!
//! A finite value is a JSON number in the shortest form that round-trips (serde_json with its
//! `float_roundtrip` feature reads it back bit for bit). JSON has no non-finite numbers, so those
//! are the strings `"NaN"`, `"Infinity"` and `"-Infinity"` (the schemas' `number` type allows
//! them); a NaN's payload and sign are not kept.

use serde::de::{self, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;

/// An `f64` written as a JSON number, or as a string when it is not finite (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct F(pub f64);

impl From<f64> for F {
    fn from(v: f64) -> Self {
        F(v)
    }
}

impl From<F> for f64 {
    fn from(v: F) -> Self {
        v.0
    }
}

impl Serialize for F {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let v = self.0;
        if v.is_finite() {
            s.serialize_f64(v)
        } else if v.is_nan() {
            s.serialize_str("NaN")
        } else if v > 0.0 {
            s.serialize_str("Infinity")
        } else {
            s.serialize_str("-Infinity")
        }
    }
}

struct FVisitor;

impl Visitor<'_> for FVisitor {
    type Value = F;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a number, or \"NaN\", \"Infinity\" or \"-Infinity\"")
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<F, E> {
        Ok(F(v))
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<F, E> {
        Ok(F(v as f64))
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<F, E> {
        Ok(F(v as f64))
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<F, E> {
        match v {
            "NaN" => Ok(F(f64::NAN)),
            "Infinity" => Ok(F(f64::INFINITY)),
            "-Infinity" => Ok(F(f64::NEG_INFINITY)),
            other => Err(E::invalid_value(de::Unexpected::Str(other), &self)),
        }
    }
}

impl<'de> Deserialize<'de> for F {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<F, D::Error> {
        d.deserialize_any(FVisitor)
    }
}

/// Whether two values are the same bit for bit (any two NaNs count as the same: the log does not
/// keep a NaN's payload).
pub fn same_bits(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_value_reads_back_bit_for_bit() {
        let values = [
            0.0,
            -0.0,
            0.1,
            1.0 / 3.0,
            3.5817e-23,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            -f64::MAX,
            std::f64::consts::FRAC_PI_2,
            123_456_789.123_456_78,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for v in values {
            let text = serde_json::to_string(&F(v)).expect("serialises");
            let back: F = serde_json::from_str(&text).expect("parses");
            assert!(same_bits(v, back.0), "{v:e} → {text} → {:e}", back.0);
        }
        let nan: F = serde_json::from_str(&serde_json::to_string(&F(f64::NAN)).expect("ser"))
            .expect("parses");
        assert!(nan.0.is_nan());
        assert_eq!(
            serde_json::to_string(&F(f64::NEG_INFINITY)).ok().as_deref(),
            Some("\"-Infinity\"")
        );
    }

    #[test]
    fn many_pseudo_random_values_round_trip() {
        // A fixed xorshift sequence of bit patterns: every finite one must come back exactly.
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        for _ in 0..20_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let v = f64::from_bits(x);
            if !v.is_finite() {
                continue;
            }
            let text = serde_json::to_string(&F(v)).expect("serialises");
            let back: F = serde_json::from_str(&text).expect("parses");
            assert_eq!(v.to_bits(), back.0.to_bits(), "{text}");
        }
    }

    #[test]
    fn other_strings_are_refused() {
        assert!(serde_json::from_str::<F>("\"nan\"").is_err());
        assert!(serde_json::from_str::<F>("null").is_err());
    }
}

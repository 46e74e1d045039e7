//! Quantities with units in scene files.
//!
//! Every dimensional field is SI. A field may be written as a plain number (read as SI) or as a
//! string with a unit, "4 mm", "1.5 m/s", "30 deg"; a unit of the wrong dimension is an error that
//! names the units allowed. Values are stored and written back (scene.toml of a run) in SI.

use serde::de::{self, Deserializer, Visitor};
use serde::{Deserialize, Serialize, Serializer};
use std::fmt;
use std::marker::PhantomData;

pub trait Dimension {
    /// What the quantity is, for messages ("a length").
    const WHAT: &'static str;
    /// Accepted units and their factor to SI; the first is the SI unit.
    const UNITS: &'static [(&'static str, f64)];
}

macro_rules! dimension {
    ($name:ident, $what:expr, [$(($u:expr, $f:expr)),+ $(,)?]) => {
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct $name;
        impl Dimension for $name {
            const WHAT: &'static str = $what;
            const UNITS: &'static [(&'static str, f64)] = &[$(($u, $f)),+];
        }
    };
}

dimension!(
    LengthDim,
    "a length",
    [("m", 1.0), ("cm", 0.01), ("mm", 1e-3), ("um", 1e-6)]
);
dimension!(TimeDim, "a time", [("s", 1.0), ("ms", 1e-3), ("min", 60.0)]);
dimension!(
    SpeedDim,
    "a speed",
    [
        ("m/s", 1.0),
        ("cm/s", 0.01),
        ("mm/s", 1e-3),
        ("km/h", 1.0 / 3.6)
    ]
);
dimension!(
    DensityDim,
    "a density",
    [
        ("kg/m^3", 1.0),
        ("kg/m3", 1.0),
        ("g/cm^3", 1000.0),
        ("g/cm3", 1000.0),
        ("g/L", 1.0)
    ]
);
dimension!(
    KinViscosityDim,
    "a kinematic viscosity",
    [
        ("m^2/s", 1.0),
        ("m2/s", 1.0),
        ("mm^2/s", 1e-6),
        ("cSt", 1e-6),
        ("St", 1e-4)
    ]
);
dimension!(
    DiffusivityDim,
    "a diffusivity",
    [
        ("m^2/s", 1.0),
        ("m2/s", 1.0),
        ("cm^2/s", 1e-4),
        ("mm^2/s", 1e-6)
    ]
);
dimension!(
    AngleDim,
    "an angle",
    [("rad", 1.0), ("deg", std::f64::consts::PI / 180.0)]
);
dimension!(
    FrequencyDim,
    "a frequency",
    [("1/s", 1.0), ("Hz", 1.0), ("1/min", 1.0 / 60.0)]
);
dimension!(
    DynViscosityDim,
    "a dynamic viscosity",
    [
        ("Pa s", 1.0),
        ("Pa*s", 1.0),
        ("mPa s", 1e-3),
        ("mPa*s", 1e-3),
        ("cP", 1e-3),
        ("P", 0.1)
    ]
);
dimension!(
    StiffnessDim,
    "a stiffness or surface tension",
    [("N/m", 1.0), ("mN/m", 1e-3)]
);
dimension!(
    ForceDim,
    "a force",
    [("N", 1.0), ("mN", 1e-3), ("uN", 1e-6)]
);
dimension!(
    AreaDensityDim,
    "a number per area",
    [
        ("1/m^2", 1.0),
        ("1/m2", 1.0),
        ("1/cm^2", 1e4),
        ("1/cm2", 1e4),
        ("1/mm^2", 1e6),
        ("1/mm2", 1e6)
    ]
);

/// A value of dimension `D`, in SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Q<D: Dimension>(pub f64, PhantomData<D>);

impl<D: Dimension> Q<D> {
    pub const fn new(si: f64) -> Self {
        Q(si, PhantomData)
    }
    pub fn si(&self) -> f64 {
        self.0
    }
}

pub type Length = Q<LengthDim>;
pub type Time = Q<TimeDim>;
pub type Speed = Q<SpeedDim>;
pub type Density = Q<DensityDim>;
pub type KinViscosity = Q<KinViscosityDim>;
pub type Angle = Q<AngleDim>;
pub type Diffusivity = Q<DiffusivityDim>;
pub type Frequency = Q<FrequencyDim>;
pub type DynViscosity = Q<DynViscosityDim>;
pub type Stiffness = Q<StiffnessDim>;
pub type Force = Q<ForceDim>;
pub type AreaDensity = Q<AreaDensityDim>;

/// Parses "<number> <unit>" for dimension `D`.
pub fn parse_quantity<D: Dimension>(s: &str) -> Result<f64, String> {
    let t = s.trim();
    let split = t
        .char_indices()
        .find(|(_, c)| !(c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e' | 'E')))
        .map(|(i, _)| i)
        .unwrap_or(t.len());
    // "e" may start a unit ("5 e" is not a unit we know); re-split on whitespace when present.
    let (num, unit) = match t.split_once(char::is_whitespace) {
        Some((a, b)) => (a.trim(), b.trim()),
        None => (&t[..split], t[split..].trim()),
    };
    let value: f64 = num.parse().map_err(|_| {
        format!(
            "'{s}' is not a number followed by a unit (e.g. '{}')",
            example::<D>()
        )
    })?;
    if unit.is_empty() {
        return Ok(value);
    }
    for (u, f) in D::UNITS {
        if *u == unit {
            return Ok(value * f);
        }
    }
    let allowed: Vec<&str> = D::UNITS.iter().map(|(u, _)| *u).collect();
    Err(format!(
        "'{s}': unit '{unit}' is not {}; use one of {}",
        D::WHAT,
        allowed.join(", ")
    ))
}

fn example<D: Dimension>() -> String {
    format!("1.5 {}", D::UNITS[0].0)
}

impl<'de, D: Dimension> Deserialize<'de> for Q<D> {
    fn deserialize<De: Deserializer<'de>>(d: De) -> Result<Self, De::Error> {
        struct V<D>(PhantomData<D>);
        impl<D: Dimension> Visitor<'_> for V<D> {
            type Value = Q<D>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                write!(
                    f,
                    "{} in {} (a number), or a string with a unit such as '{}'",
                    D::WHAT,
                    D::UNITS[0].0,
                    example::<D>()
                )
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Q<D>, E> {
                Ok(Q::new(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Q<D>, E> {
                Ok(Q::new(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Q<D>, E> {
                Ok(Q::new(v as f64))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Q<D>, E> {
                parse_quantity::<D>(v).map(Q::new).map_err(E::custom)
            }
        }
        d.deserialize_any(V(PhantomData))
    }
}

impl<D: Dimension> Serialize for Q<D> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_f64(self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_units() {
        assert_eq!(parse_quantity::<LengthDim>("4 mm").unwrap(), 0.004);
        assert_eq!(parse_quantity::<LengthDim>("4mm").unwrap(), 0.004);
        assert!((parse_quantity::<SpeedDim>("36 km/h").unwrap() - 10.0).abs() < 1e-12);
        assert!(
            (parse_quantity::<AngleDim>("180 deg").unwrap() - std::f64::consts::PI).abs() < 1e-12
        );
        let e = parse_quantity::<LengthDim>("2 kg").unwrap_err();
        assert!(e.contains("not a length") && e.contains("mm"), "{e}");
        assert!(parse_quantity::<LengthDim>("abc").is_err());
    }
}

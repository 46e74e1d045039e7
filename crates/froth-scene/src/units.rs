//! Quantities with units in scene files.
//!
//! Every dimensional field is SI. A field may be written as a plain number (read as SI) or as a
//! string with a unit, "4 mm", "1.5 m/s", "30 deg"; a unit of the wrong dimension is an error that
//! names the units allowed. Values are stored and written back (scene.toml of a run) in SI.
//!
//! Conversion is exact where the unit's factor is a power of ten: "10 um" is read as the decimal
//! number 10e-6 and rounded once, to the double nearest 1e-5, instead of 10 times the double
//! nearest 1e-6 (which is 0.000009999999999999999 and would fail a minimum of 1e-5 m). Other
//! factors (60 s per min, 3600 s per h) are applied after that, as one more correctly rounded
//! operation each.

use std::fmt;
use std::marker::PhantomData;

/// A unit's factor to SI: 10^`pow10` · `mul` / `div`. The power of ten is applied to the decimal
/// text of the number, so it rounds once; `mul` and `div` (1 when unused) round once more each.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Factor {
    pub pow10: i32,
    pub mul: f64,
    pub div: f64,
}

/// A power of ten.
pub const fn dec(pow10: i32) -> Factor {
    Factor {
        pow10,
        mul: 1.0,
        div: 1.0,
    }
}

/// 10^`pow10` · `mul` / `div`.
pub const fn ratio(pow10: i32, mul: f64, div: f64) -> Factor {
    Factor { pow10, mul, div }
}

pub trait Dimension {
    /// What the quantity is, for messages ("a length").
    const WHAT: &'static str;
    /// The dimension's name in the docs' units table ("length").
    const NAME: &'static str;
    /// Accepted units and their factor to SI; the first is the SI unit.
    const UNITS: &'static [(&'static str, Factor)];
}

macro_rules! dimension {
    ($name:ident, $doc:literal, $what:literal, [$(($u:literal, $f:expr)),+ $(,)?]) => {
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct $name;
        impl Dimension for $name {
            const WHAT: &'static str = $what;
            const NAME: &'static str = $doc;
            const UNITS: &'static [(&'static str, Factor)] = &[$(($u, $f)),+];
        }
    };
}

dimension!(
    LengthDim,
    "length",
    "a length",
    [
        ("m", dec(0)),
        ("cm", dec(-2)),
        ("mm", dec(-3)),
        ("um", dec(-6))
    ]
);
dimension!(
    TimeDim,
    "time",
    "a time",
    [
        ("s", dec(0)),
        ("ms", dec(-3)),
        ("us", dec(-6)),
        ("min", ratio(0, 60.0, 1.0))
    ]
);
dimension!(
    SpeedDim,
    "speed",
    "a speed",
    [
        ("m/s", dec(0)),
        ("cm/s", dec(-2)),
        ("mm/s", dec(-3)),
        ("km/h", ratio(3, 1.0, 3600.0))
    ]
);
dimension!(
    DensityDim,
    "density",
    "a density",
    [
        ("kg/m^3", dec(0)),
        ("kg/m3", dec(0)),
        ("g/cm^3", dec(3)),
        ("g/cm3", dec(3)),
        ("g/L", dec(0))
    ]
);
dimension!(
    KinViscosityDim,
    "kinematic viscosity",
    "a kinematic viscosity",
    [
        ("m^2/s", dec(0)),
        ("m2/s", dec(0)),
        ("mm^2/s", dec(-6)),
        ("cSt", dec(-6)),
        ("St", dec(-4))
    ]
);
dimension!(
    DiffusivityDim,
    "diffusivity",
    "a diffusivity",
    [
        ("m^2/s", dec(0)),
        ("m2/s", dec(0)),
        ("cm^2/s", dec(-4)),
        ("mm^2/s", dec(-6))
    ]
);
dimension!(
    AngleDim,
    "angle",
    "an angle",
    [
        ("rad", dec(0)),
        ("deg", ratio(0, std::f64::consts::PI, 180.0))
    ]
);
dimension!(
    FrequencyDim,
    "frequency",
    "a frequency",
    [
        ("1/s", dec(0)),
        ("Hz", dec(0)),
        ("1/min", ratio(0, 1.0, 60.0))
    ]
);
dimension!(
    DynViscosityDim,
    "dynamic viscosity",
    "a dynamic viscosity",
    [
        ("Pa s", dec(0)),
        ("Pa*s", dec(0)),
        ("mPa s", dec(-3)),
        ("mPa*s", dec(-3)),
        ("cP", dec(-3)),
        ("P", dec(-1))
    ]
);
dimension!(
    StiffnessDim,
    "stiffness, surface tension",
    "a stiffness or surface tension",
    [("N/m", dec(0)), ("mN/m", dec(-3))]
);
dimension!(
    ForceDim,
    "force",
    "a force",
    [("N", dec(0)), ("mN", dec(-3)), ("uN", dec(-6))]
);
dimension!(
    AreaDensityDim,
    "number per area",
    "a number per area",
    [
        ("1/m^2", dec(0)),
        ("1/m2", dec(0)),
        ("1/cm^2", dec(4)),
        ("1/cm2", dec(4)),
        ("1/mm^2", dec(6)),
        ("1/mm2", dec(6))
    ]
);

/// A value of dimension `D`, in SI.
pub struct Q<D: Dimension>(pub f64, PhantomData<D>);

// By hand: derived impls would require `D` itself to be Clone, PartialEq, ...
impl<D: Dimension> Clone for Q<D> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<D: Dimension> Copy for Q<D> {}
impl<D: Dimension> PartialEq for Q<D> {
    fn eq(&self, other: &Self) -> bool {
        self.0 == other.0
    }
}
impl<D: Dimension> fmt::Debug for Q<D> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {}", self.0, D::UNITS[0].0)
    }
}
impl<D: Dimension> Default for Q<D> {
    fn default() -> Self {
        Q::new(0.0)
    }
}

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

/// The length of the longest prefix of `t` that is a decimal number: an optional sign, digits
/// with at most one point (at least one digit), and an optional exponent `e[+-]digits`.
fn number_prefix(t: &str) -> usize {
    let b = t.as_bytes();
    let mut i = 0;
    if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
        i += 1;
    }
    let mut digits = 0;
    while i < b.len() && b[i].is_ascii_digit() {
        i += 1;
        digits += 1;
    }
    if i < b.len() && b[i] == b'.' {
        i += 1;
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
            digits += 1;
        }
    }
    if digits == 0 {
        return 0;
    }
    if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
        let mut j = i + 1;
        if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
            j += 1;
        }
        let start = j;
        while j < b.len() && b[j].is_ascii_digit() {
            j += 1;
        }
        // "5 e" or "5em": the e starts the unit, not an exponent.
        if j > start {
            i = j;
        }
    }
    i
}

/// `num` (a decimal number, see `number_prefix`) times `f`, rounding once for the power of ten.
fn convert(num: &str, f: Factor) -> f64 {
    let scaled = if f.pow10 == 0 {
        num.parse::<f64>().ok()
    } else {
        let (mantissa, exp) = match num.find(['e', 'E']) {
            Some(i) => (&num[..i], num[i + 1..].parse::<i32>().ok()),
            None => (num, Some(0)),
        };
        // An exponent beyond i32 gives 0 or infinity whatever the factor: parse it as written.
        exp.and_then(|e| e.checked_add(f.pow10))
            .and_then(|e| format!("{mantissa}e{e}").parse::<f64>().ok())
    };
    let v = scaled.unwrap_or_else(|| num.parse::<f64>().unwrap_or(f64::NAN) * 10f64.powi(f.pow10));
    let v = if f.mul != 1.0 { v * f.mul } else { v };
    if f.div != 1.0 {
        v / f.div
    } else {
        v
    }
}

/// Parses "<number> <unit>" for dimension `D` into SI. A string with no unit is SI.
pub fn parse_quantity<D: Dimension>(s: &str) -> Result<f64, String> {
    let t = s.trim();
    let n = number_prefix(t);
    let allowed = || {
        D::UNITS
            .iter()
            .map(|(u, _)| *u)
            .collect::<Vec<_>>()
            .join(", ")
    };
    if n == 0 {
        return Err(format!(
            "'{s}' is not a number followed by a unit; write {} as a number of {} or a string such as '{}' (units: {})",
            D::WHAT,
            D::UNITS[0].0,
            example::<D>(),
            allowed()
        ));
    }
    let (num, unit) = (&t[..n], t[n..].trim());
    if unit.is_empty() {
        return Ok(convert(num, dec(0)));
    }
    for (u, f) in D::UNITS {
        if *u == unit {
            return Ok(convert(num, *f));
        }
    }
    Err(format!(
        "'{s}': unit '{unit}' is not {}; use one of {}",
        D::WHAT,
        allowed()
    ))
}

pub fn example<D: Dimension>() -> String {
    format!("1.5 {}", D::UNITS[0].0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_units() {
        assert_eq!(parse_quantity::<LengthDim>("4 mm").unwrap(), 0.004);
        assert_eq!(parse_quantity::<LengthDim>("4mm").unwrap(), 0.004);
        assert_eq!(parse_quantity::<LengthDim>(" 1e-3m ").unwrap(), 0.001);
        assert_eq!(parse_quantity::<LengthDim>("0.004").unwrap(), 0.004);
        assert_eq!(parse_quantity::<SpeedDim>("36 km/h").unwrap(), 10.0);
        assert_eq!(parse_quantity::<TimeDim>("1.5 min").unwrap(), 90.0);
        assert_eq!(parse_quantity::<FrequencyDim>("30 1/min").unwrap(), 0.5);
        assert!(
            (parse_quantity::<AngleDim>("180 deg").unwrap() - std::f64::consts::PI).abs() < 1e-12
        );
        let e = parse_quantity::<LengthDim>("2 kg").unwrap_err();
        assert_eq!(
            e,
            "'2 kg': unit 'kg' is not a length; use one of m, cm, mm, um"
        );
        let e = parse_quantity::<LengthDim>("abc").unwrap_err();
        assert!(
            e.starts_with("'abc' is not a number followed by a unit"),
            "{e}"
        );
        // "5em" is 5 of the unit "em", not 5e followed by "m".
        let e = parse_quantity::<LengthDim>("5em").unwrap_err();
        assert!(e.contains("unit 'em'"), "{e}");
        // Rust parses "nan" and "inf" as numbers; a scene's unit string does not.
        assert!(parse_quantity::<LengthDim>("nan m").is_err());
        assert!(parse_quantity::<LengthDim>("inf").is_err());
    }

    /// Decimal factors are exact: the result is the double nearest the decimal value written.
    #[test]
    fn decimal_units_convert_exactly() {
        assert_eq!(parse_quantity::<LengthDim>("10 um").unwrap(), 1e-5);
        assert_eq!(parse_quantity::<StiffnessDim>("72 mN/m").unwrap(), 0.072);
        assert_eq!(parse_quantity::<LengthDim>("2.5e2 mm").unwrap(), 0.25);
        assert_eq!(parse_quantity::<AreaDensityDim>("5 1/cm^2").unwrap(), 5e4);
        assert_eq!(
            parse_quantity::<DiffusivityDim>("0.05 cm^2/s").unwrap(),
            5e-6
        );
        assert_eq!(parse_quantity::<KinViscosityDim>("3 cSt").unwrap(), 3e-6);
        assert_eq!(
            parse_quantity::<DynViscosityDim>("1.5 mPa s").unwrap(),
            1.5e-3
        );
        for k in 1..2000 {
            let s = format!("{k} um");
            assert_eq!(
                parse_quantity::<LengthDim>(&s).unwrap(),
                format!("{k}e-6").parse::<f64>().unwrap(),
                "{s}"
            );
        }
        // An exponent beyond any double still gives an answer (out of every range), no panic.
        assert_eq!(
            parse_quantity::<LengthDim>("1e99999999999 mm").unwrap(),
            f64::INFINITY
        );
        assert_eq!(
            parse_quantity::<LengthDim>("1e-99999999999 mm").unwrap(),
            0.0
        );
    }
}

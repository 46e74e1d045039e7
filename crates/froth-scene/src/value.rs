//! Reading scene values from TOML: each kind of value (number, quantity with a unit, vector,
//! name, list, table) knows how it is written, how it is read, what its limits mean and how the
//! docs describe it. Every failure is a `Problem` naming the field, the value and what is
//! allowed; no serde message reaches the user.

use crate::units::{example, parse_quantity, Dimension, Factor, Q};
use crate::Problem;

/// A number in its shortest exact form: Rust's shortest round-trip digits, as `1e-5` or `2.5e4`
/// when that is the natural way to read it, else as `0.005` or `120`.
pub fn num(v: f64) -> String {
    let a = v.abs();
    if v.is_finite() && a != 0.0 && !(1e-3..1e4).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// What a field's value may be. Ranges are on the value in its SI unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Limits {
    /// Nothing beyond the type (booleans, names, tables).
    Any,
    /// `lo <= v <= hi`, or `lo < v <= hi` when `open_lo`; always finite.
    Range { lo: f64, hi: f64, open_lo: bool },
    /// Integers in `[lo, hi]`.
    Int { lo: i64, hi: i64 },
    /// Vectors: every component finite and within `[-max, max]`.
    Each { max: f64 },
    /// Vectors: finite, of length at most `max`, and not zero when `nonzero`.
    Length { max: f64, nonzero: bool },
    /// Lists: between `min` and `max` entries.
    Count { min: usize, max: usize },
    /// Text of at most `max` characters.
    Text { max: usize },
    /// One of these names, of what (for messages: "a shipped parameter set").
    OneOf(&'static [&'static str], &'static str),
    /// A name that becomes part of a file or directory name (`out/NAME`, `render-NAME/`): at
    /// most 100 characters, no `/`, `\\` or control characters, not starting with `.` (so it
    /// cannot lead out of its directory).
    FileName,
}

/// `[lo, hi]`.
pub const fn within(lo: f64, hi: f64) -> Limits {
    Limits::Range {
        lo,
        hi,
        open_lo: false,
    }
}
/// `(lo, hi]`.
pub const fn above(lo: f64, hi: f64) -> Limits {
    Limits::Range {
        lo,
        hi,
        open_lo: true,
    }
}
/// Integers in `[lo, hi]`.
pub const fn ints(lo: i64, hi: i64) -> Limits {
    Limits::Int { lo, hi }
}
/// Finite vectors with every component in `[-max, max]`.
pub const fn each(max: f64) -> Limits {
    Limits::Each { max }
}
/// Finite vectors of length at most `max`.
pub const fn length(max: f64) -> Limits {
    Limits::Length {
        max,
        nonzero: false,
    }
}
/// Finite, non-zero vectors of length at most `max`.
pub const fn direction(max: f64) -> Limits {
    Limits::Length { max, nonzero: true }
}
/// Lists of `min` to `max` entries.
pub const fn count(min: usize, max: usize) -> Limits {
    Limits::Count { min, max }
}
/// Text of at most `max` characters.
pub const fn text(max: usize) -> Limits {
    Limits::Text { max }
}
pub const ANY: Limits = Limits::Any;
pub const FILE_NAME: Limits = Limits::FileName;

fn with_unit(s: String, unit: &str) -> String {
    if unit.is_empty() {
        s
    } else {
        format!("{s} {unit}")
    }
}

impl Limits {
    /// The docs' "allowed" column.
    pub fn describe(&self, unit: &str) -> String {
        match *self {
            Limits::Any => String::new(),
            Limits::Range { lo, hi, open_lo } => with_unit(
                format!(
                    "{}{}, {}]",
                    if open_lo { "(" } else { "[" },
                    num(lo),
                    num(hi)
                ),
                unit,
            ),
            Limits::Int { lo, hi } => format!("integer in [{lo}, {hi}]"),
            Limits::Each { max } => with_unit(format!("finite, each within ±{}", num(max)), unit),
            Limits::Length { max, nonzero } => with_unit(
                format!(
                    "finite{}, length ≤ {}",
                    if nonzero { ", not zero" } else { "" },
                    num(max)
                ),
                unit,
            ),
            Limits::Count { min, max } => match (min, max) {
                (0, m) => format!("at most {m} entries"),
                (1, m) => format!("1 to {m} entries"),
                (a, b) => format!("{a} to {b} entries"),
            },
            Limits::Text { max } => format!("at most {max} characters"),
            Limits::OneOf(names, _) => names
                .iter()
                .map(|n| format!("`\"{n}\"`"))
                .collect::<Vec<_>>()
                .join(", "),
            Limits::FileName => {
                "at most 100 characters; no `/`, `\\` or control characters; not starting with `.`"
                    .into()
            }
        }
    }

    /// Checks a number (SI).
    pub fn check_number(&self, v: f64, unit: &str) -> Result<(), String> {
        if let Limits::Range { lo, hi, open_lo } = *self {
            let ok = v.is_finite() && (if open_lo { v > lo } else { v >= lo }) && v <= hi;
            if !ok {
                let what = if v.is_finite() {
                    "is out of range"
                } else {
                    "is not a finite number"
                };
                return Err(format!(
                    "{} {what}; allowed {}",
                    with_unit(num(v), unit),
                    self.describe(unit)
                ));
            }
        }
        Ok(())
    }

    /// Checks a vector (SI).
    pub fn check_vector(&self, v: &[f64], unit: &str) -> Result<(), String> {
        let shown = with_unit(
            format!(
                "[{}]",
                v.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", ")
            ),
            unit,
        );
        let finite = v.iter().all(|x| x.is_finite());
        match *self {
            Limits::Each { max } => {
                if !finite {
                    return Err(format!(
                        "{shown} is not a finite vector; allowed {}",
                        self.describe(unit)
                    ));
                }
                if v.iter().any(|x| x.abs() > max) {
                    return Err(format!(
                        "{shown} is out of range; allowed {}",
                        self.describe(unit)
                    ));
                }
            }
            Limits::Length { max, nonzero } => {
                if !finite {
                    return Err(format!(
                        "{shown} is not a finite vector; allowed {}",
                        self.describe(unit)
                    ));
                }
                // The length of finite components can still overflow to infinity.
                let len = v.iter().map(|x| x * x).sum::<f64>().sqrt();
                if !(len <= max) {
                    return Err(format!(
                        "{shown} has length {}, more than {}",
                        with_unit(num(len), unit),
                        with_unit(num(max), unit)
                    ));
                }
                // Below this the direction's normalisation loses every digit.
                if nonzero && !(len > 1e-150) {
                    return Err(format!(
                        "{shown} is the zero vector; allowed {}",
                        self.describe(unit)
                    ));
                }
            }
            _ => {}
        }
        Ok(())
    }
}

/// Collects the problems of one scene file while it is read.
pub struct Reader<'a> {
    /// The scene file's text, to find the line of a field.
    pub text: &'a str,
    pub problems: Vec<Problem>,
    /// List entries (`solid[2]`) that could not be read whole: their cross-field checks would
    /// only repeat what is already reported.
    pub incomplete: Vec<String>,
}

impl<'a> Reader<'a> {
    pub fn new(text: &'a str) -> Self {
        Reader {
            text,
            problems: Vec::new(),
            incomplete: Vec::new(),
        }
    }
    pub fn fail(&mut self, field: &str, message: String) {
        self.problems.push(Problem {
            line: crate::validate::locate(self.text, field),
            field: field.into(),
            message,
        });
    }
}

/// `at.key`, or `key` at the top level.
pub fn join(at: &str, key: &str) -> String {
    if at.is_empty() {
        key.to_string()
    } else {
        format!("{at}.{key}")
    }
}

/// A TOML value as written, shortened for a message.
pub fn shown(v: &toml::Value) -> String {
    let s = match v {
        toml::Value::Float(f) => num(*f),
        toml::Value::Table(_) => "a table".into(),
        other => other.to_string(),
    };
    if s.chars().count() > 60 {
        format!("{}...", s.chars().take(57).collect::<String>())
    } else {
        s
    }
}

/// One kind of value in a scene file.
pub trait Value: Sized + Clone + Default {
    /// The docs' "type/unit" column; `unit` is the field's declared unit ("" for none).
    fn kind(unit: &str) -> String;
    /// Reads `v`; on failure reports at `at` and returns `None`.
    fn read(v: &toml::Value, at: &str, unit: &str, r: &mut Reader) -> Option<Self>;
    /// Checks the value against its field's limits.
    fn check(&self, _limits: &Limits, _unit: &str) -> Result<(), String> {
        Ok(())
    }
    /// The value as written in the resolved scene; `None` leaves the field out.
    fn write(&self) -> Option<toml::Value>;
    /// The docs' "default" column.
    fn show(&self, unit: &str) -> String;
    /// The docs' "allowed" column.
    fn allowed(limits: &Limits, unit: &str) -> String {
        limits.describe(unit)
    }
    /// The dimension's name and units, for a quantity with a unit.
    fn dimension() -> Option<(&'static str, &'static [(&'static str, Factor)])> {
        None
    }
    /// For a table: its fields as the docs show them (empty for other values).
    fn fields() -> Vec<crate::docs::FieldDoc> {
        Vec::new()
    }
}

/// Reads a field and checks its limits; reports and returns `None` on failure, so the field
/// keeps its default for the checks that follow.
pub fn read_field<T: Value>(
    v: &toml::Value,
    at: &str,
    unit: &str,
    limits: &Limits,
    r: &mut Reader,
) -> Option<T> {
    let x = T::read(v, at, unit, r)?;
    match x.check(limits, unit) {
        Ok(()) => Some(x),
        Err(m) => {
            r.fail(at, m);
            None
        }
    }
}

fn expect(r: &mut Reader, at: &str, v: &toml::Value, what: &str) {
    r.fail(at, format!("{} is not {what}", shown(v)));
}

/// A number of a TOML value (integers are numbers too).
fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

impl Value for f64 {
    fn kind(unit: &str) -> String {
        if unit.is_empty() {
            "number".into()
        } else {
            format!("number, {unit}")
        }
    }
    fn read(v: &toml::Value, at: &str, unit: &str, r: &mut Reader) -> Option<Self> {
        let x = number(v);
        if x.is_none() {
            let what = if unit.is_empty() {
                "a number".to_string()
            } else {
                format!("a number of {unit} (this field takes no unit string)")
            };
            expect(r, at, v, &what);
        }
        x
    }
    fn check(&self, limits: &Limits, unit: &str) -> Result<(), String> {
        limits.check_number(*self, unit)
    }
    fn write(&self) -> Option<toml::Value> {
        Some(toml::Value::Float(*self))
    }
    fn show(&self, unit: &str) -> String {
        with_unit(format!("`{}`", num(*self)), unit)
    }
}

impl<D: Dimension> Value for Q<D> {
    fn kind(_: &str) -> String {
        format!(
            "{}, {}",
            &D::WHAT[D::WHAT.find(' ').map_or(0, |i| i + 1)..],
            D::UNITS[0].0
        )
    }
    fn read(v: &toml::Value, at: &str, _: &str, r: &mut Reader) -> Option<Self> {
        match v {
            toml::Value::String(s) => match parse_quantity::<D>(s) {
                Ok(x) => Some(Q::new(x)),
                Err(m) => {
                    r.fail(at, m);
                    None
                }
            },
            other => match number(other) {
                Some(x) => Some(Q::new(x)),
                None => {
                    expect(
                        r,
                        at,
                        other,
                        &format!(
                            "{} (a number of {}, or a string with a unit such as '{}')",
                            D::WHAT,
                            D::UNITS[0].0,
                            example::<D>()
                        ),
                    );
                    None
                }
            },
        }
    }
    fn check(&self, limits: &Limits, _: &str) -> Result<(), String> {
        limits.check_number(self.si(), D::UNITS[0].0)
    }
    fn write(&self) -> Option<toml::Value> {
        Some(toml::Value::Float(self.si()))
    }
    fn show(&self, _: &str) -> String {
        format!("`{}`", num(self.si()))
    }
    fn allowed(limits: &Limits, _: &str) -> String {
        limits.describe(D::UNITS[0].0)
    }
    fn dimension() -> Option<(&'static str, &'static [(&'static str, Factor)])> {
        Some((D::NAME, D::UNITS))
    }
}

impl Value for bool {
    fn kind(_: &str) -> String {
        "boolean".into()
    }
    fn read(v: &toml::Value, at: &str, _: &str, r: &mut Reader) -> Option<Self> {
        let x = v.as_bool();
        if x.is_none() {
            expect(r, at, v, "a boolean (true or false)");
        }
        x
    }
    fn write(&self) -> Option<toml::Value> {
        Some(toml::Value::Boolean(*self))
    }
    fn show(&self, _: &str) -> String {
        format!("`{self}`")
    }
}

/// Integers are read as TOML's 64-bit integers and range-checked before they are narrowed, so
/// `-1` or `99999999999999999999999` (a string: TOML has no such integer) is a range message.
fn read_int(v: &toml::Value, at: &str, r: &mut Reader) -> Option<i64> {
    match v {
        toml::Value::Integer(i) => Some(*i),
        toml::Value::String(s) if is_integer_text(s) => {
            r.fail(
                at,
                format!(
                    "{} is out of range; allowed integers are at most {} in size",
                    s.trim(),
                    i64::MAX
                ),
            );
            None
        }
        other => {
            expect(r, at, other, "an integer");
            None
        }
    }
}

fn is_integer_text(s: &str) -> bool {
    let t = s.trim();
    let digits = t.strip_prefix(['-', '+']).unwrap_or(t);
    !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit() || b == b'_')
}

fn check_int(i: i64, limits: &Limits) -> Result<(), String> {
    if let Limits::Int { lo, hi } = *limits {
        if i < lo || i > hi {
            return Err(format!(
                "{i} is out of range; allowed {}",
                limits.describe("")
            ));
        }
    }
    Ok(())
}

macro_rules! int_value {
    ($t:ty) => {
        impl Value for $t {
            fn kind(_: &str) -> String {
                "integer".into()
            }
            fn read(v: &toml::Value, at: &str, _: &str, r: &mut Reader) -> Option<Self> {
                let i = read_int(v, at, r)?;
                match <$t>::try_from(i) {
                    Ok(x) => Some(x),
                    Err(_) => {
                        r.fail(
                            at,
                            format!(
                                "{i} is out of range; allowed integers in [{}, {}]",
                                <$t>::MIN,
                                <$t>::MAX.min(i64::MAX as $t)
                            ),
                        );
                        None
                    }
                }
            }
            fn check(&self, limits: &Limits, _: &str) -> Result<(), String> {
                check_int(*self as i64, limits)
            }
            fn write(&self) -> Option<toml::Value> {
                // Every limit of an integer field is within i64 (TOML's integers).
                Some(toml::Value::Integer(
                    i64::try_from(*self).unwrap_or(i64::MAX),
                ))
            }
            fn show(&self, _: &str) -> String {
                format!("`{self}`")
            }
        }
    };
}
int_value!(u32);
int_value!(u64);
int_value!(usize);

impl Value for String {
    fn kind(_: &str) -> String {
        "string".into()
    }
    fn read(v: &toml::Value, at: &str, _: &str, r: &mut Reader) -> Option<Self> {
        match v {
            toml::Value::String(s) => Some(s.clone()),
            other => {
                expect(r, at, other, "a string");
                None
            }
        }
    }
    fn check(&self, limits: &Limits, _: &str) -> Result<(), String> {
        match *limits {
            Limits::Text { max } if self.chars().count() > max => Err(format!(
                "the text has {} characters; allowed {}",
                self.chars().count(),
                limits.describe("")
            )),
            Limits::OneOf(names, what) if !names.contains(&self.as_str()) => Err(format!(
                "{} is not {what}; allowed: {}",
                shown(&toml::Value::String(self.clone())),
                names.join(", ")
            )),
            Limits::FileName => {
                let ok = self.chars().count() <= 100
                    && !self.starts_with('.')
                    && !self
                        .chars()
                        .any(|c| c == '/' || c == '\\' || c.is_control());
                if ok {
                    Ok(())
                } else {
                    Err(format!(
                        "{} cannot be part of a file name; allowed {}",
                        shown(&toml::Value::String(self.clone())),
                        limits.describe("")
                    ))
                }
            }
            _ => Ok(()),
        }
    }
    fn write(&self) -> Option<toml::Value> {
        Some(toml::Value::String(self.clone()))
    }
    fn show(&self, _: &str) -> String {
        format!("`{:?}`", self)
    }
}

impl<const N: usize> Value for [f64; N]
where
    [f64; N]: Default,
{
    fn kind(unit: &str) -> String {
        let names = ["x", "y", "z"];
        let inner = if N == 3 {
            names.join(", ")
        } else {
            vec!["a"; N].join(", ")
        };
        with_unit(format!("[{inner}]"), unit).replacen("] ", "], ", 1)
    }
    fn read(v: &toml::Value, at: &str, unit: &str, r: &mut Reader) -> Option<Self> {
        let what = || {
            let s = format!("a vector of {N} plain numbers");
            if unit.is_empty() {
                s
            } else {
                format!("{s} in {unit} (vectors take no unit strings)")
            }
        };
        let Some(a) = v.as_array() else {
            expect(r, at, v, &what());
            return None;
        };
        if a.len() != N {
            expect(r, at, v, &what());
            return None;
        }
        let mut out = [0.0; N];
        for (o, x) in out.iter_mut().zip(a) {
            match number(x) {
                Some(f) => *o = f,
                None => {
                    expect(r, at, v, &what());
                    return None;
                }
            }
        }
        Some(out)
    }
    fn check(&self, limits: &Limits, unit: &str) -> Result<(), String> {
        limits.check_vector(self, unit)
    }
    fn write(&self) -> Option<toml::Value> {
        Some(toml::Value::Array(
            self.iter().map(|x| toml::Value::Float(*x)).collect(),
        ))
    }
    fn show(&self, _: &str) -> String {
        format!(
            "`[{}]`",
            self.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", ")
        )
    }
}

impl<T: Value> Value for Option<T> {
    fn kind(unit: &str) -> String {
        T::kind(unit)
    }
    fn read(v: &toml::Value, at: &str, unit: &str, r: &mut Reader) -> Option<Self> {
        T::read(v, at, unit, r).map(Some)
    }
    fn check(&self, limits: &Limits, unit: &str) -> Result<(), String> {
        match self {
            Some(x) => x.check(limits, unit),
            None => Ok(()),
        }
    }
    fn write(&self) -> Option<toml::Value> {
        self.as_ref().and_then(Value::write)
    }
    fn show(&self, unit: &str) -> String {
        match self {
            Some(x) => x.show(unit),
            None => "none".into(),
        }
    }
    fn allowed(limits: &Limits, unit: &str) -> String {
        T::allowed(limits, unit)
    }
    fn dimension() -> Option<(&'static str, &'static [(&'static str, Factor)])> {
        T::dimension()
    }
    fn fields() -> Vec<crate::docs::FieldDoc> {
        T::fields()
    }
}

impl<T: Value> Value for Vec<T> {
    fn kind(unit: &str) -> String {
        let inner = T::kind(unit);
        if inner == "table" || inner == "string" {
            format!("list of {inner}s")
        } else {
            format!("list of {inner}")
        }
    }
    fn read(v: &toml::Value, at: &str, unit: &str, r: &mut Reader) -> Option<Self> {
        let Some(a) = v.as_array() else {
            let what = if T::kind(unit) == "table" {
                let name = at.rsplit('.').next().unwrap_or(at);
                format!("a list of tables (write each entry as [[{at}]] or {name} = [{{ ... }}])")
            } else {
                format!("a list of {}", T::kind(unit))
            };
            expect(r, at, v, &what);
            return None;
        };
        let mut out = Vec::with_capacity(a.len());
        for (i, x) in a.iter().enumerate() {
            let here = format!("{at}[{i}]");
            // An entry that cannot be read keeps its place, so later entries keep their index.
            out.push(T::read(x, &here, unit, r).unwrap_or_else(|| {
                r.incomplete.push(here.clone());
                T::default()
            }));
        }
        Some(out)
    }
    fn check(&self, limits: &Limits, _: &str) -> Result<(), String> {
        if let Limits::Count { min, max } = *limits {
            if self.len() < min || self.len() > max {
                return Err(format!(
                    "{} entries; allowed {}",
                    self.len(),
                    limits.describe("")
                ));
            }
        }
        Ok(())
    }
    fn write(&self) -> Option<toml::Value> {
        Some(toml::Value::Array(
            self.iter().filter_map(Value::write).collect(),
        ))
    }
    fn show(&self, unit: &str) -> String {
        if self.is_empty() {
            "`[]`".into()
        } else {
            format!(
                "`[{}]`",
                self.iter()
                    .map(|x| x.show(unit).trim_matches('`').to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }
    }
    fn fields() -> Vec<crate::docs::FieldDoc> {
        T::fields()
    }
}

/// The `[preview]` table: dotted keys to any value, checked where they are applied.
impl Value for toml::Table {
    fn kind(_: &str) -> String {
        "table of dotted keys".into()
    }
    fn read(v: &toml::Value, at: &str, _: &str, r: &mut Reader) -> Option<Self> {
        match v {
            toml::Value::Table(t) => Some(t.clone()),
            other => {
                expect(r, at, other, "a table");
                None
            }
        }
    }
    fn write(&self) -> Option<toml::Value> {
        if self.is_empty() {
            None
        } else {
            Some(toml::Value::Table(self.clone()))
        }
    }
    fn show(&self, _: &str) -> String {
        "empty".into()
    }
}

/// Names written as strings, one Rust variant each (`"cubic_spline"` is `CubicSpline`), with
/// the engine's value of each where it has one.
macro_rules! names {
    (
        $(#[doc = $doc:literal])*
        pub enum $name:ident => $core:ident {
            $( $(#[doc = $vdoc:literal])* $v:ident = $s:literal => $cv:ident ),+ $(,)?
        }
    ) => {
        names!(@enum [$(#[doc = $doc])*] $name { $( [$(#[doc = $vdoc])*] $v = $s ),+ });
        names!(@core $name $core { $( $v => $cv ),+ });
    };
    (
        $(#[doc = $doc:literal])*
        pub enum $name:ident {
            $( $(#[doc = $vdoc:literal])* $v:ident = $s:literal ),+ $(,)?
        }
    ) => {
        names!(@enum [$(#[doc = $doc])*] $name { $( [$(#[doc = $vdoc])*] $v = $s ),+ });
    };
    (@enum [$($attr:tt)*] $name:ident { $( [$($vattr:tt)*] $v:ident = $s:literal ),+ }) => {
        $($attr)*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
        pub enum $name {
            #[default]
            $( $($vattr)* $v ),+
        }
        impl $name {
            pub const NAMES: &'static [&'static str] = &[$($s),+];
            pub fn name(&self) -> &'static str {
                match self { $( $name::$v => $s ),+ }
            }
        }
        impl $crate::value::Value for $name {
            fn kind(_: &str) -> String {
                Self::NAMES.iter().map(|n| format!("`\"{n}\"`")).collect::<Vec<_>>().join(" | ")
            }
            fn read(v: &toml::Value, at: &str, _: &str, r: &mut $crate::value::Reader) -> Option<Self> {
                let allowed = || Self::NAMES.iter().map(|n| format!("\"{n}\"")).collect::<Vec<_>>().join(", ");
                match v.as_str() {
                    $( Some($s) => Some($name::$v), )+
                    _ => {
                        r.fail(at, format!("{} is not one of the names allowed: {}", $crate::value::shown(v), allowed()));
                        None
                    }
                }
            }
            fn write(&self) -> Option<toml::Value> {
                Some(toml::Value::String(self.name().into()))
            }
            fn show(&self, _: &str) -> String {
                format!("`\"{}\"`", self.name())
            }
            fn allowed(_: &$crate::value::Limits, _: &str) -> String {
                match Self::NAMES.len() { 1 => "that one".into(), 2 => "those two".into(), 3 => "those three".into(), 4 => "those four".into(), _ => "those".into() }
            }
        }
    };
    (@core $name:ident $core:ident { $( $v:ident => $cv:ident ),+ }) => {
        impl $crate::declare::ToCore for $name {
            type Core = $core;
            fn to_core(&self) -> $core {
                match self { $( $name::$v => $core::$cv ),+ }
            }
        }
        impl $crate::declare::IntoField<$name> for $core {
            fn into_field(self) -> $name {
                match self { $( $core::$cv => $name::$v ),+ }
            }
        }
    };
}
pub(crate) use names;

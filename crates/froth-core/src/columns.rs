//! Column tables: structure-of-arrays particle stores declared once.
//!
//! `particle_store!` takes one table per store (liquid, bubbles, sites). Each entry is one
//! per-particle attribute: its name, type, unit, documentation, and whether it is exported to
//! frames. Stored entries become `Vec` columns of the store; `[derived]` entries are not stored
//! (the world computes them when a frame is written: a liquid particle's density, a bubble's
//! radius) but take their place in the frame's column order. From that one table come:
//! - the store (`Vec` per column) and its row type for `push` (a struct, not positional
//!   arguments);
//! - permutation (Z-order re-sort), removal, append and length, so no column can be forgotten;
//! - `COLUMNS`, the table as data, which drives the PLY/VTU frame writers (froth-io), the
//!   Python getters (`World.column`) and the documentation;
//! - serde, which writes every stored column into a checkpoint.
//!
//! So adding an attribute is its line in the table plus the physics that sets it.
//!
//! Entry syntax (doc comments allowed before each):
//!   `name: Type = "unit", export "frame name";`   stored and exported
//!   `name: Type = "unit";`                         stored, checkpoint only
//!   `[derived] name: Type = "unit", export "frame name";`   computed at export
//! The column named `x` of kind `Vec3` with export name `"position"` is the particles'
//! position: frames write it as their points (x, y, z).

use glam::DVec3;

/// The kind of values a column holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColumnKind {
    U64,
    U32,
    U8,
    F64,
    Bool,
    Vec3,
}

impl ColumnKind {
    pub fn name(self) -> &'static str {
        match self {
            ColumnKind::U64 => "u64",
            ColumnKind::U32 => "u32",
            ColumnKind::U8 => "u8",
            ColumnKind::F64 => "f64",
            ColumnKind::Bool => "bool",
            ColumnKind::Vec3 => "vec3",
        }
    }
}

/// One entry of a store's table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ColumnInfo {
    pub name: &'static str,
    pub kind: ColumnKind,
    /// SI unit ("1" for a pure number or a count).
    pub unit: &'static str,
    /// Name in frame files; `None`: kept in checkpoints only.
    pub export: Option<&'static str>,
    /// Held by the store (`false`: derived when a frame is written).
    pub stored: bool,
    pub doc: &'static str,
}

/// Borrowed values of one column.
#[derive(Clone, Copy, Debug)]
pub enum ColumnData<'a> {
    U64(&'a [u64]),
    U32(&'a [u32]),
    U8(&'a [u8]),
    F64(&'a [f64]),
    Bool(&'a [bool]),
    Vec3(&'a [DVec3]),
}

impl ColumnData<'_> {
    pub fn len(&self) -> usize {
        match self {
            ColumnData::U64(v) => v.len(),
            ColumnData::U32(v) => v.len(),
            ColumnData::U8(v) => v.len(),
            ColumnData::F64(v) => v.len(),
            ColumnData::Bool(v) => v.len(),
            ColumnData::Vec3(v) => v.len(),
        }
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    pub fn kind(&self) -> ColumnKind {
        match self {
            ColumnData::U64(_) => ColumnKind::U64,
            ColumnData::U32(_) => ColumnKind::U32,
            ColumnData::U8(_) => ColumnKind::U8,
            ColumnData::F64(_) => ColumnKind::F64,
            ColumnData::Bool(_) => ColumnKind::Bool,
            ColumnData::Vec3(_) => ColumnKind::Vec3,
        }
    }
}

/// Owned values of a derived column.
#[derive(Clone, Debug)]
pub enum ColumnValues {
    U64(Vec<u64>),
    F64(Vec<f64>),
    Bool(Vec<bool>),
    Vec3(Vec<DVec3>),
}

impl ColumnValues {
    pub fn data(&self) -> ColumnData<'_> {
        match self {
            ColumnValues::U64(v) => ColumnData::U64(v),
            ColumnValues::F64(v) => ColumnData::F64(v),
            ColumnValues::Bool(v) => ColumnData::Bool(v),
            ColumnValues::Vec3(v) => ColumnData::Vec3(v),
        }
    }
}

/// The Rust types a column may hold.
pub trait ColumnType: Sized {
    const KIND: ColumnKind;
    fn data(v: &[Self]) -> ColumnData<'_>;
}

macro_rules! column_type {
    ($t:ty, $k:ident) => {
        impl ColumnType for $t {
            const KIND: ColumnKind = ColumnKind::$k;
            fn data(v: &[Self]) -> ColumnData<'_> {
                ColumnData::$k(v)
            }
        }
    };
}
column_type!(u64, U64);
column_type!(u32, U32);
column_type!(u8, U8);
column_type!(f64, F64);
column_type!(bool, Bool);
column_type!(DVec3, Vec3);

/// A set of columns ready to be written as one frame: the exported entries of a table in its
/// order, stored ones borrowed from the store and derived ones computed by the caller.
#[derive(Debug)]
pub struct Frame<'a> {
    /// Which store: "liquid" or "bubbles" (file names and comments).
    pub kind: &'static str,
    pub positions: &'a [DVec3],
    /// (export name, unit, values), in table order, the position excluded.
    pub columns: Vec<(&'static str, &'static str, ColumnData<'a>)>,
}

/// Declares a particle store from its column table (see the module documentation).
#[macro_export]
macro_rules! particle_store {
    (
        $(#[$meta:meta])*
        pub struct $name:ident, row $row:ident { $($body:tt)* }
    ) => {
        $crate::particle_store!(@parse [$(#[$meta])*] $name $row [] [] $($body)*);
    };
    // A derived entry: in the table, not in the store.
    (@parse $metas:tt $name:ident $row:ident [$($stored:tt)*] [$($info:tt)*]
        $(#[doc = $doc:literal])* [derived] $field:ident : $ty:ty = $unit:literal, export $exp:literal;
        $($rest:tt)*
    ) => {
        $crate::particle_store!(@parse $metas $name $row [$($stored)*]
            [$($info)* ($field, $ty, $unit, Some($exp), false, concat!($($doc, "\n"),*))]
            $($rest)*);
    };
    // A stored entry, exported to frames or not.
    (@parse $metas:tt $name:ident $row:ident [$($stored:tt)*] [$($info:tt)*]
        $(#[doc = $doc:literal])* $field:ident : $ty:ty = $unit:literal $(, export $exp:literal)?;
        $($rest:tt)*
    ) => {
        $crate::particle_store!(@parse $metas $name $row
            [$($stored)* ([$(#[doc = $doc])*] $field : $ty)]
            [$($info)* ($field, $ty, $unit, $crate::particle_store!(@export $($exp)?), true,
                concat!($($doc, "\n"),*))]
            $($rest)*);
    };
    (@export $exp:literal) => { Some($exp) };
    (@export) => { None };
    // Everything parsed: generate.
    (@parse [$($meta:tt)*] $name:ident $row:ident
        [$( ([$($sdoc:tt)*] $sf:ident : $sty:ty) )*]
        [$( ($if:ident, $ity:ty, $iu:literal, $iexp:expr, $istored:literal, $idoc:expr) )*]
    ) => {
        $($meta)*
        #[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct $name {
            $( $($sdoc)* pub $sf: Vec<$sty>, )*
        }

        /// One particle of the store (for `push`); unset fields take their default.
        #[derive(Clone, Debug, Default, PartialEq)]
        pub struct $row {
            $( $($sdoc)* pub $sf: $sty, )*
        }

        impl $name {
            /// The store's column table, in frame order.
            pub const COLUMNS: &'static [$crate::columns::ColumnInfo] = &[
                $( $crate::columns::ColumnInfo {
                    name: stringify!($if),
                    kind: <$ity as $crate::columns::ColumnType>::KIND,
                    unit: $iu,
                    export: $iexp,
                    stored: $istored,
                    doc: $idoc,
                }, )*
            ];

            /// Number of particles.
            pub fn len(&self) -> usize {
                let lens = [$( self.$sf.len() ),*];
                debug_assert!(lens.iter().all(|&l| l == lens[0]), "columns differ in length");
                lens[0]
            }
            pub fn is_empty(&self) -> bool {
                self.len() == 0
            }

            /// The number of particles if every column has it (a restored checkpoint must).
            pub fn consistent_len(&self) -> Result<usize, String> {
                let lens = [$( (stringify!($sf), self.$sf.len()) ),*];
                let n = lens[0].1;
                match lens.iter().find(|l| l.1 != n) {
                    None => Ok(n),
                    Some((c, l)) => Err(format!(
                        "column '{c}' holds {l} values, column '{}' {n}", lens[0].0
                    )),
                }
            }

            /// Reorders every column: `new[k] = old[perm[k]]`.
            pub fn permute(&mut self, perm: &[u32]) {
                $( self.$sf = perm.iter().map(|&p| self.$sf[p as usize].clone()).collect(); )*
            }

            /// Keeps the particles whose `keep` flag is set, in order.
            pub fn retain(&mut self, keep: &[bool]) {
                $( {
                    let mut k = 0;
                    self.$sf.retain(|_| {
                        let r = keep[k];
                        k += 1;
                        r
                    });
                } )*
            }

            /// Appends one particle.
            pub fn push(&mut self, p: $row) {
                $( self.$sf.push(p.$sf); )*
            }

            /// Particle `i` as a row.
            pub fn get(&self, i: usize) -> $row {
                $row { $( $sf: self.$sf[i].clone(), )* }
            }

            /// A stored column by name.
            pub fn column(&self, name: &str) -> Option<$crate::columns::ColumnData<'_>> {
                match name {
                    $( stringify!($sf) => Some($crate::columns::ColumnType::data(&self.$sf[..])), )*
                    _ => None,
                }
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    crate::particle_store! {
        /// A test store.
        pub struct Dots, row Dot {
            /// Identity.
            id: u64 = "1", export "id";
            x: DVec3 = "m", export "position";
            /// Computed.
            [derived] speed: f64 = "m/s", export "speed";
            mass: f64 = "kg";
            on: bool = "1", export "on";
        }
    }

    #[test]
    fn table_drives_store_and_metadata() {
        let mut d = Dots::default();
        d.push(Dot {
            id: 4,
            x: DVec3::X,
            mass: 2.0,
            ..Default::default()
        });
        d.push(Dot {
            id: 7,
            on: true,
            ..Default::default()
        });
        assert_eq!(d.len(), 2);
        assert!(!d.is_empty());
        d.permute(&[1, 0]);
        assert_eq!(d.id, vec![7, 4]);
        d.retain(&[false, true]);
        assert_eq!(d.get(0).mass, 2.0);
        let names: Vec<_> = Dots::COLUMNS.iter().map(|c| c.name).collect();
        assert_eq!(names, ["id", "x", "speed", "mass", "on"]);
        let speed = &Dots::COLUMNS[2];
        assert!(!speed.stored && speed.export == Some("speed") && speed.unit == "m/s");
        assert_eq!(speed.doc.trim(), "Computed.");
        assert_eq!(Dots::COLUMNS[3].export, None);
        assert_eq!(Dots::COLUMNS[4].kind, ColumnKind::Bool);
        assert!(matches!(d.column("mass"), Some(ColumnData::F64(v)) if v == [2.0]));
        assert!(d.column("speed").is_none());
        d.mass.push(1.0);
        assert!(d.consistent_len().is_err());
    }
}

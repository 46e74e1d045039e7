//! One declaration per scene table: `section!` turns a list of fields, each written once with its
//! type and unit, default, allowed range, doc line and place in the engine's parameters, into
//! the schema struct, its `Default`, its reader (type and range checks, unknown keys), its
//! writer (the resolved scene.toml), its rows of the docs' tables and its build into
//! `froth_core::params`.
//!
//! ```text
//! section! {
//!     /// `[bubbles]` ...
//!     pub struct Bubbles ["bubbles"] => BubbleParams, defaults(c = BubbleParams::default()) {
//!         /// Richardson-Zaki exponent n of hindered drag in swarms; 0: off.
//!         hindered_exponent: f64 = (c.hindered_exponent), within(0.0, 10.0) => hindered_exponent,
//!         ...
//!     }
//! }
//! ```
//!
//! A field is `name: Type ["unit"] = default, limits => core_field (conversion)`:
//! - `["unit"]` is only for plain numbers and vectors (a quantity's unit is its type's);
//! - the default is `required`, a literal, or a parenthesised expression, converted by
//!   `IntoField` (so the engine's `f64` default becomes a `Length`); `defaults(c = ...)` binds
//!   the engine's default parameters to take it from;
//! - `=> core_field` builds the engine's struct (`=> CoreType` on the section) field by field with
//!   `ToCore`, or with the named conversion function; fields the engine does not hold have none;
//! - `#[key = "type"]` names the TOML key when it is not the Rust name, `#[show = "..."]` the
//!   docs' default when the value alone does not say it (a computed default).

use crate::units::{Dimension, Q};
use froth_core::DVec3;

/// A scene value's engine counterpart.
pub trait ToCore {
    type Core;
    fn to_core(&self) -> Self::Core;
}

impl<D: Dimension> ToCore for Q<D> {
    type Core = f64;
    fn to_core(&self) -> f64 {
        self.si()
    }
}
macro_rules! copy_to_core {
    ($($t:ty),*) => { $( impl ToCore for $t { type Core = $t; fn to_core(&self) -> $t { self.clone() } } )* };
}
copy_to_core!(f64, bool, usize, u64, String);
impl ToCore for [f64; 3] {
    type Core = DVec3;
    fn to_core(&self) -> DVec3 {
        DVec3::from_array(*self)
    }
}
impl<T: ToCore> ToCore for Vec<T> {
    type Core = Vec<T::Core>;
    fn to_core(&self) -> Vec<T::Core> {
        self.iter().map(ToCore::to_core).collect()
    }
}

/// A default written in the engine's terms (or the field's own) as the field's value.
pub trait IntoField<T> {
    fn into_field(self) -> T;
}
impl<T> IntoField<T> for T {
    fn into_field(self) -> T {
        self
    }
}
impl<D: Dimension> IntoField<Q<D>> for f64 {
    fn into_field(self) -> Q<D> {
        Q::new(self)
    }
}
impl IntoField<[f64; 3]> for DVec3 {
    fn into_field(self) -> [f64; 3] {
        self.to_array()
    }
}

/// One field of an engine enum's default variant: `core_field!(DragLaw::default(),
/// DragLaw::Cleary2008, coefficient)`. The variant is the one the engine's `Default` gives; a
/// unit test of each section checks that its default builds to the engine's default.
macro_rules! core_field {
    ($value:expr, $variant:path, $f:ident) => {
        match $value {
            $variant { $f, .. } => $f,
            #[allow(unreachable_patterns)]
            _ => unreachable!("the engine's default is {}", stringify!($variant)),
        }
    };
}
pub(crate) use core_field;

macro_rules! section {
    // Entry points: the engine struct built whole (=> Core), or none.
    (
        $(#[doc = $sdoc:literal])*
        pub struct $name:ident [$table:literal] => $core:path $(as $coret:ty)?, defaults($c:ident = $cdef:expr) { $($body:tt)* }
    ) => {
        section!(@struct [$(#[doc = $sdoc])*] $name [$table] ($c = $cdef) { $($body)* });
        section!(@to_core $name ($core) ($($coret)?) { $($body)* });
    };
    (
        $(#[doc = $sdoc:literal])*
        pub struct $name:ident [$table:literal] => $core:path $(as $coret:ty)? { $($body:tt)* }
    ) => {
        section!(@struct [$(#[doc = $sdoc])*] $name [$table] (_c = ()) { $($body)* });
        section!(@to_core $name ($core) ($($coret)?) { $($body)* });
    };
    (
        $(#[doc = $sdoc:literal])*
        pub struct $name:ident [$table:literal], defaults($c:ident = $cdef:expr) { $($body:tt)* }
    ) => {
        section!(@struct [$(#[doc = $sdoc])*] $name [$table] ($c = $cdef) { $($body)* });
    };
    (
        $(#[doc = $sdoc:literal])*
        pub struct $name:ident [$table:literal] { $($body:tt)* }
    ) => {
        section!(@struct [$(#[doc = $sdoc])*] $name [$table] (_c = ()) { $($body)* });
    };

    (@to_core $name:ident ($core:path) ($($coret:ty)?) {
        $(
            $(#[doc = $doc:literal])*
            $(#[key = $key:literal])?
            $(#[show = $show:literal])?
            $f:ident : $ty:ty $([$unit:literal])? = $def:tt, $lim:expr $(=> $target:ident $(($conv:path))?)?
        ),* $(,)?
    }) => {
        impl $crate::declare::ToCore for $name {
            type Core = section!(@coretype $core $(, $coret)?);
            /// The engine's parameters of this table.
            fn to_core(&self) -> Self::Core {
                $core {
                    $( $( $target: section!(@conv self.$f $(, $conv)?), )? )*
                }
            }
        }
    };

    (@struct [$($sattr:tt)*] $name:ident [$table:literal] ($c:ident = $cdef:expr) {
        $(
            $(#[doc = $doc:literal])*
            $(#[key = $key:literal])?
            $(#[show = $show:literal])?
            $f:ident : $ty:ty $([$unit:literal])? = $def:tt, $lim:expr $(=> $target:ident $(($conv:path))?)?
        ),* $(,)?
    }) => {
        $($sattr)*
        #[derive(Clone, Debug, PartialEq)]
        pub struct $name {
            $( $(#[doc = $doc])* pub $f: $ty, )*
        }

        impl Default for $name {
            #[allow(unused_variables, clippy::let_unit_value)]
            fn default() -> Self {
                let $c = $cdef;
                $name {
                    $( $f: section!(@default $def), )*
                }
            }
        }

        impl $name {
            /// Where this table is written, for the docs ("liquid.pressure").
            pub const TABLE: &'static str = $table;
            /// The TOML keys of the fields, in declaration order.
            pub const KEYS: &'static [&'static str] = &[$( section!(@key $f $($key)?) ),*];
        }

        impl $crate::value::Value for $name {
            fn kind(_: &str) -> String {
                "table".into()
            }
            fn read(
                v: &toml::Value,
                at: &str,
                _: &str,
                r: &mut $crate::value::Reader,
            ) -> Option<Self> {
                let Some(t) = v.as_table() else {
                    r.fail(at, format!("{} is not a table; [{}] holds the fields {}", $crate::value::shown(v), $table, Self::KEYS.join(", ")));
                    return None;
                };
                let mut out = Self::default();
                for (k, v) in t {
                    let here = $crate::value::join(at, k);
                    $(
                        if k == section!(@key $f $($key)?) {
                            if let Some(x) = $crate::value::read_field::<$ty>(
                                v, &here, section!(@unit $($unit)?), &$lim, r,
                            ) {
                                out.$f = x;
                            }
                            continue;
                        }
                    )*
                    $crate::validate::unknown_key(r, at, &here, k, Self::KEYS);
                }
                $(
                    section!(@required $def, t, section!(@key $f $($key)?), at, r);
                )*
                Some(out)
            }
            fn write(&self) -> Option<toml::Value> {
                let mut t = toml::Table::new();
                $(
                    if let Some(x) = $crate::value::Value::write(&self.$f) {
                        t.insert(section!(@key $f $($key)?).into(), x);
                    }
                )*
                Some(toml::Value::Table(t))
            }
            fn show(&self, _: &str) -> String {
                "see below".into()
            }
            fn fields() -> Vec<$crate::docs::FieldDoc> {
                #[allow(unused_variables)]
                let d = Self::default();
                vec![$(
                    $crate::docs::FieldDoc {
                        key: section!(@key $f $($key)?),
                        kind: <$ty as $crate::value::Value>::kind(section!(@unit $($unit)?)),
                        default: section!(@show $def, d.$f, $ty, section!(@unit $($unit)?) $(, $show)?),
                        allowed: <$ty as $crate::value::Value>::allowed(&$lim, section!(@unit $($unit)?)),
                        limits: $lim,
                        doc: $crate::docs::doc_text(&[$($doc),*]),
                        dimension: <$ty as $crate::value::Value>::dimension().map(|d| d.0),
                    },
                )*]
            }
        }
    };

    (@coretype $core:path) => { $core };
    (@coretype $core:path, $t:ty) => { $t };
    (@key $f:ident) => { stringify!($f) };
    (@key $f:ident $key:literal) => { $key };
    (@unit) => { "" };
    (@unit $unit:literal) => { $unit };
    (@default required) => { Default::default() };
    (@default $e:tt) => { $crate::declare::IntoField::into_field($e) };
    (@required required, $t:ident, $key:expr, $at:ident, $r:ident) => {
        if !$t.contains_key($key) {
            let field = $crate::value::join($at, $key);
            $r.fail(&field, format!("is required and missing; give {} = ...", $key));
            $r.incomplete.push($at.to_string());
        }
    };
    (@required $e:tt, $t:ident, $key:expr, $at:ident, $r:ident) => {};
    (@show required, $v:expr, $ty:ty, $unit:expr) => { "*required*".to_string() };
    (@show required, $v:expr, $ty:ty, $unit:expr, $show:literal) => { $show.to_string() };
    (@show $e:tt, $v:expr, $ty:ty, $unit:expr) => { <$ty as $crate::value::Value>::show(&$v, $unit) };
    (@show $e:tt, $v:expr, $ty:ty, $unit:expr, $show:literal) => { $show.to_string() };
    (@conv $e:expr) => { $crate::declare::ToCore::to_core(&$e) };
    (@conv $e:expr, $conv:path) => { $conv(&$e) };
}
pub(crate) use section;

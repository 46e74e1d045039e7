//! What a world shows: its stores' columns by name (stored or derived) and the frames a run
//! writes, both driven by the stores' column tables (`columns`).
//!
//! Derived columns are computed here, once per frame: a liquid particle's density and
//! pressure at its current position, a bubble's radius from its gas volume.

use crate::bubbles::{radius_of, BubbleParticles};
use crate::columns::{ColumnData, ColumnInfo, ColumnValues, Frame};
use crate::liquid::LiquidParticles;
use crate::nucleation::Sites;
use crate::world::World;
use crate::FrothError;

/// The stores a world has, by the names the API and the frames use.
pub const STORES: [&str; 3] = ["liquid", "bubbles", "sites"];

/// The column table of store `store`.
pub fn table(store: &str) -> Option<&'static [ColumnInfo]> {
    match store {
        "liquid" => Some(LiquidParticles::COLUMNS),
        "bubbles" => Some(BubbleParticles::COLUMNS),
        "sites" => Some(Sites::COLUMNS),
        _ => None,
    }
}

/// The derived columns of one moment, computed once for its frames.
pub struct Derived {
    pub liquid: Vec<(&'static str, ColumnValues)>,
    pub bubbles: Vec<(&'static str, ColumnValues)>,
}

impl World {
    /// The value of derived column `name` of `store` at this moment.
    fn derive(&mut self, store: &str, name: &str) -> Option<ColumnValues> {
        match (store, name) {
            ("liquid", "density") => Some(ColumnValues::F64(self.densities())),
            ("liquid", "pressure") => Some(ColumnValues::F64(self.pressures())),
            ("bubbles", "radius") => Some(ColumnValues::F64(
                self.bubbles().gas.iter().map(|&g| radius_of(g)).collect(),
            )),
            _ => None,
        }
    }

    /// Every derived column of the liquid and the bubbles.
    pub fn derived(&mut self) -> Derived {
        let mut all = |store: &'static str| -> Vec<(&'static str, ColumnValues)> {
            table(store)
                .expect("a store")
                .iter()
                .filter(|c| !c.stored)
                .map(|c| {
                    let v = self.derive(store, c.name).unwrap_or_else(|| {
                        panic!("derived column {store}.{} has no computation", c.name)
                    });
                    (c.name, v)
                })
                .collect()
        };
        Derived {
            liquid: all("liquid"),
            bubbles: all("bubbles"),
        }
    }

    /// The frames of this moment: the liquid's, and the bubbles' when the scene has bubbles.
    pub fn frames<'a>(&'a self, d: &'a Derived) -> Vec<Frame<'a>> {
        let mut out = vec![frame(
            "liquid",
            LiquidParticles::COLUMNS,
            |n| self.liquid().column(n),
            &d.liquid,
        )];
        if self.params().bubbles.is_some() {
            out.push(frame(
                "bubbles",
                BubbleParticles::COLUMNS,
                |n| self.bubbles().column(n),
                &d.bubbles,
            ));
        }
        out
    }

    /// Column `name` of store `store` ("liquid", "bubbles", "sites"), stored or derived.
    pub fn column(&mut self, store: &str, name: &str) -> Result<ColumnValues, FrothError> {
        let t = table(store).ok_or_else(|| {
            FrothError::invalid_argument("store", store, &format!("one of {}", STORES.join(", ")))
        })?;
        let info = t.iter().find(|c| c.name == name).ok_or_else(|| {
            let names: Vec<&str> = t.iter().map(|c| c.name).collect();
            FrothError::invalid_argument(
                "column",
                name,
                &format!("a column of {store}: {}", names.join(", ")),
            )
        })?;
        if !info.stored {
            return Ok(self
                .derive(store, name)
                .expect("every derived column is computed"));
        }
        let data = match store {
            "liquid" => self.liquid().column(name),
            "bubbles" => self.bubbles().column(name),
            _ => self.sites().column(name),
        }
        .expect("a stored column of the table");
        Ok(owned(data))
    }
}

/// A copy of borrowed column values.
fn owned(d: ColumnData) -> ColumnValues {
    match d {
        ColumnData::U64(v) => ColumnValues::U64(v.to_vec()),
        ColumnData::U32(v) => ColumnValues::U64(v.iter().map(|&x| x as u64).collect()),
        ColumnData::U8(v) => ColumnValues::U64(v.iter().map(|&x| x as u64).collect()),
        ColumnData::F64(v) => ColumnValues::F64(v.to_vec()),
        ColumnData::Bool(v) => ColumnValues::Bool(v.to_vec()),
        ColumnData::Vec3(v) => ColumnValues::Vec3(v.to_vec()),
    }
}

/// The exported entries of `table`, stored ones from `stored`, derived ones from `derived`,
/// in table order; the entry exported as "position" gives the frame's points.
fn frame<'a>(
    kind: &'static str,
    table: &'static [ColumnInfo],
    stored: impl Fn(&str) -> Option<ColumnData<'a>>,
    derived: &'a [(&'static str, ColumnValues)],
) -> Frame<'a> {
    let mut positions = None;
    let mut columns = Vec::new();
    for c in table {
        let Some(name) = c.export else { continue };
        let data = if c.stored {
            stored(c.name).expect("a stored column of the table")
        } else {
            derived
                .iter()
                .find(|(n, _)| *n == c.name)
                .map(|(_, v)| v.data())
                .expect("every derived column is computed")
        };
        if name == "position" {
            match data {
                ColumnData::Vec3(v) => positions = Some(v),
                _ => panic!("{kind}.{}: the position must be a vector column", c.name),
            }
        } else {
            columns.push((name, c.unit, data));
        }
    }
    Frame {
        kind,
        positions: positions.expect("a table exports a position"),
        columns,
    }
}

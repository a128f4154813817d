//! Reading the `[ambient]` table: what `#[derive(Deserialize)] #[serde(deny_unknown_fields)]`
//! would do for a struct named `AmbientSpec` with one field per key (the same messages, the
//! same field paths and positions), but by the keys of [`KEYS`], so that no key is spelled a
//! second time.
#![forbid(unsafe_code)]

use std::fmt;
use std::path::PathBuf;

use serde::de::{self, DeserializeSeed, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;

use super::{AmbientTable, Key, KEYS, NAMES};

/// One value of the table, from a map (by key) or a sequence (in key order).
trait ValueSource<'de> {
    type Error: de::Error;
    /// The next value; `None` when a sequence has ended.
    fn value<T: Deserialize<'de>>(&mut self) -> Result<Option<T>, Self::Error>;
}

struct MapValue<'a, A>(&'a mut A);

impl<'de, A: MapAccess<'de>> ValueSource<'de> for MapValue<'_, A> {
    type Error = A::Error;
    fn value<T: Deserialize<'de>>(&mut self) -> Result<Option<T>, A::Error> {
        self.0.next_value().map(Some)
    }
}

struct SeqValue<'a, A>(&'a mut A);

impl<'de, A: SeqAccess<'de>> ValueSource<'de> for SeqValue<'_, A> {
    type Error = A::Error;
    fn value<T: Deserialize<'de>>(&mut self) -> Result<Option<T>, A::Error> {
        self.0.next_element()
    }
}

impl AmbientTable {
    /// Reads `key`'s value from `src`; `false` when a sequence has ended.
    fn read<'de, S: ValueSource<'de>>(&mut self, key: Key, src: &mut S) -> Result<bool, S::Error> {
        fn put<T>(slot: &mut T, v: Option<T>) -> bool {
            v.map(|v| *slot = v).is_some()
        }
        // Paths are read as strings (the messages of a string field), kept as paths.
        let path = |v: Option<Option<String>>| v.map(|p| p.map(PathBuf::from));
        Ok(match key {
            Key::Model => put(&mut self.model, src.value()?),
            Key::Color => put(&mut self.color, src.value()?),
            Key::Sky => put(&mut self.sky, src.value()?),
            Key::Ground => put(&mut self.ground, src.value()?),
            Key::Direction => put(&mut self.direction, src.value()?),
            Key::Coefficients => put(&mut self.coefficients, src.value()?),
            Key::Six(i) => put(&mut self.six[i], src.value()?),
            Key::Preset => put(&mut self.preset, src.value()?),
            Key::Environment => put(&mut self.environment, path(src.value()?)),
            Key::Resolution => put(&mut self.resolution, src.value()?),
            Key::MaxError => put(&mut self.max_error, src.value()?),
            Key::Costs => put(&mut self.costs, path(src.value()?)),
        })
    }
}

impl<'de> Deserialize<'de> for AmbientTable {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<AmbientTable, D::Error> {
        d.deserialize_struct("AmbientSpec", &NAMES, TableVisitor)
    }
}

struct TableVisitor;

impl<'de> Visitor<'de> for TableVisitor {
    type Value = AmbientTable;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("struct AmbientSpec")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<AmbientTable, A::Error> {
        let mut table = AmbientTable::default();
        let mut seen = [false; KEYS.len()];
        while let Some(i) = map.next_key_seed(KeySeed)? {
            let key = KEYS[i];
            if seen[i] {
                return Err(de::Error::duplicate_field(key.name()));
            }
            seen[i] = true;
            table.read(key, &mut MapValue(&mut map))?;
        }
        if !seen[0] {
            return Err(de::Error::missing_field(Key::Model.name()));
        }
        Ok(table)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<AmbientTable, A::Error> {
        let mut table = AmbientTable::default();
        for (i, key) in KEYS.into_iter().enumerate() {
            if !table.read(key, &mut SeqValue(&mut seq))? {
                return Err(de::Error::invalid_length(
                    i,
                    &"struct AmbientSpec with 17 elements",
                ));
            }
        }
        Ok(table)
    }
}

/// A key of the table by name → its index in [`KEYS`]; an unknown one is an error listing
/// them all.
struct KeySeed;

impl<'de> DeserializeSeed<'de> for KeySeed {
    type Value = usize;

    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<usize, D::Error> {
        d.deserialize_identifier(KeySeed)
    }
}

impl Visitor<'_> for KeySeed {
    type Value = usize;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("field identifier")
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<usize, E> {
        NAMES
            .iter()
            .position(|&n| n == v)
            .ok_or_else(|| E::unknown_field(v, &NAMES))
    }
}

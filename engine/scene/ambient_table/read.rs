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
use crate::scene::exact::Exact;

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
        // RGB triples and directions are read as exactly three numbers.
        fn exact3(v: Option<Option<Exact<3>>>) -> Option<Option<[f32; 3]>> {
            v.map(|v| v.map(|e| e.0))
        }
        // Paths are read as strings (the messages of a string field), kept as paths.
        let path = |v: Option<Option<String>>| v.map(|p| p.map(PathBuf::from));
        Ok(match key {
            Key::Model => put(&mut self.model, src.value()?),
            Key::Color => put(&mut self.color, exact3(src.value()?)),
            Key::Sky => put(&mut self.sky, exact3(src.value()?)),
            Key::Ground => put(&mut self.ground, exact3(src.value()?)),
            Key::Direction => put(&mut self.direction, exact3(src.value()?)),
            Key::Coefficients => put(
                &mut self.coefficients,
                src.value::<Option<Vec<Exact<3>>>>()?
                    .map(|v| v.map(|v| v.into_iter().map(|e| e.0).collect())),
            ),
            Key::Six(i) => put(&mut self.six[i], exact3(src.value()?)),
            Key::Preset => put(&mut self.preset, src.value()?),
            Key::Environment => put(&mut self.environment, path(src.value()?)),
            Key::Resolution => put(&mut self.resolution, src.value()?),
            Key::MaxError => put(&mut self.max_error, src.value()?),
            Key::Costs => put(&mut self.costs, path(src.value()?)),
            Key::Probes => put(&mut self.probes, src.value()?),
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
                    &"struct AmbientSpec with 18 elements",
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

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::scene::deserialize_toml;

    /// The `[ambient]` struct as serde derives it: the table of before, the oracle of the
    /// messages.
    #[allow(dead_code)]
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct AmbientSpec {
        model: String,
        color: Option<[f32; 3]>,
        sky: Option<[f32; 3]>,
        ground: Option<[f32; 3]>,
        direction: Option<[f32; 3]>,
        coefficients: Option<Vec<[f32; 3]>>,
        positive_x: Option<[f32; 3]>,
        negative_x: Option<[f32; 3]>,
        positive_y: Option<[f32; 3]>,
        negative_y: Option<[f32; 3]>,
        positive_z: Option<[f32; 3]>,
        negative_z: Option<[f32; 3]>,
        preset: Option<String>,
        environment: Option<String>,
        resolution: Option<i64>,
        max_error: Option<f64>,
        costs: Option<String>,
        probes: Option<super::super::ProbesTable>,
    }

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Derived {
        #[allow(dead_code)]
        ambient: Option<AmbientSpec>,
    }

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct ByKeys {
        ambient: Option<AmbientTable>,
    }

    /// Every kind of bad table gives the derived struct's error (field path, line, column,
    /// message), and good tables read their values.
    #[test]
    fn errors_are_the_derived_struct_s() {
        let bad = [
            "[ambient]\nmodel = \"sh9\"\ncolour = [1.0, 1.0, 1.0]\n",
            "[ambient]\ncolor = [1.0, 1.0, 1.0]\n",
            "[ambient]\nmodel = 3\n",
            "[ambient]\nmodel = \"x\"\npositive_x = \"red\"\n",
            "[ambient]\nmodel = \"x\"\nnegative_z = [1.0, 2.0]\n",
            "[ambient]\nmodel = \"x\"\nresolution = 1.5\n",
            "[ambient]\nmodel = \"x\"\ncoefficients = [[1.0, 2.0]]\n",
            "[ambient]\nmodel = \"x\"\nenvironment = 3\n",
            "[ambient]\nmodel = \"x\"\ncosts = [\"a\"]\n",
            "[ambient]\nmodel = \"x\"\nmax_error = \"big\"\n",
            "ambient = 3\n",
            "ambient = []\n",
            "ambient = [\"none\"]\n",
            "ambient = { model = \"none\", sky = \"x\" }\n",
            "ambient = { sky = [1.0, 1.0, 1.0] }\n",
            "[ambient]\nmodel = \"sh9\"\nprobes = 3\n",
            "[ambient]\nmodel = \"sh9\"\n[ambient.probes]\nmin = [0.0, 0.0, 0.0]\nsize = 2\n",
            "[ambient]\nmodel = \"sh9\"\n[ambient.probes]\ncounts = [1.5, 1, 1]\n",
        ];
        let file = Path::new("a.toml");
        for text in bad {
            let derived = deserialize_toml::<Derived>(text, file)
                .map(|_| ())
                .unwrap_err();
            let by_keys = deserialize_toml::<ByKeys>(text, file)
                .map(|_| ())
                .unwrap_err();
            assert_eq!(by_keys, derived, "{text}");
        }

        let text = "[ambient]\nmodel = \"six_direction\"\nnegative_y = [0.5, 0.25, 1.0]\nenvironment = \"e/sky.hdr\"\ncosts = \"s.json\"\nresolution = 9\nmax_error = 0.5\n";
        let t = deserialize_toml::<ByKeys>(text, file)
            .unwrap()
            .ambient
            .unwrap();
        assert_eq!(t.model, "six_direction");
        assert_eq!(t.six[3], Some([0.5, 0.25, 1.0]));
        assert_eq!(t.six.iter().flatten().count(), 1);
        assert_eq!(t.environment, Some(PathBuf::from("e/sky.hdr")));
        assert_eq!(t.costs, Some(PathBuf::from("s.json")));
        assert_eq!((t.resolution, t.max_error), (Some(9), Some(0.5)));
        assert_eq!((t.color, t.preset), (None, None));
    }
}

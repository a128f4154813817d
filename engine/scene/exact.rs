//! Fixed-length arrays read exactly: `[f32; N]` as serde derives it takes the first `N`
//! elements of a TOML array and drops the rest (the TOML deserializer does not check that a
//! sequence was read to its end), so `background = [0.9, 0.1, 0.1, 7]` would render with the
//! 7 dropped. These read every element and refuse too many as well as too few, with serde's
//! own message for an array (`invalid length 4, expected an array of length 3`), so the
//! error names the field (the path), the length found and the length expected.
#![forbid(unsafe_code)]

use std::fmt;
use std::marker::PhantomData;

use serde::de::{self, Deserializer, IgnoredAny, SeqAccess, Visitor};
use serde::Deserialize;

/// `[f32; N]`, exactly `N` numbers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Exact<const N: usize>(pub(crate) [f32; N]);

impl<'de, const N: usize> Deserialize<'de> for Exact<N> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<const N: usize>(PhantomData<[f32; N]>);
        impl<'de, const N: usize> Visitor<'de> for V<N> {
            type Value = Exact<N>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                write!(f, "an array of length {N}")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Exact<N>, A::Error> {
                let mut out = [0.0; N];
                for (i, slot) in out.iter_mut().enumerate() {
                    *slot = seq
                        .next_element()?
                        .ok_or_else(|| de::Error::invalid_length(i, &self))?;
                }
                let mut len = N;
                while seq.next_element::<IgnoredAny>()?.is_some() {
                    len += 1;
                }
                if len != N {
                    return Err(de::Error::invalid_length(len, &self));
                }
                Ok(Exact(out))
            }
        }
        d.deserialize_tuple(N, V::<N>(PhantomData))
    }
}

/// `#[serde(deserialize_with = "exact::array")]` for a `[f32; N]` field.
pub(crate) fn array<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f32; N], D::Error> {
    Exact::<N>::deserialize(d).map(|e| e.0)
}

/// `#[serde(default, deserialize_with = "exact::option")]` for an `Option<[f32; N]>` field.
pub(crate) fn option<'de, D: Deserializer<'de>, const N: usize>(
    d: D,
) -> Result<Option<[f32; N]>, D::Error> {
    Option::<Exact<N>>::deserialize(d).map(|o| o.map(|e| e.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Deserialize)]
    struct T {
        #[serde(default, deserialize_with = "option")]
        v: Option<[f32; 3]>,
    }

    fn read(text: &str) -> Result<Option<[f32; 3]>, String> {
        toml::from_str::<T>(text)
            .map(|t| t.v)
            .map_err(|e| e.message().to_string())
    }

    #[test]
    fn exactly_n_elements_are_accepted() {
        assert_eq!(read("v = [1.0, 2.0, 3.0]"), Ok(Some([1.0, 2.0, 3.0])));
        assert_eq!(read(""), Ok(None));
        assert_eq!(
            read("v = [1.0, 2.0, 3.0, 7.0]").unwrap_err(),
            "invalid length 4, expected an array of length 3"
        );
        assert_eq!(
            read("v = [1.0, 2.0]").unwrap_err(),
            "invalid length 2, expected an array of length 3"
        );
        // The message of serde's own `[f32; 3]` for too few, so errors read alike.
        #[derive(Deserialize)]
        struct Derived {
            #[allow(dead_code)]
            v: [f32; 3],
        }
        let derived = toml::from_str::<Derived>("v = [1.0, 2.0]").err().unwrap();
        assert_eq!(derived.message(), read("v = [1.0, 2.0]").unwrap_err());
    }
}

//! Fixed-length arrays of numbers in an input file, read whole. serde's own `[f64; N]`
//! reads N elements and drops what follows, so `clip = [0.5, 1.5, 99.0]` would run as
//! `[0.5, 1.5]`; these refuse an array of any other length, naming both lengths.
//! Use them as `#[serde(deserialize_with = "crate::fixed_array::exact")]`.

use serde::de::Error;
use serde::{Deserialize, Deserializer};

fn sized<E: Error, const N: usize>(v: Vec<f64>) -> Result<[f64; N], E> {
    let n = v.len();
    v.try_into().map_err(|_| E::custom(format!("expected an array of length {N} ({N} numbers), found {n}")))
}

/// `[f64; N]`: exactly N numbers.
pub fn exact<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
    sized(Vec::<f64>::deserialize(d)?)
}

/// `Option<[f64; N]>`: absent, or exactly N numbers.
pub fn exact_option<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<Option<[f64; N]>, D::Error> {
    Option::<Vec<f64>>::deserialize(d)?.map(sized).transpose()
}

/// `Vec<[f64; N]>`: a list whose every element is exactly N numbers.
pub fn exact_list<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<Vec<[f64; N]>, D::Error> {
    Vec::<Vec<f64>>::deserialize(d)?
        .into_iter()
        .enumerate()
        .map(|(i, v)| sized(v).map_err(|e: D::Error| D::Error::custom(format!("element {i}: {e}"))))
        .collect()
}

/// `Option<Vec<[f64; N]>>`.
pub fn exact_list_option<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<Option<Vec<[f64; N]>>, D::Error> {
    #[derive(Deserialize)]
    struct List<const N: usize>(#[serde(deserialize_with = "exact_list")] Vec<[f64; N]>);
    Ok(Option::<List<N>>::deserialize(d)?.map(|l| l.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Deserialize)]
    struct T {
        #[serde(deserialize_with = "exact")]
        pair: [f64; 2],
        #[serde(default, deserialize_with = "exact_option")]
        clip: Option<[f64; 2]>,
        #[serde(default, deserialize_with = "exact_list")]
        points: Vec<[f64; 3]>,
    }

    #[test]
    fn longer_and_shorter_arrays_are_refused() {
        let ok: T = toml::from_str("pair = [1, 2.5]\nclip = [0, 1]\npoints = [[1, 2, 3]]").unwrap();
        assert_eq!((ok.pair, ok.clip, ok.points), ([1.0, 2.5], Some([0.0, 1.0]), vec![[1.0, 2.0, 3.0]]));
        let err = |text: &str| toml::from_str::<T>(text).unwrap_err().to_string();
        assert!(err("pair = [1, 2, 3]").contains("expected an array of length 2 (2 numbers), found 3"));
        assert!(err("pair = [1]").contains("found 1"));
        assert!(err("pair = [1, 2]\nclip = [0.5, 1.5, 99.0]").contains("found 3"));
        assert!(err("pair = [1, 2]\npoints = [[1, 2, 3], [1, 2, 3, 4]]")
            .contains("element 1: expected an array of length 3 (3 numbers), found 4"));
    }
}

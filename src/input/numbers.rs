//! Fixed-length lists of numbers in a config, read exactly: TOML's own reading of `[f64; N]`
//! takes the first N and drops the rest, so a seventh number of a twist would vanish unsaid.

use serde::Deserialize;

/// Exactly `N` numbers.
pub fn exactly<'de, D: serde::Deserializer<'de>, const N: usize>(
    d: D,
) -> Result<[f64; N], D::Error> {
    let v: Vec<f64> = Vec::deserialize(d)?;
    sized(v)
}

/// Exactly `N` numbers, if the key is given.
pub fn exactly_if_given<'de, D: serde::Deserializer<'de>, const N: usize>(
    d: D,
) -> Result<Option<[f64; N]>, D::Error> {
    let v: Option<Vec<f64>> = Option::deserialize(d)?;
    v.map(sized).transpose()
}

fn sized<E: serde::de::Error, const N: usize>(v: Vec<f64>) -> Result<[f64; N], E> {
    <[f64; N]>::try_from(v.as_slice())
        .map_err(|_| E::custom(format!("{} numbers where exactly {N} are taken", v.len())))
}

#[cfg(test)]
mod tests {
    #[derive(Debug, serde::Deserialize)]
    struct T {
        #[serde(deserialize_with = "super::exactly")]
        twist: [f64; 6],
    }

    #[test]
    fn one_number_too_many_or_too_few_is_refused() {
        let e = toml::from_str::<T>("twist = [0, 0, 0, 0, 0, 0, 1]").unwrap_err();
        assert!(
            e.to_string()
                .contains("7 numbers where exactly 6 are taken"),
            "{e}"
        );
        let e = toml::from_str::<T>("twist = [0, 0]").unwrap_err();
        assert!(
            e.to_string()
                .contains("2 numbers where exactly 6 are taken"),
            "{e}"
        );
        let t: T = toml::from_str("twist = [1, 2, 3, 4, 5, 6]").unwrap();
        assert_eq!(t.twist, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    }
}

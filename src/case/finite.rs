//! Every number a case or material file gives must be finite: `nan`, `inf` and `-inf` are
//! refused before anything reads the file's values, whichever key holds them (so a key
//! with a default, or one that overrides a material file, cannot take one either).

/// The key path of the first non-finite float in `text` (TOML) and its value, e.g.
/// `("materials[0].viscosity", NaN)`; None when every float is finite or the text does not
/// parse (the typed parse reports that).
pub fn first_non_finite(text: &str) -> Option<(String, f64)> {
    let table: toml::Table = toml::from_str(text).ok()?;
    walk_table(&table, "")
}

fn walk_table(t: &toml::Table, prefix: &str) -> Option<(String, f64)> {
    t.iter().find_map(|(k, v)| {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        walk(v, path)
    })
}

fn walk(v: &toml::Value, path: String) -> Option<(String, f64)> {
    match v {
        toml::Value::Float(f) if !f.is_finite() => Some((path, *f)),
        toml::Value::Table(t) => walk_table(t, &path),
        toml::Value::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, v)| walk(v, format!("{path}[{i}]"))),
        _ => None,
    }
}

/// The message for a non-finite `value`.
pub fn message(value: f64) -> String {
    format!("expected a finite number, got {value}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_the_key_of_the_first_non_finite_float() {
        let t = "a = 1.0\n[[m]]\nx = 2.0\n[[m]]\ny = [1.0, -inf]\n";
        let (k, v) = first_non_finite(t).unwrap();
        assert_eq!(k, "m[1].y[1]");
        assert_eq!(v, f64::NEG_INFINITY);
        assert!(first_non_finite("a = nan").unwrap().1.is_nan());
        assert_eq!(first_non_finite("a = 1e308\nb = [[1.0]]"), None);
    }
}

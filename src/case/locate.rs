//! Best-effort key path (`solver.cfl_factor`, `fluid[1].min`) of a TOML error,
//! recovered from its span: the last table header before it plus the key of
//! its line. Used only to name the field in messages; never panics.

/// The key path of the entry `e` points at, if it can be told.
pub(super) fn error_field(text: &str, e: &toml::de::Error) -> Option<String> {
    let span = e.span()?;
    // serde's "missing field `x`" / our "unknown field `x` for ..." name the key.
    let named = ["missing field `", "unknown field `"]
        .iter()
        .find_map(|p| e.message().strip_prefix(p))
        .and_then(|rest| rest.split_once('`'))
        .map(|(key, _)| key);
    if span.is_empty() && span.start == 0 {
        return named.map(str::to_string); // the document root
    }
    let (table, key) = locate(text, span.start)?;
    let key = key.or_else(|| {
        let named = named?;
        let last = table.as_deref()?.rsplit('.').next()?;
        (last != named).then(|| named.to_string())
    });
    match (table, key) {
        (Some(t), Some(k)) => Some(format!("{t}.{k}")),
        (t, k) => t.or(k),
    }
}

/// The table path and the key of the line holding byte `offset`.
fn locate(text: &str, offset: usize) -> Option<(Option<String>, Option<String>)> {
    let before = text.get(..offset)?;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let line = text[line_start..].lines().next().unwrap_or("");
    let on_header = header(line).is_some();
    let scan_end = line_start + if on_header { line.len() } else { 0 };
    let mut table = None;
    let mut counts: Vec<(String, usize)> = Vec::new();
    let mut key = None;
    for line in text[..scan_end].lines() {
        match header(line) {
            Some((name, true)) => {
                let n = match counts.iter_mut().find(|(k, _)| *k == name) {
                    Some((_, n)) => {
                        *n += 1;
                        *n
                    }
                    None => {
                        counts.push((name.clone(), 0));
                        0
                    }
                };
                table = Some(format!("{name}[{n}]"));
                key = None;
            }
            Some((name, false)) => {
                table = Some(name);
                key = None;
            }
            // Remember a key whose array value continues on later lines.
            None => match line_key(line) {
                Some((k, v)) if v.matches('[').count() > v.matches(']').count() => key = Some(k),
                Some(_) => key = None,
                None => {}
            },
        }
    }
    if on_header {
        return Some((table, None));
    }
    let key = line_key(line).map(|(k, _)| k).or(key);
    Some((table, key))
}

/// `(key, value text)` of a `key = value` line.
fn line_key(line: &str) -> Option<(String, &str)> {
    let (k, v) = line.split_once('=')?;
    let k = k.trim();
    let ok = !k.is_empty() && k.chars().all(is_key_char);
    ok.then(|| (k.to_string(), v))
}

/// `Some((name, is_array))` if `line` is a `[table]` or `[[array]]` header.
fn header(line: &str) -> Option<(String, bool)> {
    let t = line.trim();
    let (inner, rest, array) = if let Some(r) = t.strip_prefix("[[") {
        let (inner, rest) = r.split_once("]]")?;
        (inner, rest, true)
    } else {
        let (inner, rest) = t.strip_prefix('[')?.split_once(']')?;
        (inner, rest, false)
    };
    let (inner, rest) = (inner.trim(), rest.trim());
    let ok = !inner.is_empty()
        && inner.chars().all(is_key_char)
        && (rest.is_empty() || rest.starts_with('#'));
    ok.then(|| (inner.to_string(), array))
}

fn is_key_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.' | '"' | '\'' | ' ')
}

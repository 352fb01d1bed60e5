//! The documents quote what the committed reports say, and say how things are: the README's
//! headline table and `docs/verification.md`'s values are regenerated here from
//! `reports/*/summary.json`, and no document or source file names the periods or the
//! tracker of its own development.

use std::path::Path;

fn summary(level: &str) -> serde_json::Value {
    let p = format!("reports/{level}/summary.json");
    serde_json::from_str(&std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{p}: {e}")))
        .unwrap()
}

#[test]
fn readme_headline_is_the_committed_reports() {
    let (coarse, paper) = (summary("coarse"), summary("paper"));
    let table = splat::report::write::headline(&[("coarse", &coarse), ("paper", &paper)]);
    let readme = std::fs::read_to_string("README.md").unwrap();
    assert!(
        readme.contains(&table),
        "README.md does not quote the committed reports' headline; it should read:\n{table}"
    );
    let n = readme.lines().count();
    assert!(n <= 250, "README.md has {n} lines");
}

#[test]
fn verification_values_are_the_committed_reports() {
    let table = splat::report::write::verification_table(&summary("coarse"));
    let doc = std::fs::read_to_string("docs/verification.md").unwrap();
    assert!(
        doc.contains(&table),
        "docs/verification.md does not quote reports/coarse; it should read:\n{table}"
    );
}

/// Files under `dir` with extension `ext`, recursively.
fn files(dir: &Path, ext: &str, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            files(&p, ext, out);
        } else if p.extension().is_some_and(|x| x == ext) {
            out.push(p);
        }
    }
}

#[test]
fn documents_and_sources_say_how_things_are() {
    let mut paths = vec![Path::new("README.md").to_path_buf()];
    files(Path::new("docs"), "md", &mut paths);
    files(Path::new("src"), "rs", &mut paths);
    files(Path::new("crates"), "rs", &mut paths);
    files(Path::new("tests"), "rs", &mut paths);
    files(Path::new("benches"), "rs", &mut paths);
    files(Path::new("cases"), "toml", &mut paths);
    files(Path::new("reference"), "toml", &mut paths);
    paths.push(Path::new("CHANGELOG.md").to_path_buf());
    // This file names the words it looks for.
    paths.retain(|p| !p.ends_with("tests/docs.rs"));
    let word = |text: &str, w: &str| {
        text.to_lowercase()
            .split(|c: char| !c.is_alphanumeric())
            .any(|t| t == w)
    };
    for p in paths {
        let text = std::fs::read_to_string(&p).unwrap();
        for w in ["session", "sessions"] {
            assert!(!word(&text, w), "{} says '{w}'", p.display());
        }
        let lower = text.to_lowercase();
        let tracker = lower.match_indices("issue ").any(|(i, _)| {
            lower[i + 6..]
                .chars()
                .next()
                .is_some_and(|c| c.is_ascii_digit())
        });
        assert!(!tracker, "{} names a tracker issue by number", p.display());
    }
}

//! `splat --help` and every subcommand's `--help`: one line per option, saying its default.

use std::process::Command;

fn help(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_splat"))
        .args(args)
        .arg("--help")
        .output()
        .unwrap();
    assert!(out.status.success(), "{args:?} --help failed");
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn every_option_is_one_line_with_its_default() {
    let top = help(&[]);
    for sub in ["run", "reproduce", "report", "check", "bench"] {
        assert!(top.contains(sub), "splat --help lists {sub}");
        let text = help(&[sub]);
        let options: Vec<&str> = text
            .lines()
            .skip_while(|l| !l.starts_with("Options:"))
            .skip(1)
            .filter(|l| l.trim_start().starts_with('-'))
            .collect();
        assert!(!options.is_empty(), "{sub} --help lists options");
        for l in &options {
            // The option, at least two spaces, then what it does.
            let rest = l.trim_start().split_once("  ").map(|(_, r)| r.trim());
            assert!(
                rest.is_some_and(|r| !r.is_empty()),
                "{sub}: '{l}' has no description on its line"
            );
            // An option that takes a value says its default (or what happens without it).
            if l.contains('<') && !l.contains("<NAMES>") && !l.contains("<K/N>") {
                assert!(l.contains("default"), "{sub}: '{l}' gives no default");
            }
        }
    }
}

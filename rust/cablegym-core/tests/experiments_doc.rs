//! docs/environment.md's two tables of the seed's experiments are what the `experiments` binary
//! prints: a change to the metrics or the controllers shows here until the tables are pasted
//! anew.

use std::process::Command;

/// The table rows `experiments ARGS` prints.
fn table(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_experiments"))
        .args(args)
        .output()
        .expect("the experiments binary runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).expect("UTF-8 output");
    let rows: Vec<&str> = text.lines().filter(|l| l.starts_with('|')).collect();
    assert_eq!(
        rows.len(),
        2 + 3 * 4 * 3,
        "header, rule, 3 tasks × 4 controllers × 3 masses"
    );
    rows.join("\n")
}

#[test]
fn the_docs_tables_of_the_seeds_experiments_are_the_binarys_output() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/environment.md");
    let docs = std::fs::read_to_string(path).expect("docs/environment.md");
    for args in [&[][..], &["--plant", "elastic"][..]] {
        assert!(
            docs.contains(&table(args)),
            "docs/environment.md's table differs from `cargo run --release -p cablegym-core \
             --bin experiments -- {}`: paste its output there",
            args.join(" ")
        );
    }
}

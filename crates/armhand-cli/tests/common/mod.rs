//! Helpers shared by the CLI's test files.

/// A message without a seam: no run of spaces inside a line (a wrapped string literal whose
/// continuation kept its indentation reads "wait for it to                finish"); a
/// TOML error's source excerpt is layout, not a seam.
pub fn assert_no_seam(e: &str) {
    for line in e.lines() {
        // A TOML error's excerpt (`3 | kp = …`, `  |   ^^^`) keeps its columns.
        let t = line.trim();
        let excerpt = t.starts_with('|')
            || t.split_once(" |")
                .is_some_and(|(n, _)| n.bytes().all(|c| c.is_ascii_digit()));
        assert!(excerpt || !t.contains("  "), "a run of spaces in: {line:?}");
    }
}

//! A subscriber test running in a child process: wait for it and read its summary line.

use std::process::Child;

/// Wait for `child` (a subscriber started with piped stdout), require that it succeeded and
/// return its `RECEIVED …` summary, from the word `RECEIVED` to the end of that line.
pub fn received_summary(child: Child) -> String {
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "subscriber failed:\n{stdout}");
    stdout
        .lines()
        .find_map(|l| l.find("RECEIVED").map(|i| l[i..].to_string()))
        .unwrap_or_else(|| panic!("no summary from the subscriber:\n{stdout}"))
}

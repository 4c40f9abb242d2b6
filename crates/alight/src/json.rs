//! One JSON object on stdout, as `--json` promises.

/// Print `value` as one line of JSON; false (after a message on stderr) if it cannot be encoded.
pub fn print_line(value: &impl serde::Serialize) -> bool {
    match serde_json::to_string(value) {
        Ok(text) => {
            println!("{text}");
            true
        }
        Err(e) => {
            eprintln!("error: cannot write JSON: {e}");
            false
        }
    }
}

//! One JSON object on stdout, as `--json` promises.

use serde::Serialize;

/// Print `value` as one line of JSON; false (after a message on stderr) if it cannot be encoded.
/// `value` carries its own `schema_version` (the trial reports, the campaign summary).
pub fn print_line(value: &impl Serialize) -> bool {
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

/// `value`'s fields preceded by `schema_version` (alight's JSON schema version).
#[derive(Serialize)]
pub struct Versioned<'a, T: Serialize> {
    schema_version: u32,
    #[serde(flatten)]
    value: &'a T,
}

/// Print `value` (a JSON object) with the `schema_version` field first.
pub fn print_versioned(value: &impl Serialize) -> bool {
    print_line(&Versioned {
        schema_version: alight_harness::SCHEMA_VERSION,
        value,
    })
}

/// [`print_versioned`] as a command's exit: success, or failure when it cannot be encoded.
pub fn exit_versioned(value: &impl Serialize) -> std::process::ExitCode {
    if print_versioned(value) {
        std::process::ExitCode::SUCCESS
    } else {
        std::process::ExitCode::FAILURE
    }
}

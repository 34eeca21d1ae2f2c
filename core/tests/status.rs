//! The one status table against its page: docs/contracts/status-codes.md shows `TABLE` row for
//! row, rendered here, so the page cannot drift from the code.

use lingo_core::status::{Class, TABLE};

fn class_name(c: Class) -> &'static str {
    match c {
        Class::Success => "success",
        Class::BadInput => "bad input",
        Class::Failure => "failure",
        Class::Misuse => "misuse",
        Class::Internal => "internal",
        Class::Unsure => "unsure",
        _ => "unknown",
    }
}

fn cell<T: ToString>(v: Option<T>) -> String {
    v.map_or_else(|| "-".to_string(), |v| v.to_string())
}

/// The markdown table of `TABLE`, as the page shows it.
fn rendered() -> String {
    let mut s = String::from(
        "| status | name | class | exit | wire byte | IPC code | C status |\n|---|---|---|---|---|---|---|\n",
    );
    for r in &TABLE {
        s.push_str(&format!(
            "| `{:?}` | `{}` | {} | {} | {} | {} | {} |\n",
            r.status,
            r.name,
            class_name(r.class),
            r.class.exit_code(),
            cell(r.wire),
            cell(r.ipc),
            cell(r.c)
        ));
    }
    s
}

#[test]
fn status_codes_doc_is_the_table() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/contracts/status-codes.md");
    let page = std::fs::read_to_string(path).expect("docs/contracts/status-codes.md");
    let table = rendered();
    assert!(
        page.contains(&table),
        "docs/contracts/status-codes.md does not show the status table as it is; the table is:\n{table}"
    );
}

#[test]
fn the_serial_rows_are_appended_with_their_numbers() {
    // Issue 38 appended these rows after `internal`; the numbers of every earlier row are
    // unchanged (the page test above pins them all).
    let at = TABLE.iter().position(|r| r.name == "internal").unwrap() + 1;
    let tail: Vec<(&str, Option<u8>)> =
        TABLE[at..at + 6].iter().map(|r| (r.name, r.wire)).collect();
    assert_eq!(
        tail,
        [
            ("frame-crc", Some(48)),
            ("frame-encoding", Some(49)),
            ("frame-too-long", Some(50)),
            ("device-reset", Some(51)),
            ("device-unreachable", None),
            ("device-timeout", None),
        ]
    );
    // Then issue 36's low-confidence, a tool's refusal only.
    assert_eq!(TABLE[at + 6..].iter().map(|r| r.name).collect::<Vec<_>>(), ["low-confidence"]);
}

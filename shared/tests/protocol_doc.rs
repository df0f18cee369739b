//! docs/protocol.md against the code: the tables a reader trusts must say what the code does.
use myogrip_shared::protocol::Incompatibility;

fn protocol_md() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/protocol.md");
    std::fs::read_to_string(path).expect("docs/protocol.md is readable")
}

#[test]
fn the_incompatibility_table_lists_every_code_with_its_words() {
    let doc = protocol_md();
    let rows: Vec<Vec<String>> = doc
        .lines()
        .filter(|l| l.starts_with('|'))
        .map(|l| l.split('|').map(|c| c.trim().to_owned()).collect())
        .collect();
    for reason in Incompatibility::ALL {
        let code = reason.code().to_string();
        let name = format!("{reason:?}");
        let row = rows
            .iter()
            .find(|r| r.get(1) == Some(&code) && r.get(2) == Some(&name))
            .unwrap_or_else(|| panic!("docs/protocol.md has no row `| {code} | {name} | …`"));
        assert_eq!(
            row.get(3).map(String::as_str),
            Some(reason.description()),
            "{name}"
        );
    }
}

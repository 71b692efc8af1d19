//! The lowered netlist of every program in `programs/`, as RON snapshots.
//! Adding a program adds a snapshot; a changed lowering shows up as a diff.

#[test]
fn every_program_lowers_to_its_snapshot() {
    insta::glob!("../../programs", "*.tr", |path: &std::path::Path| {
        let text = std::fs::read_to_string(path).expect("program readable");
        let netlist = trc_lower::compile(&text, None)
            .unwrap_or_else(|d| panic!("{} does not compile: {d:?}", path.display()));
        // The netlist must survive its own file format unchanged.
        let ron = netlist.to_ron();
        let back = trc_ir::Netlist::from_text(&ron).expect("RON netlist reads back");
        assert_eq!(back, netlist, "RON round trip of {}", path.display());
        let json = netlist.to_json();
        let back = trc_ir::Netlist::from_text(&json).expect("JSON netlist reads back");
        assert_eq!(back, netlist, "JSON round trip of {}", path.display());
        let name = path
            .file_stem()
            .expect("file name")
            .to_string_lossy()
            .into_owned();
        insta::with_settings!({ snapshot_suffix => name, prepend_module_to_snapshot => false }, {
            insta::assert_snapshot!("netlist", ron);
        });
    });
}

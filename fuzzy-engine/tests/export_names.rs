//! What `formats::export` writes, its own importer reads: names a format cannot hold are
//! refused when exporting, not found later when the file is read (issue 14).

use std::path::Path;

use fuzzy_engine::formats::{export, import_str, Format};
use fuzzy_engine::load_str;

fn park_with(from: &str, to: &str) -> fuzzy_engine::System {
    let text = std::fs::read_to_string("../rulesets/park.ron").expect("park.ron");
    // A centroid, so that MATLAB's FIS can carry it (see the last test).
    let text = text.replace(from, to).replace(
        "defuzzifier: WeightedAverage",
        "defuzzifier: Centroid(resolution: 1001)",
    );
    load_str(&text, Path::new("park.ron"))
        .expect("a valid RON ruleset")
        .system
}

#[test]
fn an_fll_export_refuses_names_fll_cannot_hold() {
    for (name, why) in [
        (
            "N B",
            "is not an FLL name: use letters, digits, '_' and '.' only",
        ),
        ("N-B", "is not an FLL name"),
        ("if", "is a word of FLL's rules; rename it"),
        ("very", "is a word of FLL's rules"),
    ] {
        let system = park_with("\"NB\"", &format!("\"{name}\""));
        let e = export(&system, Format::Fll).expect_err(name);
        let text = e.to_string();
        assert!(
            text.contains(&format!("term of input EOD '{name}' ")) && text.contains(why),
            "{name}: {text}"
        );
    }
}

#[test]
fn every_export_reads_back_or_is_refused() {
    // A space is fine in a FIS name (quoted); a quote is not.
    let spaced = park_with("\"NB\"", "\"N B\"");
    let fis = export(&spaced, Format::Fis).expect("FIS quotes its names");
    let back = import_str(&fis, Format::Fis, Path::new("back.fis")).expect("reads back");
    assert!(back.system.inputs[0].terms.iter().any(|t| t.name == "N B"));
    let quoted = park_with("\"NB\"", "\"N'B\"");
    let e = export(&quoted, Format::Fis).expect_err("a quote inside a quoted name");
    assert!(
        e.to_string().contains("the file would not read back"),
        "{e}"
    );
    // The shipped rulesets average their terms' peaks (eq 3-5), which neither FLL (where
    // WeightedAverage is per rule) nor MATLAB's FIS can say: both refuse, by name.
    for file in ["../rulesets/park.ron", "../rulesets/park-list.ron"] {
        let text = std::fs::read_to_string(file).expect("ruleset");
        let system = load_str(&text, Path::new(file)).expect("loads").system;
        let e = export(&system, Format::Fll).expect_err("peaks in FLL");
        assert!(
            e.to_string().contains(
                "output 'CTE' averages its terms' peaks over their aggregated activations"
            ),
            "{e}"
        );
        let centroid = park_with("\"NB\"", "\"NB\"");
        let out = export(&centroid, Format::Fll).expect("a centroid exports");
        import_str(&out, Format::Fll, Path::new("x")).expect("reads back");
        let e = export(&system, Format::Fis).expect_err("wtaver in a Mamdani FIS");
        assert!(
            e.to_string().contains(
                "output 'CTE' is a Mamdani output defuzzified by a weighted average, which MATLAB accepts only in Sugeno systems"
            ),
            "{e}"
        );
    }
}

//! `freqstudy report DIR`: one self-contained HTML page per study run — what an engineer
//! attaches to a review. It is assembled from the files `run` wrote under `DIR/<study>/`
//! (summary, expects, event log, SVG plots inlined, the study's source), so a report can be
//! made again from a run's outputs without running anything.

use crate::source::SourceMap;
use std::fmt::Write;
use std::io;
use std::path::{Path, PathBuf};

/// Name of the copy of the study's source files `run` keeps beside its outputs.
pub const SOURCE_FILE: &str = "source.study";

/// The study's source files as `run` saves them: each file with a `# file: NAME` header.
pub fn sources_text(sources: &SourceMap) -> String {
    let mut s = String::new();
    for i in 0..sources.len() {
        let f = sources.file(crate::source::FileId(i as u32));
        let _ = writeln!(s, "# file: {}\n{}", f.name, f.text.trim_end());
        s.push('\n');
    }
    s
}

/// The files of a [`sources_text`] again, as (name, text), in order.
pub fn sources_of_text(text: &str) -> Vec<(String, String)> {
    let mut files: Vec<(String, String)> = Vec::new();
    for line in text.lines() {
        match (line.strip_prefix("# file: "), files.last_mut()) {
            (Some(name), _) => files.push((name.to_string(), String::new())),
            (None, Some((_, body))) => {
                body.push_str(line);
                body.push('\n');
            }
            (None, None) => {}
        }
    }
    files
}

/// Writes `DIR/<study>/report.html` for every study directory under `dir` (one holding a
/// `summary.csv`); returns the pages written.
pub fn write_reports(dir: &Path) -> io::Result<Vec<PathBuf>> {
    let mut studies: Vec<PathBuf> =
        std::fs::read_dir(dir)?.flatten().map(|e| e.path()).filter(|p| p.join("summary.csv").is_file()).collect();
    studies.sort();
    let mut written = Vec::new();
    for d in studies {
        let name = d.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        // A run swapping the directory in meanwhile would drop the page: wait for none.
        let _lock = super::transaction::lock(dir, &name)?;
        let page = d.join("report.html");
        super::write_atomic(&page, page_of(&d)?.as_bytes())?;
        written.push(page);
    }
    Ok(written)
}

/// The page of one study directory.
pub fn page_of(d: &Path) -> io::Result<String> {
    let name = d.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let read = |f: &str| std::fs::read_to_string(d.join(f));
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{0} — freqstudy</title>\n<style>{STYLE}</style></head>\n<body>\n<h1>Study {0}</h1>\n",
        escape(&name)
    );
    section_table(&mut h, "Summary", "summary", &read("summary.csv")?);
    if let Ok(expects) = read("expects.csv")
        && expects.lines().count() > 1
    {
        section_table(&mut h, "Expectations", "expects", &expects);
    }
    let mut svgs: Vec<PathBuf> = std::fs::read_dir(d)?
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "svg"))
        .collect();
    svgs.sort();
    if !svgs.is_empty() {
        h.push_str("<h2>Plots</h2>\n");
        for p in &svgs {
            let svg = std::fs::read_to_string(p)?;
            let stem = p.file_stem().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            let _ = writeln!(
                h,
                "<figure class=\"plot\" id=\"plot-{0}\">{1}<figcaption>{0}.svg</figcaption></figure>",
                escape(&stem),
                strip_xml_header(&svg)
            );
        }
    }
    if let Ok(flow) = read("flow_buses.csv") {
        section_table(&mut h, "Power flow", "flow", &flow);
    }
    if let Some(ops) = operations_table(d)? {
        section_table(&mut h, "Load shed and trips", "operations", &ops);
    }
    if let Ok(log) = read("log.csv") {
        section_table(&mut h, "Events and limit switches", "log", &log);
    }
    if let Ok(src) = read(SOURCE_FILE) {
        let _ = writeln!(h, "<h2>Study source</h2>\n<pre class=\"source\">{}</pre>", escape(&src));
    }
    h.push_str(
        "<footer>Written by freqstudy from the outputs of <code>freqstudy run</code>.</footer>\n</body></html>\n",
    );
    Ok(h)
}

/// Every case's `<case>.events.csv` as one table with a `case` column; none without such files.
fn operations_table(d: &Path) -> std::io::Result<Option<String>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(d)?
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.file_name().is_some_and(|n| n.to_string_lossy().ends_with(".events.csv")))
        .collect();
    if files.is_empty() {
        return Ok(None);
    }
    files.sort();
    let mut table = String::from("case,t,relay,stage,element,mw_shed\n");
    for f in &files {
        let name = f.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let case = name.trim_end_matches(".events.csv");
        for row in std::fs::read_to_string(f)?.lines().skip(1).filter(|l| !l.is_empty()) {
            let _ = writeln!(table, "{case},{row}");
        }
    }
    Ok(Some(table))
}

/// A CSV as an HTML table (first line the header): headers with their units, numbers at
/// engineering precision (docs/metrics.md, "Printed precision").
fn section_table(h: &mut String, title: &str, id: &str, csv: &str) {
    let mut lines = csv.lines();
    let _ = writeln!(h, "<h2>{title}</h2>\n<table id=\"{id}\">");
    let mut result = None;
    if let Some(head) = lines.next() {
        h.push_str("<thead><tr>");
        let names = split_csv(head);
        for name in &names {
            let _ = write!(h, "<th>{}</th>", escape(&with_unit(name)));
        }
        h.push_str("</tr></thead><tbody>\n");
        result = names.iter().position(|c| c == "result");
    }
    for l in lines.filter(|l| !l.is_empty()) {
        let cells = split_csv(l);
        let failed = result.is_some_and(|k| cells.get(k).is_some_and(|c| c == "FAIL"));
        let fail = if failed { " class=\"fail\"" } else { "" };
        let _ = write!(h, "<tr{fail}>");
        for c in &cells {
            let _ = write!(h, "<td>{}</td>", escape(&readable(c)));
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</tbody></table>\n");
}

/// A column name with its unit where the name fixes it (times, MW, the power flow's columns);
/// the values in a channel's unit are read with the table's `unit` column.
fn with_unit(name: &str) -> String {
    let unit = match name {
        "t" | "settling_time" => "s",
        n if n.starts_with("t_") => "s",
        n if n.starts_with("rocof") => "unit/s",
        "frequency_response" => "MW/0.1 Hz",
        n if n.ends_with("_mw") || n == "mw_shed" => "MW",
        "v" => "pu",
        "angle_deg" => return "angle (deg)".into(),
        _ => return name.into(),
    };
    format!("{name} ({unit})")
}

/// A cell as a reader wants it: a number with more than [`super::text::SIGNIFICANT`]
/// significant digits (a value written with ten, a located time `0.841493334`) at engineering
/// precision ([`super::text::eng`], round-off as 0), `NaN` as `n/a`; anything else (names,
/// grid times, counts) as written.
fn readable(cell: &str) -> String {
    match cell.parse::<f64>() {
        Ok(v) if v.is_nan() => "n/a".into(),
        Ok(v) if v.is_finite() && significant_digits(cell) > super::text::SIGNIFICANT => super::text::eng(v),
        _ => cell.to_string(),
    }
}

/// The significant digits of a number as written (`0.0049600` has 5, `-2.945e-2` 4).
fn significant_digits(cell: &str) -> usize {
    let mantissa = cell.split(['e', 'E']).next().unwrap_or_default();
    let digits: String = mantissa.chars().filter(char::is_ascii_digit).collect();
    digits.trim_start_matches('0').len()
}

/// Fields of one CSV line (quotes as `csv_out::field` writes them).
fn split_csv(line: &str) -> Vec<String> {
    let (mut out, mut cur, mut quoted) = (Vec::new(), String::new(), false);
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    out.push(cur);
    out
}

pub(crate) fn strip_xml_header(svg: &str) -> &str {
    svg.find("<svg").map_or(svg, |i| &svg[i..])
}

pub(crate) fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

pub(crate) const STYLE: &str = "body{font-family:system-ui,sans-serif;margin:2em auto;max-width:72em;color:#222}\
table{border-collapse:collapse;font-size:0.85em;margin-bottom:1.5em}\
th,td{border:1px solid #ccc;padding:0.2em 0.5em;text-align:right}th{background:#f0f0f0}\
td:first-child,td:nth-child(2),.text{text-align:left}tr.fail td{background:#fdd}\
figure.plot{margin:1em 0}figure.plot svg{max-width:100%;height:auto}\
pre.source{background:#f8f8f8;border:1px solid #ddd;padding:1em;overflow-x:auto;font-size:0.85em}\
footer{color:#888;font-size:0.8em;margin-top:2em}";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_kept_source_reads_back_as_its_files() {
        let mut sources = SourceMap::new();
        sources.add("a.study", "a.study", "use \"b.study\"\nstudy s {}\n");
        sources.add("b.study", "b.study", "# a comment\ngenerator G {}\n");
        let files = sources_of_text(&sources_text(&sources));
        let names: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, ["a.study", "b.study"]);
        assert_eq!(files[0].1.trim_end(), "use \"b.study\"\nstudy s {}");
        assert_eq!(files[1].1.trim_end(), "# a comment\ngenerator G {}");
    }

    #[test]
    fn csv_fields_and_html_are_escaped() {
        assert_eq!(split_csv("a,\"b,c\",\"d\"\"e\""), vec!["a", "b,c", "d\"e"]);
        assert_eq!(escape("<a & \"b\">"), "&lt;a &amp; &quot;b&quot;&gt;");
        assert_eq!(strip_xml_header("<?xml version=\"1.0\"?>\n<svg x>"), "<svg x>");
    }

    #[test]
    fn report_cells_are_at_engineering_precision_and_headers_carry_units() {
        assert_eq!(readable("-4.959986198e-3"), "-0.0049600");
        assert_eq!(readable("3.362241041e-14"), "0");
        assert_eq!(readable("NaN"), "n/a");
        assert_eq!(readable("2.92"), "2.92");
        assert_eq!(readable("8.695977644"), "8.6960");
        assert_eq!(readable("40"), "40");
        assert_eq!(readable("0"), "0");
        assert_eq!(readable("CHRF_G1"), "CHRF_G1");
        assert_eq!(with_unit("t_nadir"), "t_nadir (s)");
        assert_eq!(with_unit("settling_time"), "settling_time (s)");
        assert_eq!(with_unit("power_lost_mw"), "power_lost_mw (MW)");
        assert_eq!(with_unit("frequency_response"), "frequency_response (MW/0.1 Hz)");
        assert_eq!(with_unit("nadir"), "nadir");
    }
}

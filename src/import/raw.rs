//! Reading a PSS/E RAW file (revisions 32 to 35) into plain records.
//!
//! Only what the study language can hold is kept: case identification, buses, loads, fixed and
//! switched shunts, generators, non-transformer branches, system switching devices (v34+) and
//! two- and three-winding transformers. Every other section is counted so that the importer
//! can say what it left out. Record layouts by revision (field positions counted from 0):
//!
//! | record | 32, 33 | 34 | 35 |
//! |---|---|---|---|
//! | bus | `I NAME BASKV IDE AREA ZONE OWNER VM VA …` | same | same |
//! | load | `I ID STATUS AREA ZONE PL QL IP IQ YP YQ …` | same | same |
//! | fixed shunt | `I ID STATUS GL BL` | same | same |
//! | generator | `I ID PG QG QT QB VS IREG MBASE ZR ZX RT XT GTAP STAT RMPCT PT PB …` | same, NREG last | `NREG` after `IREG`, `BASLOD` after `PB` |
//! | branch | `I J CKT R X B RATEA RATEB RATEC GI BI GJ BJ ST …` | `I J CKT R X B NAME RATE1…RATE12 GI BI GJ BJ STAT …` | as 34 |
//! | switching device | — | `I J CKT X RATE1…RATE12 STAT NSTAT MET STYPE NAME` | as 34 |
//! | transformer, line 1 | `I J K CKT CW CZ CM MAG1 MAG2 NMETR NAME STAT …` | same | same |
//! | transformer, line 2 | `R1-2 X1-2 SBASE1-2 [R2-3 X2-3 SBASE2-3 R3-1 X3-1 SBASE3-1 VMSTAR ANSTAR]` | same | same |
//! | winding lines | `WINDV NOMV ANG …` (2W winding 2: `WINDV2 NOMV2`) | same | same |
//! | switched shunt | `I MODSW ADJM STAT VSWHI VSWLO SWREM RMPCT RMIDNT BINIT …` | same, NREG last | `I ID MODSW ADJM STAT VSWHI VSWLO SWREG NREG RMPCT RMIDNT BINIT …` |
//!
//! Sections follow each other in the revision's order, each ended by a record `0`, and are
//! read by position, as PSS/E reads them: the end record's comment (`0 / END OF BUS DATA,
//! BEGIN LOAD DATA`) is a comment. When it names a section other than the one its position
//! gives, the file is refused (the data would be misread by one of the two). `Q` ends the data.
//! Revisions 34 and 35 start with a system-wide data section (solution parameters, ignored);
//! `@!` lines (column headings written by PSS/E 34 and 35) are skipped everywhere.

use super::lex::{self, Field, Line, parse_f64, parse_i64};
use super::plural;
use crate::diagnostic::Diag;
use crate::source::{FileId, Span};
use std::collections::HashMap;

/// A RAW section.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum Section {
    SystemWide,
    Bus,
    Load,
    FixedShunt,
    Generator,
    Branch,
    SwitchingDevice,
    Transformer,
    Area,
    TwoTerminalDc,
    VscDc,
    ImpedanceCorrection,
    MultiTerminalDc,
    MultiSectionLine,
    Zone,
    InterArea,
    Owner,
    Facts,
    SwitchedShunt,
    Gne,
    InductionMachine,
    Substation,
}

impl Section {
    /// Name as a reader says it.
    pub fn describe(self) -> &'static str {
        match self {
            Section::SystemWide => "system-wide data",
            Section::Bus => "bus data",
            Section::Load => "load data",
            Section::FixedShunt => "fixed shunt data",
            Section::Generator => "generator data",
            Section::Branch => "branch data",
            Section::SwitchingDevice => "system switching device data",
            Section::Transformer => "transformer data",
            Section::Area => "area interchange data",
            Section::TwoTerminalDc => "two-terminal dc line data",
            Section::VscDc => "VSC dc line data",
            Section::ImpedanceCorrection => "impedance correction table data",
            Section::MultiTerminalDc => "multi-terminal dc line data",
            Section::MultiSectionLine => "multi-section line grouping data",
            Section::Zone => "zone data",
            Section::InterArea => "inter-area transfer data",
            Section::Owner => "owner data",
            Section::Facts => "FACTS device data",
            Section::SwitchedShunt => "switched shunt data",
            Section::Gne => "GNE device data",
            Section::InductionMachine => "induction machine data",
            Section::Substation => "substation data",
        }
    }

    /// True for sections whose records take one line each (so lines count records).
    fn one_line_records(self) -> bool {
        !matches!(
            self,
            Section::TwoTerminalDc
                | Section::VscDc
                | Section::ImpedanceCorrection
                | Section::MultiTerminalDc
                | Section::Gne
                | Section::Substation
                | Section::InductionMachine
        )
    }

    /// Recognises the section a `BEGIN … DATA` comment names.
    fn from_label(label: &str) -> Option<Section> {
        let norm: String =
            label.to_ascii_lowercase().replace("data", " ").split_whitespace().collect::<Vec<_>>().join(" ");
        let s = norm.as_str();
        let found = match s {
            "system-wide" | "system wide" => Section::SystemWide,
            "bus" => Section::Bus,
            "load" => Section::Load,
            "fixed shunt" | "fixed bus shunt" | "shunt" => Section::FixedShunt,
            "generator" | "machine" => Section::Generator,
            "branch" | "non-transformer branch" | "nontransformer branch" | "ac line" => Section::Branch,
            "system switching device" | "switching device" => Section::SwitchingDevice,
            "transformer" => Section::Transformer,
            "area" | "area interchange" => Section::Area,
            "two-terminal dc" | "two-terminal dc line" | "two terminal dc" => Section::TwoTerminalDc,
            "vsc dc line" | "vsc dc" | "voltage source converter" | "voltage source converter dc line" => {
                Section::VscDc
            }
            "impedance correction" | "impedance correction table" | "transformer impedance correction" => {
                Section::ImpedanceCorrection
            }
            "multi-terminal dc" | "multi-terminal dc line" => Section::MultiTerminalDc,
            "multi-section line" | "multi-section line grouping" => Section::MultiSectionLine,
            "zone" => Section::Zone,
            "inter-area transfer" | "interarea transfer" => Section::InterArea,
            "owner" => Section::Owner,
            "facts device" | "facts control device" | "facts" => Section::Facts,
            "switched shunt" => Section::SwitchedShunt,
            "gne device" | "gne" => Section::Gne,
            "induction machine" => Section::InductionMachine,
            "substation" => Section::Substation,
            _ => return None,
        };
        Some(found)
    }
}

/// The sections of a revision after the case identification (and system-wide data).
fn section_order(version: u32) -> &'static [Section] {
    use Section::{
        Area, Branch, Bus, Facts, FixedShunt, Generator, Gne, ImpedanceCorrection, InductionMachine, InterArea, Load,
        MultiSectionLine, MultiTerminalDc, Owner, Substation, SwitchedShunt, SwitchingDevice, Transformer,
        TwoTerminalDc, VscDc, Zone,
    };
    match version {
        32 => &[
            Bus,
            Load,
            FixedShunt,
            Generator,
            Branch,
            Transformer,
            Area,
            TwoTerminalDc,
            VscDc,
            ImpedanceCorrection,
            MultiTerminalDc,
            MultiSectionLine,
            Zone,
            InterArea,
            Owner,
            Facts,
            SwitchedShunt,
            Gne,
        ],
        33 => &[
            Bus,
            Load,
            FixedShunt,
            Generator,
            Branch,
            Transformer,
            Area,
            TwoTerminalDc,
            VscDc,
            ImpedanceCorrection,
            MultiTerminalDc,
            MultiSectionLine,
            Zone,
            InterArea,
            Owner,
            Facts,
            SwitchedShunt,
            Gne,
            InductionMachine,
        ],
        _ => &[
            Bus,
            Load,
            FixedShunt,
            Generator,
            Branch,
            SwitchingDevice,
            Transformer,
            Area,
            TwoTerminalDc,
            VscDc,
            ImpedanceCorrection,
            MultiTerminalDc,
            MultiSectionLine,
            Zone,
            InterArea,
            Owner,
            Facts,
            SwitchedShunt,
            Gne,
            InductionMachine,
            Substation,
        ],
    }
}

/// Revisions this reader knows.
pub(crate) const VERSIONS: &[u32] = &[32, 33, 34, 35];

/// Case identification.
#[derive(Debug, Clone)]
pub(crate) struct CaseId {
    pub sbase: f64,
    pub version: u32,
    pub frequency: Option<f64>,
    pub titles: [String; 2],
}

#[derive(Debug, Clone)]
pub(crate) struct Bus {
    pub number: i64,
    pub name: String,
    pub base_kv: f64,
    pub ide: i64,
    pub vm: f64,
    pub span: Span,
}

#[derive(Debug, Clone)]
pub(crate) struct Load {
    pub bus: i64,
    pub id: String,
    pub status: bool,
    pub pl: f64,
    pub ql: f64,
    pub ip: f64,
    pub iq: f64,
    pub yp: f64,
    pub yq: f64,
    pub span: Span,
}

#[derive(Debug, Clone)]
pub(crate) struct FixedShunt {
    pub bus: i64,
    pub id: String,
    pub status: bool,
    pub gl: f64,
    pub bl: f64,
    pub span: Span,
    /// The comment written instead of `fixed shunt 'ID'` (a MATPOWER transformer's charging).
    pub note: Option<String>,
}

#[derive(Debug, Clone)]
pub(crate) struct SwitchedShunt {
    pub bus: i64,
    pub id: Option<String>,
    pub status: bool,
    pub binit: f64,
    pub span: Span,
}

#[derive(Debug, Clone)]
pub(crate) struct Generator {
    pub bus: i64,
    pub id: String,
    pub pg: f64,
    pub qg: f64,
    pub qt: f64,
    pub qb: f64,
    pub vs: f64,
    pub ireg: i64,
    pub mbase: f64,
    pub zr: f64,
    pub zx: f64,
    pub rt: f64,
    pub xt: f64,
    pub gtap: f64,
    pub status: bool,
    pub pt: f64,
    pub pb: f64,
    pub span: Span,
}

#[derive(Debug, Clone)]
pub(crate) struct Branch {
    pub from: i64,
    pub to: i64,
    pub ckt: String,
    pub name: String,
    pub r: f64,
    pub x: f64,
    pub b: f64,
    pub rating: f64,
    pub gi: f64,
    pub bi: f64,
    pub gj: f64,
    pub bj: f64,
    pub status: bool,
    /// True for a v34+ system switching device (written as a line).
    pub switch: bool,
    pub span: Span,
    /// The field holding X (for diagnostics on a zero impedance).
    pub x_span: Span,
}

#[derive(Debug, Clone)]
pub(crate) struct Winding {
    pub windv: f64,
    pub nomv: f64,
    pub ang: f64,
    pub span: Span,
}

#[derive(Debug, Clone)]
pub(crate) struct Transformer {
    pub buses: [i64; 3],
    pub ckt: String,
    pub name: String,
    pub cw: i64,
    pub cz: i64,
    pub cm: i64,
    pub mag1: f64,
    pub mag2: f64,
    pub stat: i64,
    /// (R, X, SBASE) for 1-2, 2-3 and 3-1 (only the first for two windings).
    pub z: [(f64, f64, f64); 3],
    pub windings: Vec<Winding>,
    /// The first line.
    pub span: Span,
    /// The impedance line.
    pub z_span: Span,
    /// The CW, CZ and CM fields.
    pub code_spans: [Span; 3],
}

impl Transformer {
    pub fn is_three_winding(&self) -> bool {
        self.buses[2] != 0
    }
}

/// What a RAW file holds, in file order.
#[derive(Debug, Clone)]
pub(crate) struct RawCase {
    pub case: CaseId,
    pub buses: Vec<Bus>,
    pub loads: Vec<Load>,
    pub fixed_shunts: Vec<FixedShunt>,
    pub switched_shunts: Vec<SwitchedShunt>,
    pub generators: Vec<Generator>,
    pub branches: Vec<Branch>,
    pub transformers: Vec<Transformer>,
    /// Sections read and left out, with their record (or line) counts and where they start.
    pub skipped: Vec<Skipped>,
    /// The numbers of bus records refused with an error: the records that name these buses
    /// are not reported again (as naming a bus the file does not define).
    pub rejected_buses: Vec<i64>,
}

impl RawCase {
    /// A case with no records yet.
    pub fn new(case: CaseId) -> Self {
        RawCase {
            case,
            buses: Vec::new(),
            loads: Vec::new(),
            fixed_shunts: Vec::new(),
            switched_shunts: Vec::new(),
            generators: Vec::new(),
            branches: Vec::new(),
            transformers: Vec::new(),
            skipped: Vec::new(),
            rejected_buses: Vec::new(),
        }
    }
}

impl Load {
    /// A constant-power load in service (MW, Mvar).
    pub fn power(bus: i64, id: &str, (pl, ql): (f64, f64), span: Span) -> Self {
        Load { bus, id: id.to_string(), status: true, pl, ql, ip: 0.0, iq: 0.0, yp: 0.0, yq: 0.0, span }
    }
}

impl Branch {
    /// A line without line shunts (`rxb`: r, x and the total charging b, pu on the system
    /// base; `spans`: the record and its X).
    pub fn line(
        from: i64,
        to: i64,
        ckt: String,
        rxb: (f64, f64, f64),
        rating: f64,
        status: bool,
        spans: (Span, Span),
    ) -> Self {
        let (r, x, b) = rxb;
        Branch {
            from,
            to,
            ckt,
            name: String::new(),
            r,
            x,
            b,
            rating,
            gi: 0.0,
            bi: 0.0,
            gj: 0.0,
            bj: 0.0,
            status,
            switch: false,
            span: spans.0,
            x_span: spans.1,
        }
    }
}

/// A non-empty section the importer does not convert.
#[derive(Debug, Clone)]
pub(crate) struct Skipped {
    pub section: Section,
    pub count: usize,
    pub lines_not_records: bool,
    pub first: Span,
}

/// One record line split into fields.
pub(crate) struct Rec<'a> {
    pub fields: Vec<Field<'a>>,
    pub span: Span,
    pub what: &'static str,
}

impl<'a> Rec<'a> {
    fn new(line: &Line<'a>, file: FileId, what: &'static str) -> Self {
        Rec { fields: line.fields(file), span: line.span(file), what }
    }

    /// The field at `i`, unless absent or left empty.
    fn get(&self, i: usize) -> Option<&Field<'a>> {
        self.fields.get(i).filter(|f| !f.is_empty())
    }

    fn missing(&self, i: usize, name: &str) -> Diag {
        let end = Span { start: self.span.end, ..self.span };
        Diag::error("freqstudy::import_short_record", format!("{} record has no {name} (field {})", self.what, i + 1))
            .label(end, format!("{name} expected here"))
            .label(self.span, format!("this {} record has {}", self.what, plural(self.fields.len(), "field", "fields")))
            .help(format!("{name} has no default in PSS/E; check the record against the RAW format of this revision"))
    }

    fn bad_number(&self, f: &Field<'_>, name: &str) -> Diag {
        Diag::error("freqstudy::import_bad_number", format!("{name} of a {} record is not a number", self.what))
            .label(f.span, not_a("a number", f))
            .help(format!("{name} must be a number (PSS/E's format: 1.05, -2, 1.0E-3)"))
    }

    /// A value that reads but is not one PSS/E accepts for the field (`must`: "positive").
    fn out_of_range(&self, i: usize, name: &str, must: &str, help: &str) -> Diag {
        let value = self.fields.get(i).map_or("", |f| f.trimmed());
        Diag::error(
            "freqstudy::import_out_of_range",
            format!("{name} of a {} record is {value}; it must be {must}", self.what),
        )
        .label(self.span_of(i), format!("{name} must be {must}"))
        .help(help.to_string())
    }

    /// A real field that must be positive (a base in MVA); `default` when absent or empty.
    fn positive(&self, i: usize, name: &str, default: f64, help: &str) -> Result<f64, Diag> {
        let v = self.num(i, name, default)?;
        if v > 0.0 { Ok(v) } else { Err(self.out_of_range(i, name, "positive", help)) }
    }

    /// A string without its closing quote takes the rest of the line, so the fields after it
    /// would silently take their defaults; PSS/E refuses such a record.
    fn closed_quotes(&self) -> Result<(), Diag> {
        let Some(f) = self.fields.iter().find(|f| f.unclosed) else { return Ok(()) };
        Err(Diag::error(
            "freqstudy::import_unclosed_quote",
            format!("a string of a {} record has no closing quote", self.what),
        )
        .label(f.span, "this string runs to the end of the line")
        .help("close the string with the quote it opens with; a RAW string does not continue on the next line"))
    }

    /// A real field; `default` when absent or empty.
    fn num(&self, i: usize, name: &str, default: f64) -> Result<f64, Diag> {
        match self.get(i) {
            None => Ok(default),
            Some(f) => parse_f64(f.text).ok_or_else(|| self.bad_number(f, name)),
        }
    }

    /// A real field that must be written.
    fn req_num(&self, i: usize, name: &str) -> Result<f64, Diag> {
        match self.get(i) {
            None => Err(self.missing(i, name)),
            Some(f) => parse_f64(f.text).ok_or_else(|| self.bad_number(f, name)),
        }
    }

    /// An integer field; `default` when absent or empty.
    fn int(&self, i: usize, name: &str, default: i64) -> Result<i64, Diag> {
        match self.get(i) {
            None => Ok(default),
            Some(f) => parse_i64(f.text).ok_or_else(|| self.bad_integer(f, name)),
        }
    }

    /// A bus number (must be written, 1 to 999997).
    fn bus(&self, i: usize, name: &str) -> Result<i64, Diag> {
        let Some(f) = self.get(i) else { return Err(self.missing(i, name)) };
        match parse_i64(f.text) {
            Some(v) if BUS_NUMBERS.contains(&v) => Ok(v),
            Some(_) => Err(self.out_of_range(i, name, "from 1 to 999997", "PSS/E numbers buses from 1 to 999997")),
            None => Err(Diag::error(
                "freqstudy::import_bad_number",
                format!("{name} of a {} record is not a bus number", self.what),
            )
            .label(f.span, not_a("a bus number", f))
            .help("bus numbers are integers from 1 to 999997; extended bus names are not supported")),
        }
    }

    fn bad_integer(&self, f: &Field<'_>, name: &str) -> Diag {
        Diag::error("freqstudy::import_bad_number", format!("{name} of a {} record is not an integer", self.what))
            .label(f.span, not_a("an integer", f))
            .help(format!("{name} is an integer code or number"))
    }

    /// A string field (quoted or not), trimmed; `default` when absent.
    fn text(&self, i: usize, default: &str) -> String {
        match self.fields.get(i) {
            Some(f) if !f.is_empty() || f.quoted => f.trimmed().to_string(),
            _ => default.to_string(),
        }
    }

    /// The span of field `i`, or of the record when it is absent.
    fn span_of(&self, i: usize) -> Span {
        self.fields.get(i).map_or(self.span, |f| f.span)
    }

    /// A status flag: 0 is out of service, anything else in service.
    fn status(&self, i: usize, name: &str) -> Result<bool, Diag> {
        Ok(self.int(i, name, 1)? != 0)
    }
}

/// The bus numbers PSS/E accepts.
const BUS_NUMBERS: std::ops::RangeInclusive<i64> = 1..=999_997;

/// The label of a field that is not `what` ("a number"): a quoted value is a string, whatever
/// it holds.
fn not_a(what: &str, f: &Field<'_>) -> String {
    if f.quoted {
        format!("`{}` is quoted: a string, not {what}", f.text)
    } else {
        format!("`{}` is not {what}", f.text)
    }
}

/// True for the record that ends a section: a first field `0`.
fn is_end_marker(fields: &[Field<'_>]) -> bool {
    fields.first().is_some_and(|f| !f.quoted && f.text.trim() == "0")
}

/// True for the `Q` record that ends the data.
fn is_q(fields: &[Field<'_>]) -> bool {
    fields.first().is_some_and(|f| !f.quoted && f.text.trim().eq_ignore_ascii_case("q"))
}

/// The section named in a `0 / END OF X DATA, BEGIN Y DATA` comment.
fn begin_label(comment: Option<&str>) -> Option<Section> {
    let c = comment?.to_ascii_lowercase();
    let at = c.find("begin")?;
    Section::from_label(c[at + 5..].trim().trim_end_matches(|ch: char| !ch.is_ascii_alphanumeric()))
}

fn is_skippable(line: &Line<'_>) -> bool {
    let t = line.text.trim_start();
    t.is_empty() || t.starts_with("@!")
}

/// Reads a RAW file. Errors in single records are collected and the record is left out;
/// an unusable header stops at once.
pub(crate) fn parse(text: &str, file: FileId, diags: &mut Vec<Diag>) -> Option<RawCase> {
    let lines = lex::lines(text);
    let mut i = lines.iter().take_while(|l| l.text.trim_start().starts_with("@!")).count();
    let Some(header_line) = lines.get(i) else {
        diags.push(
            Diag::error("freqstudy::import_bad_header", "the RAW file is empty")
                .label(Span::new(file, 0, 0), "no case identification record")
                .help("a RAW file starts with `IC, SBASE, REV, XFRRAT, NXFRAT, BASFRQ`"),
        );
        return None;
    };
    let header = Rec::new(header_line, file, "case identification");
    let case = parse_header(&header, file, diags)?;
    i += 1;
    let mut titles = [String::new(), String::new()];
    for t in &mut titles {
        if let Some(l) = lines.get(i) {
            *t = l.text.trim().to_string();
            i += 1;
        }
    }
    let mut raw = RawCase::new(CaseId { titles, ..case });
    let first = first_section(&lines[i.min(lines.len())..], file, raw.case.version);
    let end = read_sections(&mut raw, &lines, i, first, file, diags);
    if let Some(s) = end {
        // The last line with text: an empty span at the very end of the file is not rendered.
        let last = lines.iter().rev().find(|l| !l.text.trim().is_empty()).map_or(header.span, |l| l.span(file));
        diags.push(
            Diag::warning(
                "freqstudy::import_missing_sections",
                format!("the RAW file ends without a `Q` record, inside or before the {}", s.describe()),
            )
            .label(last, "the file ends after this line")
            .help("sections after this point are taken as empty; check that the file is complete"),
        );
    }
    Some(raw)
}

/// The section the data start in: the revision's first, or the system-wide data that v34/35
/// write before it (recognised by its records, which start with a keyword, or by its end
/// record).
fn first_section(lines: &[Line<'_>], file: FileId, version: u32) -> Section {
    let order = section_order(version);
    let Some(first) = lines.iter().find(|l| !is_skippable(l)) else { return order[0] };
    let fields = first.fields(file);
    let starts_with_word = fields
        .first()
        .is_some_and(|f| !f.quoted && f.text.chars().next().is_some_and(|c| c.is_ascii_alphabetic()) && !is_q(&fields));
    let comment_says = first.comment(file).is_some_and(|c| {
        c.to_ascii_uppercase().contains("SYSTEM-WIDE") || c.to_ascii_uppercase().contains("SYSTEM WIDE")
    });
    let labelled_other = is_end_marker(&fields) && begin_label(first.comment(file)).is_some_and(|s| s != Section::Bus);
    if starts_with_word || (is_end_marker(&fields) && (comment_says || (version >= 34 && !labelled_other))) {
        Section::SystemWide
    } else {
        order[0]
    }
}

/// Reads the records from line `i` on, section by section, into `raw`. Returns the section the
/// file ended in when it has no `Q` record.
fn read_sections(
    raw: &mut RawCase,
    lines: &[Line<'_>],
    mut i: usize,
    first: Section,
    file: FileId,
    diags: &mut Vec<Diag>,
) -> Option<Section> {
    let version = raw.case.version;
    let order = section_order(version);
    let mut current = Some(first);
    let mut counts: Vec<(Section, usize, Span)> = Vec::new();
    let mut ids = Ids::new();
    let mut extra_reported = false;
    let mut seen_q = false;
    while i < lines.len() {
        let line = lines[i];
        i += 1;
        if is_skippable(&line) {
            continue;
        }
        let fields = line.fields(file);
        if fields.is_empty() {
            continue; // a comment-only line
        }
        if is_q(&fields) {
            seen_q = true;
            break;
        }
        if is_end_marker(&fields) {
            current = next_section(order, current, &line, file, version, diags);
            continue;
        }
        let Some(section) = current else {
            if !extra_reported {
                extra_reported = true;
                diags.push(extra_data(&line, file, version));
            }
            continue;
        };
        let rec = Rec::new(&line, file, section_record_name(section));
        let result = match section {
            // A transformer reads all of its lines before it checks them.
            Section::Transformer => {
                parse_transformer(&rec, lines, &mut i, file, raw.case.sbase).map(|t| raw.transformers.push(t))
            }
            _ => rec.closed_quotes().and_then(|()| read_record(raw, section, &rec, &mut ids, &mut counts)),
        };
        if let Err(d) = result {
            if section == Section::Bus
                && let Some(n) = rec.get(0).and_then(|f| parse_i64(f.text))
            {
                raw.rejected_buses.push(n);
            }
            diags.push(d);
        }
    }
    for (section, count, first) in counts {
        raw.skipped.push(Skipped { section, count, lines_not_records: !section.one_line_records(), first });
    }
    if seen_q { None } else { current }
}

/// The warning for data after the last section of the revision.
fn extra_data(line: &Line<'_>, file: FileId, version: u32) -> Diag {
    Diag::warning("freqstudy::import_extra_data", "data after the last section of the RAW file is ignored")
        .label(line.span(file), "after the last section of this revision")
        .help(format!("a revision {version} RAW file ends with the `Q` record"))
}

const SECTION_MISMATCH: &str = "freqstudy::import_section_mismatch";

/// Where each (section, bus, id in upper case) was first written.
type Ids = HashMap<(Section, i64, String), Span>;

/// Reads one record of a section other than the transformer data into `raw`; a record of a
/// section left out is counted.
fn read_record(
    raw: &mut RawCase,
    section: Section,
    rec: &Rec<'_>,
    ids: &mut Ids,
    counts: &mut Vec<(Section, usize, Span)>,
) -> Result<(), Diag> {
    let (version, sbase) = (raw.case.version, raw.case.sbase);
    match section {
        Section::SystemWide | Section::Transformer => {}
        Section::Bus => raw.buses.push(parse_bus(rec)?),
        Section::Load => {
            let l = parse_load(rec)?;
            claim_id(ids, section, l.bus, &l.id, rec)?;
            raw.loads.push(l);
        }
        Section::FixedShunt => {
            let s = parse_fixed_shunt(rec)?;
            claim_id(ids, section, s.bus, &s.id, rec)?;
            raw.fixed_shunts.push(s);
        }
        Section::Generator => {
            let g = parse_generator(rec, version, sbase)?;
            claim_id(ids, section, g.bus, &g.id, rec)?;
            raw.generators.push(g);
        }
        Section::Branch => raw.branches.push(parse_branch(rec, version)?),
        Section::SwitchingDevice => raw.branches.push(parse_switching_device(rec)?),
        Section::SwitchedShunt => raw.switched_shunts.push(parse_switched_shunt(rec, version)?),
        other => match counts.iter_mut().find(|c| c.0 == other) {
            Some(c) => c.1 += 1,
            None => counts.push((other, 1, rec.span)),
        },
    }
    Ok(())
}

/// A load, fixed shunt or generator is known by its bus and its id (in the RAW file and in the
/// DYR records that refer to it), so PSS/E refuses a second one with the same id at one bus.
fn claim_id(ids: &mut Ids, section: Section, bus: i64, id: &str, rec: &Rec<'_>) -> Result<(), Diag> {
    let key = (section, bus, id.to_ascii_uppercase());
    if let Some(first) = ids.get(&key) {
        return Err(Diag::error(
            "freqstudy::import_duplicate_id",
            format!("bus {bus} has a second {} with id '{id}'", rec.what),
        )
        .label(rec.span_of(1), format!("a second {} '{id}' at bus {bus}", rec.what))
        .label(*first, "the first")
        .help(format!("a {} is known by its bus and its id: give each {} at a bus its own id", rec.what, rec.what)));
    }
    ids.insert(key, rec.span_of(1));
    Ok(())
}

/// The section after an end record: the next one of the revision, as PSS/E reads them. A
/// comment that names another section of the revision is an error (the first one only), and
/// the rest of the file is read as the comment says: a file that leaves out a section then
/// gets one error, not one for every section that follows.
fn next_section(
    order: &[Section],
    current: Option<Section>,
    line: &Line<'_>,
    file: FileId,
    version: u32,
    diags: &mut Vec<Diag>,
) -> Option<Section> {
    let by_position = match current {
        Some(Section::SystemWide) => Some(order[0]),
        Some(s) => order.iter().position(|&o| o == s).and_then(|p| order.get(p + 1).copied()),
        None => None,
    };
    let Some(named) = begin_label(line.comment(file)).filter(|&s| Some(s) != by_position) else {
        return by_position;
    };
    let follow = if order.contains(&named) { Some(named) } else { by_position };
    if diags.iter().any(|d| d.code == SECTION_MISMATCH) {
        return follow;
    }
    let after = current.map_or("the last section".to_string(), |s| format!("the {}", s.describe()));
    let follows = by_position.map_or("no section".to_string(), |s| format!("the {}", s.describe()));
    diags.push(
        Diag::error(
            SECTION_MISMATCH,
            format!(
                "the end record's comment begins the {}, but in revision {version} {follows} follows {after}",
                named.describe()
            ),
        )
        .label(line.span(file), format!("PSS/E reads {follows} after this record"))
        .help(format!(
            "PSS/E reads the sections by position, not by the comment: write every section of revision \
             {version} in its order (an empty one as a lone `0` record), or correct the comment, or the \
             revision in the header"
        )),
    );
    follow
}

fn section_record_name(s: Section) -> &'static str {
    match s {
        Section::Bus => "bus",
        Section::Load => "load",
        Section::FixedShunt => "fixed shunt",
        Section::Generator => "generator",
        Section::Branch => "branch",
        Section::SwitchingDevice => "system switching device",
        Section::Transformer => "transformer",
        Section::SwitchedShunt => "switched shunt",
        _ => "data",
    }
}

fn parse_header(rec: &Rec<'_>, file: FileId, diags: &mut Vec<Diag>) -> Option<CaseId> {
    let rev_field = rec.get(2);
    let Some(rev_field) = rev_field else {
        diags.push(
            Diag::error(
                "freqstudy::import_bad_header",
                "the case identification record has no revision (REV, field 3)",
            )
            .label(rec.span, "IC, SBASE, REV, XFRRAT, NXFRAT, BASFRQ expected")
            .help("write the PSS/E revision the file follows (32, 33, 34 or 35) as the third field"),
        );
        return None;
    };
    let version = match parse_i64(rev_field.text) {
        Some(v) if VERSIONS.iter().any(|&k| i64::from(k) == v) => v as u32,
        _ => {
            diags.push(
                Diag::error(
                    "freqstudy::import_unsupported_version",
                    format!("PSS/E RAW revision `{}` is not supported", rev_field.text.trim()),
                )
                .label(rev_field.span, "REV, the third field of the case identification record")
                .help("freqstudy reads revisions 32, 33, 34 and 35; let PSS/E write the case in one of them (rawd35)"),
            );
            return None;
        }
    };
    let sbase = match rec.num(1, "SBASE", 100.0) {
        Ok(v) if v > 0.0 => v,
        Ok(_) => {
            diags.push(
                Diag::error("freqstudy::import_bad_header", "the system base SBASE must be positive")
                    .label(rec.span_of(1), "SBASE")
                    .help("SBASE is the system base in MVA, 100 by default"),
            );
            return None;
        }
        Err(d) => {
            diags.push(d);
            return None;
        }
    };
    let frequency = base_frequency(rec, diags);
    match rec.int(0, "IC", 0) {
        Ok(1) => diags.push(
            Diag::warning(
                "freqstudy::import_change_case",
                "IC = 1: the RAW file holds changes to a working case, not a whole case",
            )
            .label(rec.span_of(0), "IC = 1")
            .help("the import converts what the file holds; a change file usually lacks most of the network"),
        ),
        Ok(_) => {}
        Err(d) => diags.push(d.help("IC is 0 for a base case, 1 for a file of changes to a working case")),
    }
    let _ = file;
    Some(CaseId { sbase, version, frequency, titles: [String::new(), String::new()] })
}

/// PSS/E's base frequency when BASFRQ is left out, Hz (the RAW format's default).
pub(crate) const PSSE_DEFAULT_FREQUENCY: f64 = 60.0;

/// BASFRQ: left out, PSS/E's 60 Hz with a warning (the study language's default is 50 Hz, so
/// the value is always written); not positive, an error (no frequency to fall back on that the
/// file could mean).
fn base_frequency(rec: &Rec<'_>, diags: &mut Vec<Diag>) -> Option<f64> {
    let Some(field) = rec.get(5) else {
        diags.push(
            Diag::warning(
                "freqstudy::import_default_frequency",
                format!("the case identification record gives no BASFRQ: {PSSE_DEFAULT_FREQUENCY} Hz, PSS/E's default"),
            )
            .label(rec.span, "no BASFRQ (field 6)")
            .help("the module is written with `frequency 60 Hz`; write BASFRQ in the RAW file (50 or 60) if the network runs at another frequency"),
        );
        return Some(PSSE_DEFAULT_FREQUENCY);
    };
    match parse_f64(field.text) {
        Some(v) if v > 0.0 && v.is_finite() => Some(v),
        Some(v) => {
            diags.push(
                Diag::error(
                    "freqstudy::import_out_of_range",
                    format!("the base frequency BASFRQ must be positive, not {v}"),
                )
                .label(field.span, format!("BASFRQ = {v}"))
                .help("BASFRQ is the network's base frequency in Hz (50 or 60); left out, PSS/E takes 60"),
            );
            None
        }
        None => {
            diags.push(rec.bad_number(field, "BASFRQ"));
            None
        }
    }
}

fn parse_bus(rec: &Rec<'_>) -> Result<Bus, Diag> {
    let bus = Bus {
        number: rec.bus(0, "I")?,
        name: rec.text(1, ""),
        base_kv: rec.num(2, "BASKV", 0.0)?,
        ide: rec.int(3, "IDE", 1)?,
        vm: rec.num(7, "VM", 1.0)?,
        span: rec.span,
    };
    if bus.base_kv < 0.0 {
        return Err(rec.out_of_range(
            2,
            "BASKV",
            "0 or positive",
            "BASKV is the bus base voltage in kV, 0 if not given",
        ));
    }
    if !(1..=4).contains(&bus.ide) {
        let help = "IDE is the bus type: 1 load bus, 2 generator bus, 3 swing bus, 4 isolated";
        return Err(rec.out_of_range(3, "IDE", "from 1 to 4", help));
    }
    Ok(bus)
}

fn parse_load(rec: &Rec<'_>) -> Result<Load, Diag> {
    Ok(Load {
        bus: rec.bus(0, "I")?,
        id: rec.text(1, "1"),
        status: rec.status(2, "STATUS")?,
        pl: rec.num(5, "PL", 0.0)?,
        ql: rec.num(6, "QL", 0.0)?,
        ip: rec.num(7, "IP", 0.0)?,
        iq: rec.num(8, "IQ", 0.0)?,
        yp: rec.num(9, "YP", 0.0)?,
        yq: rec.num(10, "YQ", 0.0)?,
        span: rec.span,
    })
}

fn parse_fixed_shunt(rec: &Rec<'_>) -> Result<FixedShunt, Diag> {
    Ok(FixedShunt {
        bus: rec.bus(0, "I")?,
        id: rec.text(1, "1"),
        status: rec.status(2, "STATUS")?,
        gl: rec.num(3, "GL", 0.0)?,
        bl: rec.num(4, "BL", 0.0)?,
        span: rec.span,
        note: None,
    })
}

fn parse_switched_shunt(rec: &Rec<'_>, version: u32) -> Result<SwitchedShunt, Diag> {
    let (id, stat, binit) = if version >= 35 { (Some(rec.text(1, "1")), 4, 11) } else { (None, 3, 9) };
    Ok(SwitchedShunt {
        bus: rec.bus(0, "I")?,
        id,
        status: rec.status(stat, "STAT")?,
        binit: rec.num(binit, "BINIT", 0.0)?,
        span: rec.span,
    })
}

fn parse_generator(rec: &Rec<'_>, version: u32, sbase: f64) -> Result<Generator, Diag> {
    // v35 inserts NREG after IREG (and BASLOD after PB); everything from MBASE moves by one.
    let o = usize::from(version >= 35);
    Ok(Generator {
        bus: rec.bus(0, "I")?,
        id: rec.text(1, "1"),
        pg: rec.num(2, "PG", 0.0)?,
        qg: rec.num(3, "QG", 0.0)?,
        qt: rec.num(4, "QT", 9999.0)?,
        qb: rec.num(5, "QB", -9999.0)?,
        vs: rec.num(6, "VS", 1.0)?,
        ireg: rec.int(7, "IREG", 0)?,
        mbase: rec.positive(8 + o, "MBASE", sbase, "MBASE is the machine's base in MVA, SBASE when left out")?,
        zr: rec.num(9 + o, "ZR", 0.0)?,
        zx: rec.num(10 + o, "ZX", 1.0)?,
        rt: rec.num(11 + o, "RT", 0.0)?,
        xt: rec.num(12 + o, "XT", 0.0)?,
        gtap: rec.num(13 + o, "GTAP", 1.0)?,
        status: rec.status(14 + o, "STAT")?,
        pt: rec.num(16 + o, "PT", 9999.0)?,
        pb: rec.num(17 + o, "PB", -9999.0)?,
        span: rec.span,
    })
}

/// A branch or transformer whose buses (fields `at`, in the record's order) include one
/// twice: PSS/E refuses it.
fn distinct_buses(rec: &Rec<'_>, buses: &[i64], at: &[usize]) -> Result<(), Diag> {
    for (k, b) in buses.iter().enumerate().skip(1).filter(|&(_, &b)| b != 0) {
        if let Some(j) = buses[..k].iter().position(|x| x == b) {
            return Err(Diag::error(
                "freqstudy::import_same_bus",
                format!("a {} record connects bus {b} to itself", rec.what),
            )
            .label(rec.span_of(at[k]), format!("bus {b} again"))
            .label(rec.span_of(at[j]), format!("bus {b}"))
            .help(format!("a {} joins different buses; an element at one bus is a shunt", rec.what)));
        }
    }
    Ok(())
}

fn parse_branch(rec: &Rec<'_>, version: u32) -> Result<Branch, Diag> {
    // v34/35: a NAME at 6 and twelve ratings push GI to 19 and STAT to 23.
    let (name, rate, gi, st) = if version >= 34 { (rec.text(6, ""), 7, 19, 23) } else { (String::new(), 6, 9, 13) };
    let (from, to) = (rec.bus(0, "I")?, rec.bus(1, "J")?);
    distinct_buses(rec, &[from, to], &[0, 1])?;
    Ok(Branch {
        from,
        to,
        ckt: rec.text(2, "1"),
        name,
        r: rec.num(3, "R", 0.0)?,
        x: rec.req_num(4, "X")?,
        b: rec.num(5, "B", 0.0)?,
        rating: rec.num(rate, "RATE1", 0.0)?,
        gi: rec.num(gi, "GI", 0.0)?,
        bi: rec.num(gi + 1, "BI", 0.0)?,
        gj: rec.num(gi + 2, "GJ", 0.0)?,
        bj: rec.num(gi + 3, "BJ", 0.0)?,
        status: rec.status(st, "STAT")?,
        switch: false,
        span: rec.span,
        x_span: rec.span_of(4),
    })
}

fn parse_switching_device(rec: &Rec<'_>) -> Result<Branch, Diag> {
    let (from, to) = (rec.bus(0, "I")?, rec.bus(1, "J")?);
    distinct_buses(rec, &[from, to], &[0, 1])?;
    Ok(Branch {
        from,
        to,
        ckt: rec.text(2, "1"),
        name: rec.text(20, ""),
        r: 0.0,
        x: rec.num(3, "X", 0.0001)?,
        b: 0.0,
        rating: rec.num(4, "RATE1", 0.0)?,
        gi: 0.0,
        bi: 0.0,
        gj: 0.0,
        bj: 0.0,
        status: rec.status(16, "STAT")?,
        switch: true,
        span: rec.span,
        x_span: rec.span_of(3),
    })
}

/// True for a line that ends the transformer data inside a record: `Q`, a lone `0` (what
/// PSS/E reads as the end of the section, with or without a comment) or a `0` record whose
/// comment says `END OF`.
fn ends_transformer_data(line: &Line<'_>, fields: &[Field<'_>], file: FileId) -> bool {
    is_q(fields)
        || is_end_marker(fields)
            && (fields.len() == 1 || line.comment(file).is_some_and(|c| c.to_ascii_uppercase().contains("END OF")))
}

/// True for a line shaped as a transformer's first line, `I, J, K, 'CKT', …`: the impedance
/// and winding lines hold numbers only, so such a line starts the next record.
fn is_first_line(fields: &[Field<'_>]) -> bool {
    fields.len() > 3 && fields[..3].iter().all(|f| !f.quoted && parse_i64(f.text).is_some()) && fields[3].quoted
}

/// K of a transformer's first line: 0 for two windings, else the third bus.
fn third_bus(first: &Rec<'_>) -> Result<i64, Diag> {
    match first.int(2, "K", 0)? {
        k if k == 0 || BUS_NUMBERS.contains(&k) => Ok(k),
        _ => Err(first.out_of_range(
            2,
            "K",
            "0 or a bus number",
            "K is 0 for a two-winding transformer, else the bus of winding 3 (1 to 999997)",
        )),
    }
}

/// Whether a record whose K cannot be read has three windings: its impedance line (the next
/// line with data) then holds the three pairs, not one.
fn impedance_line_has_three_pairs(lines: &[Line<'_>], i: usize, file: FileId) -> bool {
    lines.get(i..).unwrap_or_default().iter().find(|l| !is_skippable(l)).is_some_and(|l| l.fields(file).len() > 3)
}

/// The lines after a transformer's first line (3 for two windings, 4 for three). They are
/// consumed even when the record has other errors, so that they are not read as records of
/// their own; a record cut short by the end of the section or by the next transformer's first
/// line is an error at the line where the missing one was expected.
fn transformer_lines<'a>(
    first: &Rec<'a>,
    lines: &[Line<'a>],
    i: &mut usize,
    file: FileId,
    three: bool,
) -> Result<Vec<Rec<'a>>, Diag> {
    let wanted = if three { 4 } else { 3 };
    let mut more = Vec::with_capacity(wanted);
    while more.len() < wanted {
        let Some(next) = lines.get(*i) else {
            return Err(incomplete_transformer(first, three, more.len(), None));
        };
        if is_skippable(next) {
            *i += 1;
            continue;
        }
        let fields = next.fields(file);
        if ends_transformer_data(next, &fields, file) {
            return Err(incomplete_transformer(
                first,
                three,
                more.len(),
                Some((next.span(file), "the section ends here")),
            ));
        }
        if is_first_line(&fields) {
            let label = (next.span(file), "the first line of the next transformer");
            return Err(incomplete_transformer(first, three, more.len(), Some(label)));
        }
        *i += 1;
        more.push(Rec::new(next, file, "transformer"));
    }
    Ok(more)
}

/// A transformer record with `read` of its lines after the first; `at` is the line found where
/// the next one was expected.
fn incomplete_transformer(first: &Rec<'_>, three: bool, read: usize, at: Option<(Span, &str)>) -> Diag {
    let total = if three { 5 } else { 4 };
    let missing = total - 1 - read;
    let expected = ["its impedance line", "winding 1's line", "winding 2's line", "winding 3's line"][read.min(3)];
    let d = Diag::error(
        "freqstudy::import_bad_transformer",
        format!(
            "{} transformer record is incomplete: {} of its {total} lines {} missing",
            if three { "a three-winding" } else { "a two-winding" },
            missing,
            if missing == 1 { "is" } else { "are" },
        ),
    )
    .label(first.span, "this transformer record")
    .help("a two-winding transformer takes 4 lines, a three-winding one (K ≠ 0) 5 lines");
    match at {
        Some((span, what)) => d.label(span, format!("{what}, where {expected} was expected")),
        None => d,
    }
}

fn parse_transformer(
    first: &Rec<'_>,
    lines: &[Line<'_>],
    i: &mut usize,
    file: FileId,
    sbase: f64,
) -> Result<Transformer, Diag> {
    let third = third_bus(first);
    let three = match third {
        Ok(k) => k != 0,
        Err(_) => impedance_line_has_three_pairs(lines, *i, file),
    };
    let more = transformer_lines(first, lines, i, file, three);
    first.closed_quotes()?;
    let buses = [first.bus(0, "I")?, first.bus(1, "J")?, third?];
    let more = more?;
    for line in &more {
        line.closed_quotes()?;
    }
    distinct_buses(first, &buses, &[0, 1, 2])?;
    let cw = first.int(4, "CW", 1)?;
    let cz = first.int(5, "CZ", 1)?;
    let cm = first.int(6, "CM", 1)?;
    for (value, idx, name, max) in [(cw, 4, "CW", 3), (cz, 5, "CZ", 3), (cm, 6, "CM", 2)] {
        if !(1..=max).contains(&value) {
            return Err(Diag::error(
                "freqstudy::import_bad_transformer",
                format!("transformer {name} = {value} is not a PSS/E code"),
            )
            .label(first.span_of(idx), format!("{name} must be 1 to {max}"))
            .help(match name {
                "CW" => "CW: 1 winding ratios in pu of bus base voltage, 2 in kV, 3 in pu of nominal winding voltage",
                "CZ" => "CZ: 1 impedances in pu on system base, 2 on winding base, 3 load loss (W) and |Z|",
                _ => "CM: 1 magnetising admittance in pu on system base, 2 no-load loss (W) and exciting current",
            }));
        }
    }
    let zl = &more[0];
    let mut z = [(0.0, 0.0, sbase); 3];
    let pairs = if three { 3 } else { 1 };
    for (k, (r_name, x_name, s_name)) in
        [("R1-2", "X1-2", "SBASE1-2"), ("R2-3", "X2-3", "SBASE2-3"), ("R3-1", "X3-1", "SBASE3-1")]
            .iter()
            .enumerate()
            .take(pairs)
    {
        let help = format!("{s_name} is the base in MVA of the pair's impedance, SBASE when left out");
        let s = zl.positive(3 * k + 2, s_name, sbase, &help)?;
        z[k] = (zl.num(3 * k, r_name, 0.0)?, zl.req_num(3 * k + 1, x_name)?, s);
    }
    let mut windings = Vec::new();
    for (k, w) in more[1..].iter().enumerate() {
        let n = k + 1;
        // WINDV defaults to 1 pu, or to the bus base voltage when CW = 2 (filled in later).
        let default = if cw == 2 { f64::NAN } else { 1.0 };
        windings.push(Winding {
            windv: w.num(0, ["WINDV1", "WINDV2", "WINDV3"][k.min(2)], default)?,
            nomv: w.num(1, ["NOMV1", "NOMV2", "NOMV3"][k.min(2)], 0.0)?,
            ang: if three || n == 1 { w.num(2, ["ANG1", "ANG2", "ANG3"][k.min(2)], 0.0)? } else { 0.0 },
            span: w.span,
        });
    }
    Ok(Transformer {
        buses,
        ckt: first.text(3, "1"),
        name: first.text(10, ""),
        cw,
        cz,
        cm,
        mag1: first.num(7, "MAG1", 0.0)?,
        mag2: first.num(8, "MAG2", 0.0)?,
        stat: first.int(11, "STAT", 1)?,
        z,
        windings,
        span: first.span,
        z_span: zl.span,
        code_spans: [first.span_of(4), first.span_of(5), first.span_of(6)],
    })
}

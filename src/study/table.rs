//! The CSV files of gaitlab (studies, `phase`, `simulate --csv`, `grf --csv`), written and
//! read with the `csv` crate: `,` between fields, `\n` after every record, a field quoted only
//! where it must be (a `"`, `,` or line break in it; messages have `;` for commas and line
//! breaks, see [`sanitize`], so in practice no field is quoted). Numbers are formatted by
//! the writers ([`num`], `{:.12e}`), so the files are byte for byte those of the hand-written
//! CSV of earlier versions.

use std::io::Write;

use csv::StringRecord;

/// A CSV writer over `w` with gaitlab's conventions (see the module documentation).
pub fn writer<W: Write>(w: W) -> csv::Writer<W> {
    csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .quote_style(csv::QuoteStyle::Necessary)
        .from_writer(w)
}

/// A CSV file built in memory: a header, then rows.
pub struct CsvText {
    w: csv::Writer<Vec<u8>>,
}

impl CsvText {
    /// A CSV with the header `header`.
    pub fn new<I: IntoIterator<Item = T>, T: AsRef<[u8]>>(header: I) -> CsvText {
        let mut t = CsvText {
            w: writer(Vec::new()),
        };
        t.row(header);
        t
    }

    /// Appends one row.
    pub fn row<I: IntoIterator<Item = T>, T: AsRef<[u8]>>(&mut self, fields: I) {
        self.w
            .write_record(fields)
            .expect("writing CSV to memory cannot fail");
    }

    /// The text.
    pub fn finish(self) -> String {
        let bytes = self
            .w
            .into_inner()
            .expect("flushing CSV to memory cannot fail");
        String::from_utf8(bytes).expect("CSV of UTF-8 fields is UTF-8")
    }
}

/// `x` as the CSV writes a number: `{:.12e}`.
pub fn num(x: f64) -> String {
    format!("{x:.12e}")
}

/// An optional finite number as [`num`]; empty for none, NaN or infinity.
pub fn opt_num(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => num(x),
        _ => String::new(),
    }
}

/// An optional value as its `Display`; empty for none.
pub fn opt<T: ToString>(v: Option<T>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

/// A message as a CSV field: commas and line breaks become `;`.
pub fn sanitize(s: &str) -> String {
    s.replace([',', '\n', '\r'], ";")
}

/// A CSV read leniently (the files gaitlab has just written or checked): its header and rows.
pub struct Table {
    pub header: Vec<String>,
    pub rows: Vec<StringRecord>,
}

impl Table {
    /// Reads `text`; a missing header is an empty one, rows may have any number of fields.
    pub fn parse(text: &str) -> Table {
        let mut r = reader(text.as_bytes(), true);
        let mut records = r.records().filter_map(Result::ok);
        let header = records
            .next()
            .map(|h| h.iter().map(String::from).collect())
            .unwrap_or_default();
        Table {
            header,
            rows: records.collect(),
        }
    }

    /// The index of the column `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }
}

/// A CSV reader with gaitlab's conventions, the header read as a record; `flexible`: rows may
/// have a number of fields other than the header's.
pub fn reader<R: std::io::Read>(r: R, flexible: bool) -> csv::Reader<R> {
    csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(flexible)
        .from_reader(r)
}

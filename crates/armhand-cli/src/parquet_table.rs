//! `samples.parquet`: a sweep's samples table in Parquet, with the columns of
//! `samples.csv` (same names, same order) and the exact f64 values. An empty CSV cell is a
//! null; `sample` is a signed 64-bit integer ([`SAMPLE_TYPE`]); `outcome` and
//! `outcome_detail` are UTF-8 strings. Rows are written in row groups of [`ROW_GROUP`] so that memory stays bounded.
//!
//! Written with the `parquet` crate's low-level column writers (no Arrow: the dependency
//! stays small), read back with its record reader.

use anyhow::{anyhow, Context as _};
use armhand::analysis::sweep::{OutcomeKind, SampleRow};
use armhand_formats::compare::{Data, Table};
use armhand_formats::samples::{metrics_from_cells, Cell, SampleColumns};
use parquet::basic::{Compression, ConvertedType, Repetition, Type as Physical};
use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::file::writer::SerializedFileWriter;
use parquet::record::Field;
use parquet::schema::types::{Type, TypePtr};
use std::fs::File;
use std::io::Write;
use std::path::Path;
use std::sync::Arc;

/// Rows per row group.
pub const ROW_GROUP: usize = 65_536;

/// The physical type of the `sample` column: a plain (signed) INT64, no unsigned annotation.
/// CSV readers (polars, pandas, Arrow's) infer a column of whole numbers as Int64, so the same
/// table read from `samples.csv` or `samples.parquet` has one type, and a join or a concat of
/// the two needs no cast. Sample numbers are below `armhand::analysis::sweep::sampling::MAX_SAMPLES` (10⁹), far
/// inside `i64`. (Files of earlier versions annotated it UINT_64; they still read.)
pub const SAMPLE_TYPE: Physical = Physical::INT64;

fn sample_column(name: &str) -> parquet::schema::types::PrimitiveTypeBuilder<'_> {
    Type::primitive_type_builder(name, SAMPLE_TYPE).with_repetition(Repetition::REQUIRED)
}

fn schema(columns: &SampleColumns) -> anyhow::Result<TypePtr> {
    let mut fields = Vec::with_capacity(columns.columns().len());
    for col in columns.columns() {
        let name = col.name.as_str();
        let t = match col.cell {
            Cell::Sample => sample_column(name),
            Cell::Outcome | Cell::OutcomeDetail => {
                Type::primitive_type_builder(name, Physical::BYTE_ARRAY)
                    .with_converted_type(ConvertedType::UTF8)
                    .with_repetition(Repetition::REQUIRED)
            }
            Cell::Parameter(_) => Type::primitive_type_builder(name, Physical::DOUBLE)
                .with_repetition(Repetition::REQUIRED),
            Cell::OutcomeT | Cell::Metric(_) => {
                Type::primitive_type_builder(name, Physical::DOUBLE)
                    .with_repetition(Repetition::OPTIONAL)
            }
        };
        fields.push(Arc::new(t.build()?));
    }
    Ok(Arc::new(
        Type::group_type_builder("samples")
            .with_fields(fields)
            .build()?,
    ))
}

/// Writes rows into a Parquet file, one row group per [`ROW_GROUP`] rows.
pub struct Writer<W: Write + Send> {
    inner: SerializedFileWriter<W>,
    columns: SampleColumns,
    rows: Vec<SampleRow>,
}

impl<W: Write + Send> Writer<W> {
    /// A writer of a table with `columns` (samples.csv's).
    pub fn new(out: W, columns: &SampleColumns) -> anyhow::Result<Self> {
        let props = WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_created_by(format!(
                "armhand {}",
                armhand::simulation::summary::PROGRAM.version
            ))
            .build();
        Ok(Writer {
            inner: SerializedFileWriter::new(out, schema(columns)?, Arc::new(props))?,
            columns: columns.clone(),
            rows: Vec::with_capacity(ROW_GROUP),
        })
    }

    /// Adds a row.
    pub fn push(&mut self, row: SampleRow) -> anyhow::Result<()> {
        self.rows.push(row);
        if self.rows.len() == ROW_GROUP {
            self.flush()?;
        }
        Ok(())
    }

    fn flush(&mut self) -> anyhow::Result<()> {
        if self.rows.is_empty() {
            return Ok(());
        }
        let rows = std::mem::take(&mut self.rows);
        let mut rg = self.inner.next_row_group()?;
        let mut cols = self.columns.columns().iter();
        while let Some(mut col) = rg.next_column()? {
            let Some(column) = cols.next() else {
                return Err(anyhow!(
                    "the Parquet schema has more columns than the table"
                ));
            };
            match column.cell {
                Cell::Sample => {
                    let v: Vec<i64> = rows.iter().map(|r| r.index as i64).collect();
                    col.typed::<Int64Type>().write_batch(&v, None, None)?;
                }
                Cell::Parameter(i) => {
                    let v: Vec<f64> = rows.iter().map(|r| r.values[i]).collect();
                    col.typed::<DoubleType>().write_batch(&v, None, None)?;
                }
                Cell::Outcome | Cell::OutcomeDetail => {
                    let v: Vec<ByteArray> = rows
                        .iter()
                        .map(|r| ByteArray::from(column.cell.text(r).unwrap_or_default()))
                        .collect();
                    col.typed::<ByteArrayType>().write_batch(&v, None, None)?;
                }
                cell @ (Cell::OutcomeT | Cell::Metric(_)) => {
                    let mut values = Vec::with_capacity(rows.len());
                    let mut defs = Vec::with_capacity(rows.len());
                    for r in &rows {
                        match cell.number(r) {
                            Some(v) => {
                                values.push(v);
                                defs.push(1i16);
                            }
                            None => defs.push(0),
                        }
                    }
                    col.typed::<DoubleType>()
                        .write_batch(&values, Some(&defs), None)?;
                }
            }
            col.close()?;
        }
        rg.close()?;
        Ok(())
    }

    /// Writes what is buffered and the footer; returns the output.
    pub fn finish(mut self) -> anyhow::Result<W> {
        self.flush()?;
        Ok(self.inner.into_inner()?)
    }
}

/// Runs `f`, which decodes Parquet from `path`, so that a panic inside the decoder (the
/// `parquet` crate panics on some corrupt pages) does not escape: it becomes an error naming
/// the file, and its message is not printed. The panic hook is replaced once per process by
/// one that stays silent on a thread inside `guarded` (a thread-local flag) and calls the
/// previous hook otherwise, so that guarded reads on several threads at once cannot leave a
/// wrong hook behind.
pub fn guarded<T>(path: &Path, f: impl FnOnce() -> anyhow::Result<T>) -> anyhow::Result<T> {
    use std::cell::Cell;
    use std::panic;
    thread_local! {
        static SILENT: Cell<bool> = const { Cell::new(false) };
    }
    static HOOK: std::sync::Once = std::sync::Once::new();
    HOOK.call_once(|| {
        let previous = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            if !SILENT.with(Cell::get) {
                previous(info);
            }
        }));
    });
    let was = SILENT.with(|s| s.replace(true));
    let result = panic::catch_unwind(panic::AssertUnwindSafe(f));
    SILENT.with(|s| s.set(was));
    match result {
        Ok(r) => r,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a decoder failure".into());
            Err(anyhow!(
                "{}: corrupt Parquet data (the decoder failed: {what})",
                path.display()
            ))
        }
    }
}

/// Opens a Parquet file read by a command: a regular file of at most
/// [`crate::output::MAX_PARQUET_BYTES`] (a FIFO or device is refused unread), its footer
/// decoded.
fn open(path: &Path) -> anyhow::Result<SerializedFileReader<File>> {
    let file = crate::output::open_input(path, "Parquet file", crate::output::MAX_PARQUET_BYTES)
        .map_err(|e| match e {
            crate::Failure::BadInput(m) => anyhow!(m),
            crate::Failure::Other(e) => e,
            _ => anyhow!("cannot read {}", path.display()),
        })?;
    SerializedFileReader::new(file)
        .with_context(|| format!("{}: not a Parquet file", path.display()))
}

/// The rows a Parquet file's footer declares.
pub fn row_count(path: &Path) -> anyhow::Result<u64> {
    guarded(path, || {
        let reader = open(path)?;
        let n = reader.metadata().file_metadata().num_rows();
        u64::try_from(n).map_err(|_| anyhow!("{}: a negative row count ({n})", path.display()))
    })
}

/// Calls `each` with every row of a `samples.parquet` written by [`Writer`], checking its
/// columns against `columns`, and its rows' count against its footer's. Corrupt data, or a
/// panic of the decoder ([`guarded`]), is an error naming the file.
pub fn read_rows(
    path: &Path,
    columns: &SampleColumns,
    each: &mut dyn FnMut(SampleRow) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    guarded(path, || read_rows_unguarded(path, columns, each))
}

fn read_rows_unguarded(
    path: &Path,
    columns: &SampleColumns,
    each: &mut dyn FnMut(SampleRow) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let reader = open(path)?;
    let schema = reader.metadata().file_metadata().schema_descr();
    let names: Vec<String> = schema
        .columns()
        .iter()
        .map(|c| c.name().to_string())
        .collect();
    if names != columns.names() {
        return Err(anyhow!(
            "{}: its columns are not this sweep's",
            path.display()
        ));
    }
    let declared = reader.metadata().file_metadata().num_rows();
    let width = columns.columns().len();
    let mut seen = 0i64;
    let rows = reader
        .get_row_iter(None)
        .with_context(|| format!("{}: corrupt Parquet data", path.display()))?;
    for (n, row) in rows.enumerate() {
        let bad = |what: &str| anyhow!("{} row {}: {what}", path.display(), n + 1);
        let row =
            row.with_context(|| format!("{} row {}: corrupt Parquet data", path.display(), n + 1))?;
        seen += 1;
        let f: Vec<&Field> = row.get_column_iter().map(|(_, f)| f).collect();
        if f.len() != width {
            return Err(bad(&format!("{} cells for {width} columns", f.len())));
        }
        let num = |x: &Field| -> anyhow::Result<Option<f64>> {
            match x {
                Field::Null => Ok(None),
                Field::Double(v) => Ok(Some(*v)),
                _ => Err(bad("a number column holds something else")),
            }
        };
        let req = |x: &Field| num(x)?.ok_or_else(|| bad("a required number is missing"));
        let text = |x: &Field| match x {
            Field::Str(s) => Ok(s.clone()),
            _ => Err(bad("a text column holds something else")),
        };
        let mut row = SampleRow {
            index: 0,
            values: Vec::with_capacity(width),
            kind: OutcomeKind::Completed,
            t: None,
            detail: String::new(),
            metrics: None,
        };
        let mut cells = Vec::with_capacity(columns.metrics().len());
        for (col, x) in columns.columns().iter().zip(&f) {
            match col.cell {
                Cell::Sample => {
                    row.index = match x {
                        Field::ULong(v) => *v,
                        Field::Long(v) => *v as u64,
                        _ => return Err(bad("index is not an integer")),
                    }
                }
                Cell::Parameter(_) => row.values.push(req(x)?),
                Cell::Outcome => {
                    let kind_name = text(x)?;
                    row.kind = OutcomeKind::parse(&kind_name)
                        .ok_or_else(|| bad(&format!("unknown outcome `{kind_name}`")))?;
                }
                Cell::OutcomeT => row.t = num(x)?,
                Cell::OutcomeDetail => row.detail = text(x)?,
                Cell::Metric(_) => cells.push(num(x)?),
            }
        }
        row.metrics = metrics_from_cells(columns.metrics(), &cells)
            .map_err(|_| bad("a required number is missing"))?;
        each(row)?;
    }
    if seen != declared {
        return Err(anyhow!(
            "{}: {seen} rows where its footer declares {declared}: the file is corrupt",
            path.display()
        ));
    }
    Ok(())
}

/// A Parquet table as plain CSV text (a header line; numbers in
/// shortest round-trip form, an empty cell for a null; text as is), for readers of either
/// format (`report --sweep`). Guarded as [`read_rows`]; at most `max_bytes` of text.
pub fn to_csv(path: &Path, max_bytes: usize) -> anyhow::Result<String> {
    guarded(path, || {
        let reader = open(path)?;
        let schema = reader.metadata().file_metadata().schema_descr();
        let mut out: String = schema
            .columns()
            .iter()
            .map(|c| c.name().to_string())
            .collect::<Vec<_>>()
            .join(",");
        out.push('\n');
        let rows = reader
            .get_row_iter(None)
            .with_context(|| format!("{}: corrupt Parquet data", path.display()))?;
        let mut b = ryu::Buffer::new();
        for (n, row) in rows.enumerate() {
            let row = row.with_context(|| {
                format!("{} row {}: corrupt Parquet data", path.display(), n + 1)
            })?;
            for (c, (_, f)) in row.get_column_iter().enumerate() {
                if c > 0 {
                    out.push(',');
                }
                match f {
                    Field::Null => {}
                    Field::Double(v) if v.is_finite() => out.push_str(b.format_finite(*v)),
                    Field::ULong(v) => out.push_str(&v.to_string()),
                    Field::Long(v) => out.push_str(&v.to_string()),
                    Field::Str(s) => out.push_str(&s.replace([',', '\n', '\r'], " ")),
                    _ => {
                        return Err(anyhow!(
                            "{} row {}: a cell of an unexpected type",
                            path.display(),
                            n + 1
                        ))
                    }
                }
            }
            out.push('\n');
            if out.len() > max_bytes {
                return Err(anyhow!(
                    "{}: more than {max_bytes} bytes as a table, the most accepted",
                    path.display()
                ));
            }
        }
        Ok(out)
    })
}

/// A table of `armhand_formats::compare` ([`Table`], e.g. `compare_samples.csv`'s, whose
/// rows are not [`SampleRow`]s) as Parquet with the same columns, built from the rows through
/// their column schema: a [`Data::Index`] column (`sample`) as a plain INT64
/// ([`SAMPLE_TYPE`]), a number column as a nullable double holding the exact values (null
/// where the CSV cell is empty), a label column as UTF-8 text.
pub fn from_table(table: &Table) -> anyhow::Result<Vec<u8>> {
    let fields = table
        .columns
        .iter()
        .map(|col| {
            let name = col.name.as_str();
            let t = match col.data {
                Data::Index(_) => sample_column(name),
                Data::Number(_) => Type::primitive_type_builder(name, Physical::DOUBLE)
                    .with_repetition(Repetition::OPTIONAL),
                Data::Text(_) => Type::primitive_type_builder(name, Physical::BYTE_ARRAY)
                    .with_converted_type(ConvertedType::UTF8)
                    .with_repetition(Repetition::REQUIRED),
            };
            Ok(Arc::new(t.build()?))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let schema = Arc::new(
        Type::group_type_builder("table")
            .with_fields(fields)
            .build()?,
    );
    let props = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_created_by(format!(
            "armhand {}",
            armhand::simulation::summary::PROGRAM.version
        ))
        .build();
    let mut w = SerializedFileWriter::new(Vec::new(), schema, Arc::new(props))?;
    let rows = table.columns.first().map_or(0, |c| match &c.data {
        Data::Index(v) => v.len(),
        Data::Number(v) => v.len(),
        Data::Text(v) => v.len(),
    });
    let mut start = 0;
    while start < rows {
        let end = (start + ROW_GROUP).min(rows);
        let mut rg = w.next_row_group()?;
        let mut cols = table.columns.iter();
        while let Some(mut col) = rg.next_column()? {
            let Some(column) = cols.next() else {
                return Err(anyhow!(
                    "the Parquet schema has more columns than the table"
                ));
            };
            match &column.data {
                Data::Index(v) => {
                    let v: Vec<i64> = v[start..end].iter().map(|&i| i as i64).collect();
                    col.typed::<Int64Type>().write_batch(&v, None, None)?;
                }
                Data::Number(v) => {
                    let cells = &v[start..end];
                    let values: Vec<f64> = cells.iter().flatten().copied().collect();
                    let defs: Vec<i16> = cells.iter().map(|c| i16::from(c.is_some())).collect();
                    col.typed::<DoubleType>()
                        .write_batch(&values, Some(&defs), None)?;
                }
                Data::Text(v) => {
                    let v: Vec<ByteArray> =
                        v[start..end].iter().map(|&s| ByteArray::from(s)).collect();
                    col.typed::<ByteArrayType>().write_batch(&v, None, None)?;
                }
            }
            col.close()?;
        }
        rg.close()?;
        start = end;
    }
    Ok(w.into_inner()?)
}

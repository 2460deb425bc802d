//! `armhand sweep --format parquet` and `armhand merge` across formats: the same columns
//! and the exact f64 values as `samples.csv`, shards of either format merged to either.

use armhand_cli::parquet_table;
use std::fs;
use std::path::Path;
use std::process::Command;

fn ok(dir: &Path, args: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_armhand"))
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "armhand {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// The `sample` column is a plain INT64 (Int64 to Arrow, polars and pandas, the type their
/// CSV readers infer for the CSV's column), not UINT_64 and not a double.
fn assert_sample_is_int64(path: &Path) {
    use parquet::basic::{ConvertedType, Type as Physical};
    use parquet::file::reader::{FileReader, SerializedFileReader};
    let reader = SerializedFileReader::new(fs::File::open(path).unwrap()).unwrap();
    let schema = reader.metadata().file_metadata().schema_descr_ptr();
    let c = schema.column(0);
    assert_eq!(c.name(), "sample", "{}", path.display());
    assert_eq!(c.physical_type(), Physical::INT64, "{}", path.display());
    assert_eq!(
        c.converted_type(),
        ConvertedType::NONE,
        "{}",
        path.display()
    );
    assert!(c.logical_type().is_none(), "{}", path.display());
}

/// The rows of a Parquet table, written back as samples.csv lines.
fn parquet_as_csv(path: &Path, header: &str, dims: usize, fingers: usize) -> String {
    let names: Vec<String> = header.split(',').map(String::from).collect();
    let columns = armhand_formats::samples::SampleColumns::new(&names[1..=dims], fingers);
    assert_eq!(columns.header(), header);
    let mut out = format!("{header}\n");
    parquet_table::read_rows(path, &columns, &mut |row| {
        out.push_str(&columns.format_row(&row));
        Ok(())
    })
    .unwrap();
    out
}

#[test]
fn parquet_holds_the_csv_values_and_merges_both_ways() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    fs::write(
        d.join("s.toml"),
        // A short horizon over the paper's set, where some samples leave their branch at once
        // (empty cells, nulls in Parquet).
        "[simulation]\nhorizon = 1.0\nsettle_time = 0.5\n",
    )
    .unwrap();
    let common = ["s.toml", "--samples", "60", "--seed", "7", "--quiet"];
    fn with<'a>(common: &[&'a str], extra: &[&'a str]) -> Vec<&'a str> {
        [common, extra].concat()
    }
    ok(
        d,
        &[&["sweep"][..], &with(&common, &["--out", "csv"])].concat(),
    );
    ok(
        d,
        &[
            &["sweep"][..],
            &with(&common, &["--out", "pq", "--format", "parquet"]),
        ]
        .concat(),
    );
    assert!(!d.join("pq/samples.csv").exists());
    assert_sample_is_int64(&d.join("pq/samples.parquet"));
    let csv = fs::read_to_string(d.join("csv/samples.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    let dims = header.split(',').count() - 1 - 3 - 5 - 3 - 2;
    assert_eq!(
        parquet_as_csv(&d.join("pq/samples.parquet"), header, dims, 3),
        csv
    );
    // summary.json names the table it wrote.
    let summary = fs::read_to_string(d.join("pq/summary.json")).unwrap();
    assert!(summary.contains("\"samples.parquet\""));

    // One shard in each format; merged to CSV it is the whole sweep's file, byte for byte.
    ok(
        d,
        &[
            &["sweep"][..],
            &with(
                &common,
                &["--shard", "1/2", "--out", "a", "--format", "parquet"],
            ),
        ]
        .concat(),
    );
    ok(
        d,
        &[
            &["sweep"][..],
            &with(&common, &["--shard", "2/2", "--out", "b"]),
        ]
        .concat(),
    );
    ok(
        d,
        &[
            "merge", "a", "b", "--out", "m", "--format", "csv", "--quiet",
        ],
    );
    assert_eq!(fs::read_to_string(d.join("m/samples.csv")).unwrap(), csv);
    // Merged to Parquet (the first shard's format by default): the same bytes as the
    // whole sweep written as Parquet.
    ok(d, &["merge", "a", "b", "--out", "mp", "--quiet"]);
    assert_eq!(
        fs::read(d.join("mp/samples.parquet")).unwrap(),
        fs::read(d.join("pq/samples.parquet")).unwrap()
    );
    // Writing the other format into a folder removes the stale table.
    ok(
        d,
        &[
            &["sweep"][..],
            &with(&common, &["--out", "csv", "--format", "parquet"]),
        ]
        .concat(),
    );
    assert!(!d.join("csv/samples.csv").exists() && d.join("csv/samples.parquet").exists());
}

#[test]
fn a_damaged_parquet_shard_is_bad_input() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let base = ["--samples", "10", "--seed", "1", "--quiet"];
    ok(
        d,
        &[
            &["sweep"][..],
            &base,
            &["--shard", "1/2", "--out", "a", "--format", "parquet"],
        ]
        .concat(),
    );
    ok(
        d,
        &[&["sweep"][..], &base, &["--shard", "2/2", "--out", "b"]].concat(),
    );
    fs::write(d.join("a/samples.parquet"), b"not parquet").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_armhand"))
        .current_dir(d)
        .args(["merge", "a", "b", "--out", "m"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("a/samples.parquet: not a Parquet file"));
    assert!(!d.join("m").exists());
}

#[test]
fn compare_sweep_writes_its_table_as_parquet_with_the_csv_values() {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    fs::write(
        d.join("s.toml"),
        "[simulation]\nhorizon = 0.5\nsettle_time = 0.25\n",
    )
    .unwrap();
    let args = [
        "compare",
        "s.toml",
        "--sweep",
        "--samples",
        "6",
        "--seed",
        "2",
        "--quiet",
    ];
    ok(d, &[&args[..], &["--out", "c"]].concat());
    ok(
        d,
        &[&args[..], &["--out", "p", "--format", "parquet"]].concat(),
    );
    assert!(!d.join("p/compare_samples.csv").exists());
    assert_sample_is_int64(&d.join("p/compare_samples.parquet"));
    let csv = fs::read_to_string(d.join("c/compare_samples.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let reader =
        SerializedFileReader::new(fs::File::open(d.join("p/compare_samples.parquet")).unwrap())
            .unwrap();
    let names: Vec<String> = reader
        .metadata()
        .file_metadata()
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name().to_string())
        .collect();
    assert_eq!(names, header);
    let mut n = 0;
    for (row, line) in reader.get_row_iter(None).unwrap().zip(lines) {
        let row = row.unwrap();
        for ((_, f), cell) in row.get_column_iter().zip(line.split(',')) {
            match f {
                Field::Null => assert_eq!(cell, ""),
                Field::Double(v) => assert_eq!(v.to_bits(), cell.parse::<f64>().unwrap().to_bits()),
                Field::Long(v) => assert_eq!(v.to_string(), cell),
                Field::Str(s) => assert_eq!(s, cell),
                other => panic!("unexpected {other:?}"),
            }
        }
        n += 1;
    }
    assert_eq!(n, csv.lines().count() - 1);
    let json = fs::read_to_string(d.join("p/compare.json")).unwrap();
    assert!(json.contains("compare_samples.parquet"));
}

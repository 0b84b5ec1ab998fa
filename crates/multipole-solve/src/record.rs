//! The CSV recorder: a header with units, then one row per record, written as it comes so that a
//! run that fails or is interrupted keeps what it computed.

use std::io::Write;

/// Writes rows of numbers under a header.
#[derive(Debug)]
pub struct Recorder<W: Write> {
    out: csv::Writer<W>,
    rows: u64,
}

impl Recorder<std::fs::File> {
    /// A recorder writing to a new file.
    pub fn create(
        path: &std::path::Path,
        header: &[String],
    ) -> std::io::Result<Recorder<std::fs::File>> {
        Recorder::new(std::fs::File::create(path)?, header)
    }
}

impl<W: Write> Recorder<W> {
    pub fn new(out: W, header: &[String]) -> std::io::Result<Recorder<W>> {
        let mut out = csv::WriterBuilder::new().from_writer(out);
        out.write_record(header).map_err(std::io::Error::other)?;
        out.flush()?;
        Ok(Recorder { out, rows: 0 })
    }

    /// Writes one row; flushes every 64 rows (and at [`Recorder::finish`] or drop).
    pub fn row(&mut self, values: &[f64]) -> std::io::Result<()> {
        self.labelled_row(values, None, &[])
    }

    /// Writes one row of numbers with a text field between them (`before`, `label`, `after`):
    /// a table whose rows name what they are about, quoted as CSV needs.
    pub fn labelled_row(
        &mut self,
        before: &[f64],
        label: Option<&str>,
        after: &[f64],
    ) -> std::io::Result<()> {
        // The shortest text that reads back as the same number (`NaN`, `inf` as they are).
        let mut text = ryu::Buffer::new();
        for v in before {
            self.out
                .write_field(text.format(*v))
                .map_err(std::io::Error::other)?;
        }
        if let Some(label) = label {
            self.out.write_field(label).map_err(std::io::Error::other)?;
        }
        for v in after {
            self.out
                .write_field(text.format(*v))
                .map_err(std::io::Error::other)?;
        }
        self.out
            .write_record(None::<&[u8]>)
            .map_err(std::io::Error::other)?;
        self.rows += 1;
        if self.rows.is_multiple_of(64) {
            self.out.flush()?;
        }
        Ok(())
    }

    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Flushes what is buffered.
    pub fn finish(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_read_back_exactly() {
        let mut buf = Vec::new();
        {
            let mut r =
                Recorder::new(&mut buf, &["t [s]".to_string(), "a.x [m]".to_string()]).unwrap();
            r.row(&[0.1, 1.0 / 3.0]).unwrap();
            r.finish().unwrap();
        }
        let text = String::from_utf8(buf).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("t [s],a.x [m]"));
        let row: Vec<f64> = lines
            .next()
            .unwrap()
            .split(',')
            .map(|v| v.parse().unwrap())
            .collect();
        assert_eq!(row, [0.1, 1.0 / 3.0]);
    }

    #[test]
    fn numbers_are_written_short_and_read_back_as_they_were() {
        let values = [
            0.0,
            100.0,
            -2.5e-7,
            1.2345e16,
            f64::NAN,
            f64::INFINITY,
            1e-300,
        ];
        let mut buf = Vec::new();
        {
            let head: Vec<String> = (0..values.len()).map(|k| format!("v{k}")).collect();
            let mut r = Recorder::new(&mut buf, &head).unwrap();
            r.row(&values).unwrap();
            r.finish().unwrap();
        }
        let text = String::from_utf8(buf).unwrap();
        let row = text.lines().nth(1).unwrap();
        assert_eq!(row, "0.0,100.0,-2.5e-7,1.2345e16,NaN,inf,1e-300");
        for (v, t) in values.iter().zip(row.split(',')) {
            let back: f64 = t.parse().unwrap();
            assert!(back == *v || (back.is_nan() && v.is_nan()), "{t}");
        }
    }
}

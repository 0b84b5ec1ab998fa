//! The CSV recorder: a header with units, then one row per record, written as it comes so that a
//! run that fails or is interrupted keeps what it computed.

use std::io::Write;

/// Writes rows of numbers under a header.
#[derive(Debug)]
pub struct Recorder<W: Write> {
    out: csv::Writer<W>,
    rows: u64,
    buf: Vec<String>,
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
        Ok(Recorder {
            out,
            rows: 0,
            buf: Vec::new(),
        })
    }

    /// Writes one row; flushes every 64 rows (and at [`Recorder::finish`] or drop).
    pub fn row(&mut self, values: &[f64]) -> std::io::Result<()> {
        self.buf.clear();
        // `{:?}` prints the shortest text that reads back as the same number.
        self.buf.extend(values.iter().map(|v| format!("{v:?}")));
        self.out
            .write_record(&self.buf)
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
}

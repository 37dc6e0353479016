//! A table built once and drawn two ways: as aligned plain-text columns for
//! a terminal, and as a markdown table for a document.
//!
//! Owns the layout of a table (column widths, alignment, the gaps between
//! columns, markdown's separator line and its escaping). It must not know
//! what the cells mean or how a figure is formatted: callers hand it
//! strings. Pure: it returns text and never writes it anywhere.

use std::fmt::Write as _;

/// Which side of its column a cell keeps to in the text drawing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Align {
    /// Padded on the right (names, prose).
    Left,
    /// Padded on the left (figures).
    Right,
}

/// One column: its header, its alignment, the least width it takes in the
/// text drawing and the spaces that part it from the column before.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Column {
    header: String,
    markdown_header: Option<String>,
    align: Align,
    width: usize,
    gap: usize,
}

impl Column {
    /// A column whose cells keep to the left.
    #[must_use]
    pub fn left(header: &str) -> Self {
        Self::new(header, Align::Left)
    }

    /// A column whose cells keep to the right.
    #[must_use]
    pub fn right(header: &str) -> Self {
        Self::new(header, Align::Right)
    }

    fn new(header: &str, align: Align) -> Self {
        Self {
            header: header.to_string(),
            markdown_header: None,
            align,
            width: 0,
            gap: 0,
        }
    }

    /// At least `width` characters wide in the text drawing (wider when a
    /// cell or the header needs it).
    #[must_use]
    pub fn width(mut self, width: usize) -> Self {
        self.width = width;
        self
    }

    /// `gap` spaces before the column in the text drawing, whatever its
    /// cells hold, so that a full cell never runs into its neighbour.
    #[must_use]
    pub fn gap(mut self, gap: usize) -> Self {
        self.gap = gap;
        self
    }

    /// A header for the markdown drawing alone: a document has room for a
    /// longer one than a terminal's column.
    #[must_use]
    pub fn markdown_header(mut self, header: &str) -> Self {
        self.markdown_header = Some(header.to_string());
        self
    }
}

/// One row of a table of `N` columns.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Row<const N: usize> {
    /// A cell in every column.
    Cells([String; N]),
    /// A label with nothing to show past it, and what to say instead.
    Absent {
        label: String,
        text: String,
        markdown: String,
    },
}

/// A table of `N` columns: the headers and the rows, in order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Table<const N: usize> {
    columns: [Column; N],
    rows: Vec<Row<N>>,
}

impl<const N: usize> Table<N> {
    /// A table with these columns and no rows yet.
    #[must_use]
    pub fn new(columns: [Column; N]) -> Self {
        Self {
            columns,
            rows: Vec::new(),
        }
    }

    /// Adds a row, one cell a column.
    pub fn row(&mut self, cells: [String; N]) {
        self.rows.push(Row::Cells(cells));
    }

    /// Adds a row that has only its first cell, `label`. The text drawing
    /// puts `text` in the second column and its gap (it does not widen the
    /// column); markdown puts a dash in each middle cell and `markdown` in
    /// the last.
    pub fn absent(&mut self, label: String, text: &str, markdown: &str) {
        self.rows.push(Row::Absent {
            label,
            text: text.to_string(),
            markdown: markdown.to_string(),
        });
    }

    /// The rows as aligned columns under their headers, a line each, with
    /// no trailing spaces.
    #[must_use]
    pub fn text(&self) -> String {
        let widths = self.widths();
        let mut out = String::new();
        let headers: [&str; N] = std::array::from_fn(|i| self.columns[i].header.as_str());
        self.text_line(&mut out, &widths, &headers);
        for row in &self.rows {
            match row {
                Row::Cells(cells) => {
                    let cells: [&str; N] = std::array::from_fn(|i| cells[i].as_str());
                    self.text_line(&mut out, &widths, &cells);
                }
                Row::Absent { label, text, .. } => {
                    let mut line = String::new();
                    if let (Some(first), Some(&w)) = (self.columns.first(), widths.first()) {
                        pad(&mut line, first, w, label);
                    }
                    // The note takes the second column's gap as well.
                    if let (Some(second), Some(&w)) = (self.columns.get(1), widths.get(1)) {
                        let merged = Column {
                            gap: 0,
                            ..second.clone()
                        };
                        pad(&mut line, &merged, second.gap + w, text);
                    }
                    out.push_str(line.trim_end());
                    out.push('\n');
                }
            }
        }
        out
    }

    /// Each column's width: its least, or its widest cell or header.
    fn widths(&self) -> [usize; N] {
        std::array::from_fn(|i| {
            let cells = self.rows.iter().filter_map(|row| match row {
                Row::Cells(cells) => Some(cells[i].as_str()),
                Row::Absent { label, .. } => (i == 0).then_some(label.as_str()),
            });
            std::iter::once(self.columns[i].header.as_str())
                .chain(cells)
                .map(|s| s.chars().count())
                .fold(self.columns[i].width, usize::max)
        })
    }

    fn text_line(&self, out: &mut String, widths: &[usize; N], cells: &[&str; N]) {
        let mut line = String::new();
        for ((column, &width), cell) in self.columns.iter().zip(widths).zip(cells) {
            pad(&mut line, column, width, cell);
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }

    /// The rows as a markdown table: the header line, the separator, a
    /// line a row. A `|` in a cell is escaped, a line break becomes a space.
    #[must_use]
    pub fn markdown(&self) -> String {
        let mut out = String::new();
        let headers = self
            .columns
            .iter()
            .map(|c| c.markdown_header.as_deref().unwrap_or(&c.header));
        markdown_line(&mut out, headers);
        out.push('|');
        for _ in 0..N {
            out.push_str("---|");
        }
        out.push('\n');
        for row in &self.rows {
            match row {
                Row::Cells(cells) => markdown_line(&mut out, cells.iter().map(String::as_str)),
                Row::Absent {
                    label, markdown, ..
                } => {
                    let middle = N.saturating_sub(2);
                    let last = (N > 1).then_some(markdown.as_str());
                    let cells = std::iter::once(label.as_str())
                        .chain(std::iter::repeat_n("-", middle))
                        .chain(last);
                    markdown_line(&mut out, cells);
                }
            }
        }
        out
    }
}

/// `cell` after the column's gap, padded to `width` on the column's side
/// (a line break in it drawn as a space: a row is one line).
fn pad(line: &mut String, column: &Column, width: usize, cell: &str) {
    line.extend(std::iter::repeat_n(' ', column.gap));
    let cell = one_line(cell);
    let _ = match column.align {
        Align::Left => write!(line, "{cell:<width$}"),
        Align::Right => write!(line, "{cell:>width$}"),
    };
}

/// `cell` with its line breaks as spaces (as many characters as before).
fn one_line(cell: &str) -> std::borrow::Cow<'_, str> {
    if cell.contains(['\n', '\r']) {
        cell.replace(['\n', '\r'], " ").into()
    } else {
        cell.into()
    }
}

fn markdown_line<'a>(out: &mut String, cells: impl Iterator<Item = &'a str>) {
    out.push('|');
    for cell in cells {
        out.push(' ');
        out.push_str(&one_line(cell).replace('|', "\\|"));
        out.push_str(" |");
    }
    out.push('\n');
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two() -> Table<3> {
        Table::new([
            Column::left("name").width(6),
            Column::right("value").gap(1).width(5),
            Column::left("note").gap(2),
        ])
    }

    fn cells(a: &str, b: &str, c: &str) -> [String; 3] {
        [a.to_string(), b.to_string(), c.to_string()]
    }

    #[test]
    fn text_pads_each_column_to_its_side() {
        let mut t = two();
        t.row(cells("a", "1.5", "x"));
        t.row(cells("bb", "10.25", ""));
        assert_eq!(
            t.text(),
            "name   value  note\n\
             a        1.5  x\n\
             bb     10.25\n"
        );
    }

    #[test]
    fn a_cell_wider_than_its_column_widens_it_for_every_row() {
        let mut t = two();
        t.row(cells("a name longer than six", "1", "x"));
        t.row(cells("b", "1234567", "y"));
        assert_eq!(
            t.text(),
            "name                     value  note\n\
             a name longer than six       1  x\n\
             b                      1234567  y\n"
        );
        // Widths count characters, not bytes.
        let mut t = Table::new([Column::left("k"), Column::right("v").gap(1)]);
        t.row(["N²m²".to_string(), "1".to_string()]);
        t.row(["ab".to_string(), "2".to_string()]);
        assert_eq!(t.text(), "k    v\nN²m² 1\nab   2\n");
    }

    #[test]
    fn an_absent_row_says_so_in_each_drawing() {
        let mut t = Table::new([
            Column::left("m").width(4),
            Column::right("p50").gap(1).width(3),
            Column::right("n").gap(1),
        ]);
        t.row(cells("x", "1.0", "5"));
        t.absent("y".to_string(), "(none)", "not measured");
        assert_eq!(t.text(), "m    p50 n\nx    1.0 5\ny   (none)\n");
        assert_eq!(
            t.markdown(),
            "| m | p50 | n |\n|---|---|---|\n| x | 1.0 | 5 |\n| y | - | not measured |\n"
        );
    }

    #[test]
    fn an_empty_table_is_its_headers() {
        let t = two();
        assert_eq!(t.text(), "name   value  note\n");
        assert_eq!(t.markdown(), "| name | value | note |\n|---|---|---|\n");
        let none: Table<0> = Table::new([]);
        assert_eq!(none.text(), "\n");
        assert_eq!(none.markdown(), "|\n|\n");
    }

    #[test]
    fn markdown_escapes_bars_and_takes_its_own_headers() {
        let mut t = Table::new([
            Column::left("measurement [us]").markdown_header("measurement"),
            Column::right("p50").markdown_header("p50 (us)"),
        ]);
        t.row(["a | b".to_string(), "two\nlines".to_string()]);
        assert_eq!(
            t.markdown(),
            "| measurement | p50 (us) |\n|---|---|\n| a \\| b | two lines |\n"
        );
        // The text drawing keeps the short headers and the bar.
        assert_eq!(
            t.text(),
            "measurement [us]      p50\n\
             a | b           two lines\n"
        );
    }
}

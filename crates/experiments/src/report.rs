//! Markdown reports: a title, the command that reproduced them, paragraphs, tables and images.

use crate::error::Result;
use std::path::{Path, PathBuf};

/// A report being written.
pub struct Report {
    text: String,
}

impl Report {
    /// A report titled `name`, reproduced by `command`.
    pub fn new(name: &str, command: &str) -> Self {
        Report {
            text: format!("# Experiment: {name}\n\nReproduce with:\n\n```\n{command}\n```\n\n"),
        }
    }

    /// A paragraph (or list item) line.
    pub fn line(&mut self, text: &str) {
        self.text.push_str(text);
        self.text.push_str("\n\n");
    }

    /// A table with `header` and `rows`.
    pub fn table(&mut self, header: &[&str], rows: &[Vec<String>]) {
        self.text.push_str(&format!("| {} |\n", header.join(" | ")));
        self.text.push_str(&format!(
            "|{}\n",
            header.iter().map(|_| "---|").collect::<String>()
        ));
        for r in rows {
            self.text.push_str(&format!("| {} |\n", r.join(" | ")));
        }
        self.text.push('\n');
    }

    /// An image beside the report.
    pub fn image(&mut self, file: &str, caption: &str) {
        self.text.push_str(&format!("![{caption}]({file})\n\n"));
    }

    /// Writes the report atomically and returns its path.
    pub fn write(&self, path: &Path) -> Result<PathBuf> {
        geom::write_atomic(path, self.text.as_bytes())?;
        Ok(path.to_path_buf())
    }
}

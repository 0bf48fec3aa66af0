//! What `ros2 bag info` prints.

use std::fmt;
use std::path::{Path, PathBuf};

use super::reader::*;
use super::*;

/// What `ros2 bag info` shows about a bag.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BagInfo {
    /// The bag's path.
    pub path: PathBuf,
    /// Names of its MCAP files.
    pub files: Vec<String>,
    /// Total size of the MCAP files (bytes).
    pub size_bytes: u64,
    /// Storage identifier (`mcap`).
    pub storage_identifier: String,
    /// First log time (ns).
    pub start_time_ns: u64,
    /// Last log time (ns).
    pub end_time_ns: u64,
    /// Number of messages.
    pub message_count: u64,
    /// The topics.
    pub topics: Vec<TopicInfo>,
    /// Files that were cut short (read up to their last complete record).
    pub truncated: Vec<super::reader::Truncated>,
}

impl BagInfo {
    /// `end - start` (ns).
    pub fn duration_ns(&self) -> u64 {
        self.end_time_ns - self.start_time_ns
    }
}

/// Reads the summary of the bag at `path` (see [`BagReader::open`]). Its `Display` is laid out
/// like `ros2 bag info` (times in UTC).
pub fn info(path: impl AsRef<Path>) -> Result<BagInfo, BagError> {
    let reader = BagReader::open(path)?;
    Ok(BagInfo {
        path: reader.path.clone(),
        files: reader
            .files
            .iter()
            .map(|f| {
                f.path
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_else(|| f.path.display().to_string())
            })
            .collect(),
        size_bytes: reader.size_bytes(),
        storage_identifier: "mcap".to_owned(),
        start_time_ns: reader.start_time_ns,
        end_time_ns: reader.end_time_ns,
        message_count: reader.message_count,
        topics: reader.topics(),
        truncated: reader.truncated(),
    })
}

pub(super) fn format_size(bytes: u64) -> String {
    const UNITS: [&str; 5] = ["B", "KiB", "MiB", "GiB", "TiB"];
    if bytes < 1024 {
        return format!("{bytes} B");
    }
    let mut value = bytes as f64;
    let mut unit = 0;
    while value >= 1024.0 && unit < UNITS.len() - 1 {
        value /= 1024.0;
        unit += 1;
    }
    format!("{value:.1} {}", UNITS[unit])
}

/// `Mon dd yyyy HH:MM:SS.mmm (secs.nanos)` in UTC, like `ros2 bag info`.
pub(super) fn format_time(ns: u64) -> String {
    const MONTHS: [&str; 12] = [
        "Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec",
    ];
    let secs = ns / 1_000_000_000;
    let nanos = ns % 1_000_000_000;
    let days = (secs / 86_400) as i64;
    let tod = secs % 86_400;
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    let month_name = MONTHS
        .get(usize::try_from(month - 1).unwrap_or(0))
        .copied()
        .unwrap_or("???");
    format!(
        "{month_name} {day:>2} {year} {:02}:{:02}:{:02}.{:03} ({secs}.{nanos:09})",
        tod / 3600,
        tod % 3600 / 60,
        tod % 60,
        nanos / 1_000_000
    )
}

impl fmt::Display for BagInfo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        const INDENT: &str = "                   ";
        writeln!(f)?;
        for (i, file) in self.files.iter().enumerate() {
            let label = if i == 0 {
                "Files:             "
            } else {
                INDENT
            };
            writeln!(f, "{label}{file}")?;
        }
        writeln!(f, "Bag size:          {}", format_size(self.size_bytes))?;
        writeln!(f, "Storage id:        {}", self.storage_identifier)?;
        writeln!(
            f,
            "Duration:          {:.3}s",
            self.duration_ns() as f64 * 1e-9
        )?;
        writeln!(f, "Start:             {}", format_time(self.start_time_ns))?;
        writeln!(f, "End:               {}", format_time(self.end_time_ns))?;
        writeln!(f, "Messages:          {}", self.message_count)?;
        for t in &self.truncated {
            writeln!(f, "Cut short:         {t}")?;
        }
        if self.topics.is_empty() {
            writeln!(f, "Topic information: ")?;
        }
        let name_width = self.topics.iter().map(|t| t.name.len()).max().unwrap_or(0);
        let type_width = self
            .topics
            .iter()
            .map(|t| t.type_name.len())
            .max()
            .unwrap_or(0);
        let count_width = self
            .topics
            .iter()
            .map(|t| t.message_count.to_string().len())
            .max()
            .unwrap_or(0);
        for (i, t) in self.topics.iter().enumerate() {
            let label = if i == 0 {
                "Topic information: "
            } else {
                INDENT
            };
            writeln!(
                f,
                "{label}Topic: {:<name_width$} | Type: {:<type_width$} | Count: {:<count_width$} | Serialization Format: {}",
                t.name, t.type_name, t.message_count, t.serialization_format
            )?;
        }
        Ok(())
    }
}

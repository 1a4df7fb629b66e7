//! The versioned model file (spec `method.md` section 7): every setting and
//! every fitted number of an [`Assessor`], as JSON, read back with full
//! validation and written atomically.

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{AssessError, Result};
use crate::method::{Assessor, AssessorConfig};
use crate::mts::MahalanobisSpace;
use crate::rbf::RbfNetwork;

/// Identifies a model file.
pub const FORMAT: &str = "hsa-assessor";
/// The model-file version this build writes and reads.
pub const VERSION: u32 = 1;

/// The file as written.
#[derive(Serialize)]
struct Written<'a> {
    format: &'a str,
    version: u32,
    config: &'a AssessorConfig,
    observer: &'a RbfNetwork,
    threshold: &'a RbfNetwork,
    space: &'a MahalanobisSpace,
    shape: f64,
}

/// The file as read: every field named, no other allowed.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Read {
    #[allow(dead_code)]
    format: String,
    #[allow(dead_code)]
    version: u32,
    config: AssessorConfig,
    observer: RbfNetwork,
    threshold: RbfNetwork,
    space: MahalanobisSpace,
    shape: f64,
}

#[derive(Deserialize)]
struct Header {
    format: Option<String>,
    version: Option<u32>,
}

impl Assessor {
    /// The versioned JSON model file.
    pub fn to_json(&self) -> Result<String> {
        serde_json::to_string_pretty(&Written {
            format: FORMAT,
            version: VERSION,
            config: &self.config,
            observer: &self.observer,
            threshold: &self.threshold,
            space: &self.space,
            shape: self.shape,
        })
        .map_err(|e| AssessError::ModelFile(e.to_string()))
    }

    /// Reads and validates a model file.
    pub fn from_json(text: &str) -> Result<Self> {
        let header: Header = serde_json::from_str(text)
            .map_err(|e| AssessError::ModelFile(format!("not a JSON model file: {e}")))?;
        if header.format.as_deref() != Some(FORMAT) {
            return Err(AssessError::ModelFile(format!(
                "format is {:?}, expected {FORMAT:?}",
                header.format
            )));
        }
        if header.version != Some(VERSION) {
            return Err(AssessError::ModelFile(format!(
                "version {:?} is not supported (this build reads version {VERSION})",
                header.version
            )));
        }
        let file: Read =
            serde_json::from_str(text).map_err(|e| AssessError::ModelFile(e.to_string()))?;
        let model = Assessor {
            config: file.config,
            observer: file.observer,
            threshold: file.threshold,
            space: file.space,
            shape: file.shape,
        };
        model.validate().map_err(|e| match e {
            AssessError::ModelFile(_) => e,
            other => AssessError::ModelFile(other.to_string()),
        })?;
        Ok(model)
    }

    /// Reads a model file from disk.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| io_error(path, &e))?;
        Self::from_json(&text)
    }

    /// Writes the model file so that `path` holds either the old file or
    /// the whole new one, never a part: the JSON is made first, written to
    /// a temporary file in the same folder, flushed to disk, then renamed
    /// over `path`.
    pub fn save(&self, path: &Path) -> Result<()> {
        let text = self.to_json()?;
        write_atomically(path, text.as_bytes())
    }
}

fn io_error(path: &Path, err: &std::io::Error) -> AssessError {
    AssessError::Io {
        path: path.display().to_string(),
        reason: err.to_string(),
    }
}

/// Writes `bytes` to `path` through a temporary file and a rename.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| io_error(path, &std::io::Error::other("not a file name")))?;
    let mut temporary = folder.join(format!(
        ".{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id()
    ));
    let mut attempt = 0;
    loop {
        attempt += 1;
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&temporary)
        {
            Ok(mut file) => {
                let written = file
                    .write_all(bytes)
                    .and_then(|()| file.sync_all())
                    .and_then(|()| std::fs::rename(&temporary, path));
                if let Err(err) = written {
                    let _ = std::fs::remove_file(&temporary);
                    return Err(io_error(path, &err));
                }
                // the rename itself reaches the disk with the folder
                if let Ok(dir) = std::fs::File::open(&folder) {
                    let _ = dir.sync_all();
                }
                return Ok(());
            }
            Err(err) if err.kind() == std::io::ErrorKind::AlreadyExists && attempt < 100 => {
                temporary.set_extension(format!("{attempt}.tmp"));
            }
            Err(err) => return Err(io_error(path, &err)),
        }
    }
}

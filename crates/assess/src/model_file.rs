//! The versioned model file (spec `method.md` section 7): every setting and
//! every fitted number of an [`Assessor`], as JSON, read back with full
//! validation and written atomically.

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::channels::Channel;
use crate::envelope::Envelope;
use crate::error::{AssessError, Result};
use crate::health::{ArFeature, HealthModel};
use crate::method::{Assessor, AssessorConfig};
use crate::mts::MahalanobisSpace;
use crate::rbf::RbfNetwork;
use crate::synchronous::SynchronousAverage;

/// Identifies a model file.
pub const FORMAT: &str = "hsa-assessor";
/// The model-file version this build writes. Version 6 adds the file's
/// `checksum` (the CRC-32 of its JSON: a file damaged on disk or in transit is
/// refused; a file without one, edited by hand, is read as it is). Version 5 takes the health
/// inputs' AR part as Fisher's z of the reflection coefficients
/// (`health.ar_feature = "fisher_z"`, [`crate::health::ArFeature`]; a
/// version-4 or older model keeps its coefficients). Version 4 added the setting
/// `synchronous` and the synchronous average of a model of whole cycles
/// (a version-3 model of whole cycles reads as `synchronous = false`: it
/// was fitted without). Version 3 added the
/// extra channels, cyclic spots, the envelope of the training run and the
/// alarm on the distance and on both
/// sides of the severity; version 2 (the alarm on the upper severity limit
/// alone) and version 1 (the paper's outputs without the health
/// calibration) are read too, and written for a model that came from one.
pub const VERSION: u32 = 6;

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
    #[serde(skip_serializing_if = "Option::is_none")]
    health: Option<&'a HealthModel>,
    #[serde(skip_serializing_if = "<[Channel]>::is_empty")]
    channels: &'a [Channel],
    #[serde(skip_serializing_if = "Option::is_none")]
    envelope: Option<&'a Envelope>,
    #[serde(skip_serializing_if = "Option::is_none")]
    synchronous: Option<&'a SynchronousAverage>,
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
    #[serde(default)]
    health: Option<HealthModel>,
    #[serde(default)]
    channels: Vec<Channel>,
    #[serde(default)]
    envelope: Option<Envelope>,
    #[serde(default)]
    synchronous: Option<SynchronousAverage>,
}

#[derive(Deserialize)]
struct Header {
    format: Option<String>,
    version: Option<u32>,
}

impl Assessor {
    /// The versioned JSON model file.
    pub fn to_json(&self) -> Result<String> {
        let version = self.file_version();
        let written = serde_json::to_value(Written {
            format: FORMAT,
            version,
            config: &self.config,
            observer: &self.observer,
            threshold: &self.threshold,
            space: &self.space,
            shape: self.shape,
            health: self.health.as_ref(),
            channels: &self.channels,
            // the envelope came with version 3; older files go without
            envelope: self.envelope.as_ref().filter(|_| version >= 3),
            synchronous: self.synchronous.as_ref(),
        })
        .map_err(|e| AssessError::ModelFile(e.to_string()))?;
        sealed(written, version >= 6)
    }

    /// The version of the file this model is written as: 1, 2 or 4 for a
    /// model read from such a file (1: no health calibration, channels or
    /// envelope; 2: the upper severity alarm alone; 4: the health inputs'
    /// AR coefficients), else 5. A model fitted on a run too short for the
    /// health calibration has no `health` field: it keeps its channels,
    /// envelope and average.
    pub fn file_version(&self) -> u32 {
        let newer = !self.channels.is_empty()
            || self.envelope.is_some()
            || self.synchronous.is_some()
            || self.config.whole_cycles;
        match &self.health {
            None if !newer => 1,
            Some(h) if h.distance_limit.is_none() && !newer => 2,
            Some(h) if h.ar_feature == ArFeature::Coefficients => 4,
            _ => VERSION,
        }
    }

    /// Reads and validates a model file.
    pub fn from_json(text: &str) -> Result<Self> {
        let header: Header = serde_json::from_str(text)
            .map_err(|e| AssessError::ModelFile(format!("not a JSON model file: {e}")))?;
        match header.format.as_deref() {
            Some(FORMAT) => {}
            Some(other) => {
                return Err(AssessError::ModelFile(format!(
                    "format is {other:?}, expected {FORMAT:?}"
                )));
            }
            None => {
                return Err(AssessError::ModelFile(format!(
                    "no \"format\" field (expected {FORMAT:?})"
                )));
            }
        }
        let version = match header.version {
            Some(v @ 1..=VERSION) => v,
            Some(other) => {
                return Err(AssessError::ModelFile(format!(
                    "version {other} is not supported (this build reads versions 1 to {VERSION})"
                )));
            }
            None => return Err(AssessError::ModelFile("no \"version\" field".into())),
        };
        let mut document: serde_json::Value = serde_json::from_str(text)
            .map_err(|e| AssessError::ModelFile(format!("not a JSON model file: {e}")))?;
        unsealed(&mut document, version >= 6)?;
        check_config(&document, version)?;
        if version < 4 {
            // a model of whole cycles fitted before the synchronous average
            // was fitted without it
            if let Some(config) = document.get_mut("config").and_then(|c| c.as_object_mut()) {
                if config.get("whole_cycles") == Some(&serde_json::Value::Bool(true)) {
                    config
                        .entry("synchronous")
                        .or_insert(serde_json::Value::Bool(false));
                }
            }
        }
        let file: Read = serde_path_to_error::deserialize(document).map_err(
            |e: serde_path_to_error::Error<_>| {
                AssessError::ModelFile(format!("`{}`: {}", e.path(), e.inner()))
            },
        )?;
        match (version, &file.health) {
            (1, Some(_)) => {
                return Err(AssessError::ModelFile(
                    "a version-1 file has no \"health\" field".into(),
                ));
            }
            (2, None) => {
                return Err(AssessError::ModelFile(
                    "no \"health\" field (version 2 needs one)".into(),
                ));
            }
            _ => {}
        }
        let newer = !file.channels.is_empty()
            || file.envelope.is_some()
            || file
                .health
                .as_ref()
                .is_some_and(|h| h.distance_limit.is_some() || h.severity_low_limit.is_some());
        if version < 3 && newer {
            return Err(AssessError::ModelFile(format!(
                "a version-{version} file has no channels, no envelope and no distance or lower \
                 severity limit"
            )));
        }
        if version < 4 && file.synchronous.is_some() {
            return Err(AssessError::ModelFile(format!(
                "a version-{version} file has no synchronous average"
            )));
        }
        if file.synchronous.is_some() && !file.config.synchronous {
            return Err(AssessError::ModelFile(
                "a synchronous average in a model fitted with `synchronous` false".into(),
            ));
        }
        if version >= 3
            && file
                .health
                .as_ref()
                .is_some_and(|h| h.distance_limit.is_none() || h.severity_low_limit.is_none())
        {
            return Err(AssessError::ModelFile(
                "health: versions 3 and later need \"distance_limit\" and \"severity_low_limit\""
                    .into(),
            ));
        }
        match (version, file.health.as_ref().map(|h| h.ar_feature)) {
            (5.., Some(ArFeature::Coefficients)) => {
                return Err(AssessError::ModelFile(format!(
                    "health: version {version} needs \"ar_feature\": \"fisher_z\""
                )));
            }
            (1..=4, Some(ArFeature::FisherZ)) => {
                return Err(AssessError::ModelFile(format!(
                    "health: a version-{version} file has no \"ar_feature\" (its health inputs \
                     are the AR coefficients)"
                )));
            }
            _ => {}
        }
        let model = Assessor {
            config: file.config,
            observer: file.observer,
            threshold: file.threshold,
            space: file.space,
            shape: file.shape,
            health: file.health,
            channels: file.channels,
            envelope: file.envelope,
            synchronous: file.synchronous,
        };
        model.validate().map_err(|e| match e {
            AssessError::ModelFile(_) => e,
            other => AssessError::ModelFile(other.to_string()),
        })?;
        Ok(model)
    }

    /// Reads a model file from disk.
    pub fn load(path: &Path) -> Result<Self> {
        let text = read_text(path)?;
        Self::from_json(&text).map_err(|e| in_file(path, e))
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

/// The checksum of a file's JSON `document` (without its `checksum`): the
/// CRC-32 of its compact text, keys in the file's order, each number as serde_json
/// writes it (the shortest text that reads back as the same double, so a
/// file's numbers give the same text again when read), as `crc32:` and 8
/// hex digits. It finds damage (a changed digit, a lost line), not intent:
/// anyone may compute it.
pub(crate) fn checksum(document: &serde_json::Value) -> String {
    let text = serde_json::to_string(document).unwrap_or_default();
    format!("crc32:{:08x}", crc32fast::hash(text.as_bytes()))
}

/// `document` (an object) written as the file's pretty JSON, with its
/// [`checksum`] last when `seal`.
pub(crate) fn sealed(mut document: serde_json::Value, seal: bool) -> Result<String> {
    if seal {
        let sum = checksum(&document);
        if let Some(object) = document.as_object_mut() {
            object.insert("checksum".into(), serde_json::Value::String(sum));
        }
    }
    serde_json::to_string_pretty(&document).map_err(|e| AssessError::ModelFile(e.to_string()))
}

/// Takes the `checksum` out of a file's `document` and checks it: a file
/// whose numbers or names changed since it was written is refused. Files
/// of versions before the checksum (`sealed_version` false) have none; a
/// later file without one was edited by hand on purpose and is read as it
/// is (its numbers are still validated).
pub(crate) fn unsealed(document: &mut serde_json::Value, sealed_version: bool) -> Result<()> {
    let Some(object) = document.as_object_mut() else {
        return Ok(()); // not an object: the reader says what is wrong
    };
    // shift_remove: the keys after it keep their order (the checksum is
    // last as written, but a file edited by hand may have moved it)
    let Some(given) = object.shift_remove("checksum") else {
        return Ok(());
    };
    if !sealed_version {
        return Err(AssessError::ModelFile(
            "a file of this version has no \"checksum\"".into(),
        ));
    }
    let expected = checksum(document);
    match given.as_str() {
        Some(sum) if sum == expected => Ok(()),
        _ => Err(AssessError::ModelFile(format!(
            "the checksum {given} is not the file's ({expected}): it was damaged since it was \
             written (if you edited it on purpose, delete its \"checksum\" line)"
        ))),
    }
}

/// Settings a version-1 file lacks (added with version 2; their defaults
/// do not change the paper's outputs).
const SINCE_VERSION_2: [&str; 5] = [
    "kernel_cache_mb",
    "settle_samples",
    "health_level",
    "false_alarm_rate",
    "alarm_confidence",
];

/// Settings a version-2 file lacks (added with version 3; their defaults
/// are a plain run's).
const SINCE_VERSION_3: [&str; 2] = ["whole_cycles", "channel_goal"];

/// Settings a version-3 file lacks (added with version 4; read as false in
/// a model of whole cycles: it was fitted without the synchronous average).
const SINCE_VERSION_4: [&str; 1] = ["synchronous"];

/// Every setting of the file's version present in `config`, and each one's
/// value valid for its type: an error names the setting.
fn check_config(document: &serde_json::Value, version: u32) -> Result<()> {
    let Some(config) = document.get("config").and_then(|c| c.as_object()) else {
        return Err(AssessError::ModelFile("no \"config\" object".into()));
    };
    let defaults = match serde_json::to_value(AssessorConfig::default()) {
        Ok(serde_json::Value::Object(map)) => map,
        _ => return Err(AssessError::ModelFile("settings cannot be listed".into())),
    };
    let optional = |k: &str| {
        (version == 1 && SINCE_VERSION_2.contains(&k))
            || (version <= 2 && SINCE_VERSION_3.contains(&k))
            || (version <= 3 && SINCE_VERSION_4.contains(&k))
    };
    if let Some(missing) = defaults
        .keys()
        .find(|k| !config.contains_key(*k) && !optional(k))
    {
        return Err(AssessError::ModelFile(format!(
            "config has no setting `{missing}`"
        )));
    }
    for (key, value) in config {
        let mut alone = defaults.clone();
        alone.insert(key.clone(), value.clone());
        if let Err(e) = serde_json::from_value::<AssessorConfig>(serde_json::Value::Object(alone)) {
            return Err(AssessError::ModelFile(format!("config `{key}`: {e}")));
        }
    }
    Ok(())
}

pub(crate) fn io_error(path: &Path, err: &std::io::Error) -> AssessError {
    AssessError::Io {
        path: path.display().to_string(),
        reason: err.to_string(),
    }
}

/// A model or diagnoser file's error, naming the file.
pub(crate) fn in_file(path: &Path, error: AssessError) -> AssessError {
    match error {
        AssessError::ModelFile(detail) => {
            AssessError::ModelFile(format!("{}: {detail}", path.display()))
        }
        AssessError::DiagnoserFile(detail) => {
            AssessError::DiagnoserFile(format!("{}: {detail}", path.display()))
        }
        other => other,
    }
}

/// The text of a model or diagnoser file; a binary file (a history, a
/// Parquet log given in its place) is an error saying so.
pub(crate) fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| {
        if e.kind() == std::io::ErrorKind::InvalidData {
            io_error(
                path,
                &std::io::Error::other(
                    "not a text file (not UTF-8): model and diagnoser files are JSON text",
                ),
            )
        } else {
            io_error(path, &e)
        }
    })
}

/// Writes `bytes` to `path` through a temporary file and a rename. A
/// symbolic link is followed (its target is written); a path that exists
/// but is not a regular file (a folder, a FIFO, a device) is an error.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut path = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&path) {
            Ok(meta) if meta.file_type().is_symlink() => {
                let target = std::fs::read_link(&path).map_err(|e| io_error(&path, &e))?;
                path = match path.parent() {
                    Some(parent) if target.is_relative() => parent.join(target),
                    _ => target,
                };
            }
            Ok(meta) if !meta.is_file() => {
                let what = if meta.is_dir() {
                    "it is a directory"
                } else {
                    "it exists and is not a regular file"
                };
                return Err(io_error(&path, &std::io::Error::other(what)));
            }
            _ => return write_through_rename(&path, bytes),
        }
    }
    Err(io_error(
        &path,
        &std::io::Error::other("too many levels of symbolic links"),
    ))
}

fn write_through_rename(path: &Path, bytes: &[u8]) -> Result<()> {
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

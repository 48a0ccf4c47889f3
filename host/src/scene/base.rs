//! `base = …`: a scene starting from a preset or another scene file, and the scene files
//! read from disk.

use super::{describe, syntax_error, SceneError, PRESETS};
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// Largest scene file read, bytes: a scene is a few kilobytes, and a file beyond this is
/// not one (reading it whole would only fill the memory).
pub(crate) const MAX_SCENE_BYTES: u64 = 4 << 20;

/// Why a scene file's text cannot be read (displayed without the file's name: the caller
/// puts it in front).
#[derive(Debug)]
pub(crate) enum UnreadableScene {
    /// The system's error.
    Io(std::io::Error),
    /// A device, FIFO or folder.
    NotAFile,
    /// Larger than [`MAX_SCENE_BYTES`].
    TooLarge {
        /// Its size, bytes.
        bytes: u64,
    },
}

impl std::fmt::Display for UnreadableScene {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            UnreadableScene::Io(e) => write!(f, "cannot read: {e}"),
            UnreadableScene::NotAFile => {
                f.write_str("not a regular file (a device, FIFO or folder): a scene is a TOML file")
            }
            UnreadableScene::TooLarge { bytes } => write!(
                f,
                "{bytes} bytes, more than a scene file holds (at most {MAX_SCENE_BYTES}): is \
                 this a scene?"
            ),
        }
    }
}

/// The text of a scene file: a regular file (a symlink to one is fine) of at most
/// [`MAX_SCENE_BYTES`]; a device (`/dev/zero`), FIFO or folder is refused without reading,
/// so that it can neither fill the memory nor block.
pub(crate) fn read_scene_text(path: &Path) -> Result<String, UnreadableScene> {
    let meta = std::fs::metadata(path).map_err(UnreadableScene::Io)?;
    if !meta.is_file() {
        return Err(UnreadableScene::NotAFile);
    }
    if meta.len() > MAX_SCENE_BYTES {
        return Err(UnreadableScene::TooLarge { bytes: meta.len() });
    }
    std::fs::read_to_string(path).map_err(UnreadableScene::Io)
}

/// How deep `base` may chain (a file whose base is a file …), to catch cycles.
const MAX_BASE_DEPTH: usize = 8;

/// The keys whose values are paths relative to the file that gives them.
const PATH_KEYS: &[(&str, &str)] = &[("particles", "packing"), ("particles", "cache")];

/// The root table that `base = value` (in the file `origin`, whose folder is `dir`)
/// starts from: a preset, or a scene file (a value ending in `.toml` or containing a `/`;
/// relative to `dir`; its own `base` resolved in turn, its relative paths made absolute
/// so that they keep pointing where that file meant).
pub(crate) fn base_table(
    value: &Value,
    origin: &str,
    dir: &Path,
    depth: usize,
) -> Result<Table, SceneError> {
    let Value::String(name) = value else {
        return Err(SceneError(format!(
            "{origin}: base: expected the name of a preset or a scene file, found {}",
            describe(value)
        )));
    };
    let is_file = Path::new(name)
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"))
        || name.contains('/')
        || name.contains('\\');
    if !is_file {
        let Some((_, _, preset)) = PRESETS.iter().find(|p| p.0 == name) else {
            return Err(SceneError(format!(
                "{origin}: base: unknown preset '{name}' (sionne scenes lists them; a scene \
                 file ends in .toml)"
            )));
        };
        return preset
            .parse()
            .map_err(|e: toml::de::Error| syntax_error(&format!("preset:{name}"), preset, &e));
    }
    if depth >= MAX_BASE_DEPTH {
        return Err(SceneError(format!(
            "{origin}: base: more than {MAX_BASE_DEPTH} files deep (a cycle?) at '{name}'"
        )));
    }
    let path = normalize(
        &std::path::absolute(dir.join(name))
            .map_err(|e| SceneError(format!("{origin}: base: cannot resolve '{name}': {e}")))?,
    );
    let text =
        read_scene_text(&path).map_err(|e| SceneError(format!("{origin}: base '{name}': {e}")))?;
    let file_origin = format!("{origin}: base '{name}'");
    let mut table: Table = text
        .parse()
        .map_err(|e: toml::de::Error| syntax_error(&file_origin, &text, &e))?;
    let folder = path.parent().unwrap_or(Path::new("/"));
    for (section, key) in PATH_KEYS {
        if let Some(Value::Table(t)) = table.get_mut(*section) {
            if let Some(Value::String(p)) = t.get_mut(*key) {
                if !p.trim().is_empty() {
                    *p = folder.join(&*p).display().to_string();
                }
            }
        }
    }
    if let Some(inner) = table.remove("base") {
        let mut merged = base_table(&inner, &file_origin, folder, depth + 1)?;
        merge(&mut merged, table);
        table = merged;
    }
    Ok(table)
}

/// `path` with `.` and `..` components resolved lexically (without asking the file
/// system, so the folders need not exist yet; a `..` above the root stays at the root).
#[must_use]
pub fn normalize(path: &Path) -> PathBuf {
    use std::path::Component;
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => match out.components().next_back() {
                Some(Component::Normal(_)) => {
                    out.pop();
                }
                Some(Component::RootDir | Component::Prefix(_)) => {}
                _ => out.push(c),
            },
            other => out.push(other),
        }
    }
    out
}

/// Overlay `over` on `base`: tables merge key by key, any other value replaces.
pub(crate) fn merge(base: &mut Table, over: Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(Value::Table(b)), Value::Table(o)) => merge(b, o),
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

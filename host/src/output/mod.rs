//! The run's output files, checked before the first step and written so that nothing a
//! user has is lost.
//!
//! - [`check`]: every output path is looked at before anything runs: it must not be a
//!   folder, a socket, a block device or a FIFO nobody reads; its folder must exist and be
//!   writable; it must not be the same file (device and inode, or the same canonical path)
//!   as another output or as one of the run's inputs. A refusal is one line naming the
//!   option.
//! - [`OutputPath::write_whole`]: a file written at the end of the run (the summary, the
//!   force-chain section) goes to a temporary name beside its target and is renamed into
//!   place, so a failed write leaves the old file as it was. A symbolic link is followed
//!   (the link stays, its target is replaced). A character device (`/dev/null`,
//!   `/dev/stdout`) or a FIFO is written to directly, never replaced.
//! - [`OutputPath::stream`]: a file written as the run goes (the trace) is written in place,
//!   so that a killed run leaves every row it wrote.
//! - [`stdout`]: printing that ends quietly when the reader of a pipe went away and says
//!   so when stdout is full, instead of panicking.

pub mod set;
pub mod stdout;
pub mod summary;

use crate::error::{Error, Refusal};
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::os::unix::fs::{FileTypeExt, MetadataExt, OpenOptionsExt};
use std::path::{Path, PathBuf};

/// A checked output path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OutputPath {
    /// The command-line option that named it (`--trace`, …).
    pub option: &'static str,
    /// The path as given.
    pub path: PathBuf,
    /// Where the bytes go: the path with symbolic links resolved.
    target: PathBuf,
    /// A character device or FIFO: written directly.
    special: bool,
}

/// Identity of a file: device and inode when it exists, else its canonical path.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Identity {
    Inode(u64, u64),
    Path(PathBuf),
}

fn identity(path: &Path) -> Option<Identity> {
    if let Ok(m) = std::fs::metadata(path) {
        return Some(Identity::Inode(m.dev(), m.ino()));
    }
    let parent = parent_of(path);
    let name = path.file_name()?;
    Some(Identity::Path(
        std::fs::canonicalize(parent).ok()?.join(name),
    ))
}

fn parent_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Check one output path (see the module doc). Character devices and FIFOs with a reader
/// are accepted and written directly.
///
/// # Errors
///
/// [`Error::Refused`] naming `option`.
pub fn check_one(option: &'static str, path: &Path) -> Result<OutputPath, Error> {
    let refuse = |why| Error::Refused {
        option,
        path: path.to_path_buf(),
        why,
    };
    let target = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
    match std::fs::metadata(path) {
        Ok(m) => {
            let t = m.file_type();
            if t.is_dir() {
                return Err(refuse(Refusal::Folder));
            }
            if t.is_socket() {
                return Err(refuse(Refusal::Special("socket")));
            }
            if t.is_block_device() {
                return Err(refuse(Refusal::Special("block device")));
            }
            if t.is_fifo() {
                // Opening a FIFO for writing blocks until it has a reader; without one,
                // a non-blocking open fails at once (ENXIO).
                return match OpenOptions::new()
                    .write(true)
                    .custom_flags(nix::fcntl::OFlag::O_NONBLOCK.bits())
                    .open(path)
                {
                    Ok(_) => Ok(OutputPath {
                        option,
                        path: path.to_path_buf(),
                        target,
                        special: true,
                    }),
                    Err(_) => Err(refuse(Refusal::FifoWithoutReader)),
                };
            }
            if t.is_char_device() {
                OpenOptions::new()
                    .write(true)
                    .open(path)
                    .map_err(|e| refuse(Refusal::NotWritable(crate::error::io_message(&e))))?;
                return Ok(OutputPath {
                    option,
                    path: path.to_path_buf(),
                    target,
                    special: true,
                });
            }
            if m.permissions().readonly() {
                // Root may write it anyway; try.
                OpenOptions::new()
                    .append(true)
                    .open(path)
                    .map_err(|e| refuse(Refusal::NotWritable(crate::error::io_message(&e))))?;
            }
        }
        Err(_) if path.symlink_metadata().is_ok() => {
            // A dangling symbolic link: its target would be created.
        }
        Err(_) => {}
    }
    let folder = parent_of(&target);
    if !folder.is_dir() {
        return Err(refuse(Refusal::NoFolder(parent_of(path).to_path_buf())));
    }
    // The folder must take a new file (the temporary name of an atomic write).
    let probe = temporary(&target, "check");
    match OpenOptions::new().write(true).create_new(true).open(&probe) {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
        }
        Err(e) => {
            return Err(refuse(Refusal::NotWritable(crate::error::io_message(&e))));
        }
    }
    Ok(OutputPath {
        option,
        path: path.to_path_buf(),
        target,
        special: false,
    })
}

/// Check every output (option, path) against each other and against the run's inputs
/// (what, path), before the first step.
///
/// # Errors
///
/// The first refusal, naming the option.
pub fn check(
    outputs: &[(&'static str, &Path)],
    inputs: &[(String, PathBuf)],
) -> Result<Vec<OutputPath>, Error> {
    let mut checked: Vec<(OutputPath, Option<Identity>)> = Vec::new();
    let inputs: Vec<(&str, Identity)> = inputs
        .iter()
        .filter_map(|(what, p)| identity(p).map(|id| (what.as_str(), id)))
        .collect();
    for &(option, path) in outputs {
        let out = check_one(option, path)?;
        let id = identity(path);
        let refuse = |why| Error::Refused {
            option,
            path: path.to_path_buf(),
            why,
        };
        if let Some(id) = &id {
            if let Some((what, _)) = inputs.iter().find(|(_, i)| i == id) {
                return Err(refuse(Refusal::SameAsInput((*what).to_owned())));
            }
            // Two outputs on /dev/null are harmless; on one regular file they clobber.
            if !out.special {
                if let Some((other, _)) = checked.iter().find(|(_, i)| i.as_ref() == Some(id)) {
                    return Err(refuse(Refusal::SameAsOutput(other.option)));
                }
            }
        }
        checked.push((out, id));
    }
    Ok(checked.into_iter().map(|(o, _)| o).collect())
}

/// A temporary name beside `target`: `.NAME.sionne-PID-TAG`.
fn temporary(target: &Path, tag: &str) -> PathBuf {
    let name = target
        .file_name()
        .map_or_else(|| "output".into(), |n| n.to_string_lossy().into_owned());
    parent_of(target).join(format!(".{name}.sionne-{}-{tag}", std::process::id()))
}

impl OutputPath {
    /// Write `bytes` as the whole file: to a temporary name beside the target, then
    /// renamed into place (a device or FIFO: directly).
    ///
    /// # Errors
    ///
    /// [`Error::Write`] naming the option; the target is untouched then.
    pub fn write_whole(&self, bytes: &[u8]) -> Result<(), Error> {
        let err = |e| Error::write(self.option, &self.path, e);
        if self.special {
            let mut f = OpenOptions::new()
                .write(true)
                .open(&self.target)
                .map_err(err)?;
            return f.write_all(bytes).and_then(|()| f.flush()).map_err(err);
        }
        let tmp = temporary(&self.target, "part");
        let written = File::create(&tmp)
            .and_then(|mut f| f.write_all(bytes).and_then(|()| f.sync_data()))
            .and_then(|()| std::fs::rename(&tmp, &self.target));
        if let Err(e) = written {
            let _ = std::fs::remove_file(&tmp);
            return Err(err(e));
        }
        Ok(())
    }

    /// Open the file to be written as the run goes (in place, truncated; a device or FIFO
    /// as it is).
    ///
    /// # Errors
    ///
    /// [`Error::Write`] naming the option.
    pub fn stream(&self) -> Result<File, Error> {
        let mut o = OpenOptions::new();
        o.write(true);
        if !self.special {
            o.create(true).truncate(true);
        }
        o.open(&self.target)
            .map_err(|e| Error::write(self.option, &self.path, e))
    }

    /// Whether it is a device or FIFO (written directly).
    #[must_use]
    pub fn is_special(&self) -> bool {
        self.special
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("sionne-output-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn refuses_folders_missing_folders_and_the_same_file_twice() {
        let d = scratch("refuse");
        let e = check_one("--trace", &d).unwrap_err().to_string();
        assert!(
            e.starts_with("--trace ") && e.contains("is a folder"),
            "{e}"
        );
        let e = check_one("--summary", &d.join("no/s.json"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("does not exist"), "{e}");
        let a = d.join("a.csv");
        let e = check(&[("--trace", &a), ("--summary", &a)], &[])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("--summary") && e.contains("same file as --trace"),
            "{e}"
        );
        std::fs::write(d.join("scene.toml"), "x").unwrap();
        let e = check(
            &[("--trace", &d.join("./scene.toml"))],
            &[("scene file".into(), d.join("scene.toml"))],
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("scene file"), "{e}");
        assert_eq!(std::fs::read_to_string(d.join("scene.toml")).unwrap(), "x");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn a_whole_write_replaces_a_file_but_not_a_device_or_a_link() {
        let d = scratch("whole");
        let f = d.join("s.json");
        std::fs::write(&f, "old").unwrap();
        check_one("--summary", &f)
            .unwrap()
            .write_whole(b"new")
            .unwrap();
        assert_eq!(std::fs::read_to_string(&f).unwrap(), "new");
        let link = d.join("link.json");
        std::os::unix::fs::symlink(&f, &link).unwrap();
        check_one("--summary", &link)
            .unwrap()
            .write_whole(b"via")
            .unwrap();
        assert!(link.symlink_metadata().unwrap().file_type().is_symlink());
        assert_eq!(std::fs::read_to_string(&f).unwrap(), "via");
        let null = check_one("--summary", Path::new("/dev/null")).unwrap();
        assert!(null.is_special());
        null.write_whole(b"gone").unwrap();
        assert!(std::fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device());
        let full = check_one("--summary", Path::new("/dev/full")).unwrap();
        let e = full.write_whole(b"x").unwrap_err().to_string();
        assert!(
            e.contains("--summary /dev/full: no space left on device"),
            "{e}"
        );
        let leftovers = std::fs::read_dir(&d).unwrap().count();
        assert_eq!(leftovers, 2, "no temporary file is left");
        let _ = std::fs::remove_dir_all(&d);
    }
}

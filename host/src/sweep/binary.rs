//! Which executable runs a case: the build named by the case's `build` key.
//!
//! The current executable is the build named by its own precision (`"f32"` for the
//! default build, `"f64"` with the `f64` feature). Another build `NAME` is the executable
//! in the environment variable `SIONNE_BUILD_<NAME>` (uppercased, `-` → `_`), else
//! `sionne-NAME` beside the current executable. The variable wins over both.

use std::path::{Path, PathBuf};

/// A resolved build: its name and its executable.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Binary {
    /// The build's name (`f32`, `f64`, `f32-approx`, …).
    pub name: String,
    /// Its executable.
    pub path: PathBuf,
}

/// The name of the build this executable is.
#[must_use]
pub fn current_name() -> &'static str {
    sionne_kernel::math::PRECISION
}

/// The environment variable that points at build `name`'s executable.
#[must_use]
pub fn env_var(name: &str) -> String {
    format!(
        "SIONNE_BUILD_{}",
        name.to_ascii_uppercase().replace('-', "_")
    )
}

/// The cargo features of `sionne-host` that make build `name` (None: not a known name).
#[must_use]
pub fn features(name: &str) -> Option<&'static str> {
    match name {
        "f32" => Some(""),
        "f64" => Some("f64"),
        "f32-approx" => Some("approx-math"),
        _ => None,
    }
}

/// The commands that make build `name` as `sionne-NAME` beside the default executable.
#[must_use]
pub fn cargo_command(name: &str) -> String {
    let exe = format!("target/release/sionne-{name}");
    match features(name) {
        Some("") => {
            format!("cargo build --release -p sionne-host && cp target/release/sionne {exe}")
        }
        Some(f) => format!(
            "cargo build --release -p sionne-host --features {f} --target-dir target/{name} && \
             cp target/{name}/release/sionne {exe}"
        ),
        None => format!(
            "cargo build --release -p sionne-host --features <the features of {name}> \
             --target-dir target/{name} && cp target/{name}/release/sionne {exe}"
        ),
    }
}

/// Why a build's executable is not there; the message names where it was looked for and
/// the command that makes it.
#[derive(Debug)]
pub enum BinaryError {
    /// `SIONNE_BIN_<NAME>` names something that is not a file.
    NotAFile {
        /// The build.
        name: String,
        /// The environment variable.
        var: String,
        /// Its value.
        value: String,
    },
    /// Neither the variable nor `sionne-NAME` beside this executable.
    NotFound {
        /// The build.
        name: String,
        /// The environment variable.
        var: String,
        /// The file name looked for beside this executable.
        sibling: String,
    },
    /// This executable cannot be found.
    CurrentExe(std::io::Error),
}

impl std::fmt::Display for BinaryError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BinaryError::NotAFile { name, var, value } => {
                write!(f, "build '{name}': {var} = {value} is not a file")
            }
            BinaryError::NotFound { name, var, sibling } => write!(
                f,
                "build '{name}' not found: no {var} and no {sibling} beside this executable \
                 ({} build); make it with: {}",
                current_name(),
                cargo_command(name)
            ),
            BinaryError::CurrentExe(e) => write!(f, "cannot find this executable: {e}"),
        }
    }
}

impl std::error::Error for BinaryError {}

/// The executable of build `name` (None: the current build), given the current
/// executable `current` and the environment lookup `env`.
///
/// # Errors
///
/// One line naming the build, where it was looked for and the cargo command that makes it.
pub fn resolve_with(
    name: Option<&str>,
    current: &Path,
    env: impl Fn(&str) -> Option<String>,
) -> Result<Binary, BinaryError> {
    let name = name.unwrap_or(current_name());
    let var = env_var(name);
    if let Some(p) = env(&var).filter(|p| !p.is_empty()) {
        let path = PathBuf::from(&p);
        if path.is_file() {
            return Ok(Binary {
                name: name.to_owned(),
                path,
            });
        }
        return Err(BinaryError::NotAFile {
            name: name.to_owned(),
            var,
            value: p,
        });
    }
    if name == current_name() {
        return Ok(Binary {
            name: name.to_owned(),
            path: current.to_owned(),
        });
    }
    let sibling = current.with_file_name(format!("sionne-{name}"));
    if sibling.is_file() {
        return Ok(Binary {
            name: name.to_owned(),
            path: sibling,
        });
    }
    Err(BinaryError::NotFound {
        name: name.to_owned(),
        var,
        sibling: sibling
            .file_name()
            .map_or_else(String::new, |f| f.to_string_lossy().into_owned()),
    })
}

/// [`resolve_with`] for this process: `std::env::current_exe()` and the environment.
///
/// # Errors
///
/// As [`resolve_with`], or when the current executable cannot be found.
pub fn resolve(name: Option<&str>) -> Result<Binary, BinaryError> {
    let current = std::env::current_exe().map_err(BinaryError::CurrentExe)?;
    resolve_with(name, &current, |v| std::env::var(v).ok())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn current_sibling_variable_and_missing() {
        let dir = std::env::temp_dir().join(format!("sionne-binary-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("mkdir");
        let exe = dir.join("sionne");
        let none = |_: &str| None;
        let me = resolve_with(None, &exe, none).expect("current");
        assert_eq!(
            (me.name.as_str(), me.path.as_path()),
            (current_name(), exe.as_path())
        );
        assert_eq!(env_var("f32-approx"), "SIONNE_BUILD_F32_APPROX");
        let e = resolve_with(Some("f32-approx"), &exe, none)
            .expect_err("missing")
            .to_string();
        assert!(!e.contains('\n'));
        assert!(
            e.starts_with("build 'f32-approx' not found: no SIONNE_BUILD_F32_APPROX"),
            "{e}"
        );
        assert!(e.contains("--features approx-math"), "{e}");
        std::fs::write(dir.join("sionne-f32-approx"), "").expect("write");
        let b = resolve_with(Some("f32-approx"), &exe, none).expect("sibling");
        assert_eq!(b.path, dir.join("sionne-f32-approx"));
        let other = dir.join("elsewhere");
        std::fs::write(&other, "").expect("write");
        let o = other.display().to_string();
        let b = resolve_with(Some("f32-approx"), &exe, |_| Some(o.clone())).expect("var");
        assert_eq!(b.path, other);
        let e = resolve_with(Some("x"), &exe, |_| Some("/no/such/file".into()))
            .expect_err("bad")
            .to_string();
        assert!(
            e.contains("SIONNE_BUILD_X = /no/such/file is not a file"),
            "{e}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}

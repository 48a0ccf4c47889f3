//! The strict TOML reader: a table with its label for messages, typed getters that refuse
//! unknown keys, wrong types and values out of range in one line.

use super::SceneError;
use std::fmt::Display;
use toml::{Table, Value};

/// One-line message for a TOML syntax error, with line and column.
pub(crate) fn syntax_error(origin: &str, text: &str, e: &toml::de::Error) -> SceneError {
    let message = e.message().lines().collect::<Vec<_>>().join("; ");
    match e.span() {
        Some(span) => {
            let start = span.start.min(text.len());
            let before = text.get(..start).unwrap_or(text);
            let line = before.matches('\n').count() + 1;
            let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
            SceneError(format!(
                "{origin}:{line}:{column}: TOML syntax error: {message}"
            ))
        }
        None => SceneError(format!("{origin}: TOML error: {message}")),
    }
}

/// A table being read, with its label for messages (`[contact]`, `[[wall]] #2`).
pub(crate) struct Section<'a> {
    pub(crate) origin: &'a str,
    pub(crate) label: String,
    pub(crate) table: &'a Table,
}

impl<'a> Section<'a> {
    /// Wrap a table, rejecting any key not in `known`.
    pub(crate) fn new(
        origin: &'a str,
        label: String,
        table: &'a Table,
        known: &[&str],
    ) -> Result<Self, SceneError> {
        if let Some(key) = table.keys().find(|k| !known.contains(&k.as_str())) {
            let place = if label.is_empty() {
                "at the top level".to_owned()
            } else {
                format!("in {label}")
            };
            return Err(SceneError(format!(
                "{origin}: unknown key '{key}' {place} (known: {})",
                known.join(", ")
            )));
        }
        Ok(Self {
            origin,
            label,
            table,
        })
    }

    pub(crate) fn err(&self, key: &str, msg: impl Display) -> SceneError {
        if self.label.is_empty() {
            SceneError(format!("{}: {key}: {msg}", self.origin))
        } else {
            SceneError(format!("{}: {} {key}: {msg}", self.origin, self.label))
        }
    }

    pub(crate) fn missing(&self, key: &str) -> SceneError {
        self.err(key, "missing (required)")
    }

    pub(crate) fn wrong_type(&self, key: &str, expected: &str, found: &Value) -> SceneError {
        self.err(
            key,
            format!("expected {expected}, found {}", describe(found)),
        )
    }

    pub(crate) fn has(&self, key: &str) -> bool {
        self.table.contains_key(key)
    }

    pub(crate) fn table_opt(&self, key: &str) -> Result<Option<&'a Table>, SceneError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(Value::Table(t)) => Ok(Some(t)),
            Some(v) => Err(self.wrong_type(key, "a table", v)),
        }
    }

    pub(crate) fn table_req(&self, key: &str) -> Result<&'a Table, SceneError> {
        self.table_opt(key)?
            .ok_or_else(|| SceneError(format!("{}: missing table [{key}] (required)", self.origin)))
    }

    pub(crate) fn f64_opt(&self, key: &str) -> Result<Option<f64>, SceneError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(v) => {
                let x = number(v).ok_or_else(|| self.wrong_type(key, "a number", v))?;
                if !x.is_finite() {
                    Err(self.err(key, format!("must be finite, found {x}")))
                } else if !within_magnitude(x) {
                    Err(self.err(key, beyond_magnitude(x)))
                } else {
                    Ok(Some(x))
                }
            }
        }
    }

    pub(crate) fn f64_req(&self, key: &str) -> Result<f64, SceneError> {
        self.f64_opt(key)?.ok_or_else(|| self.missing(key))
    }

    pub(crate) fn vec3_opt(&self, key: &str) -> Result<Option<[f64; 3]>, SceneError> {
        self.array3_opt(key, "an array of 3 numbers", |k, e| {
            let x = number(e)?;
            Some(if !x.is_finite() {
                Err(self.err(key, format!("must be finite, element {k} is {x}")))
            } else if !within_magnitude(x) {
                Err(self.err(key, format!("element {k}: {}", beyond_magnitude(x))))
            } else {
                Ok(x)
            })
        })
    }

    /// An array of exactly three elements, each read by `element` (element number from 1;
    /// `None`: not of the expected kind, `Some(Err)`: of the kind but refused).
    fn array3_opt<T: Copy + Default>(
        &self,
        key: &str,
        expected: &str,
        element: impl Fn(usize, &Value) -> Option<Result<T, SceneError>>,
    ) -> Result<Option<[T; 3]>, SceneError> {
        let Some(v) = self.table.get(key) else {
            return Ok(None);
        };
        let Value::Array(a) = v else {
            return Err(self.wrong_type(key, expected, v));
        };
        if a.len() != 3 {
            return Err(self.err(
                key,
                format!("expected {expected}, found {} elements", a.len()),
            ));
        }
        let mut out = [T::default(); 3];
        for (k, (o, e)) in out.iter_mut().zip(a).enumerate() {
            *o = element(k + 1, e).unwrap_or_else(|| {
                Err(self.err(
                    key,
                    format!("expected {expected}, element {} is {}", k + 1, describe(e)),
                ))
            })?;
        }
        Ok(Some(out))
    }

    pub(crate) fn vec3_req(&self, key: &str) -> Result<[f64; 3], SceneError> {
        self.vec3_opt(key)?.ok_or_else(|| self.missing(key))
    }

    pub(crate) fn bool_opt(&self, key: &str) -> Result<Option<bool>, SceneError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(Value::Boolean(b)) => Ok(Some(*b)),
            Some(v) => Err(self.wrong_type(key, "true or false", v)),
        }
    }

    pub(crate) fn bool3_opt(&self, key: &str) -> Result<Option<[bool; 3]>, SceneError> {
        self.array3_opt(key, "an array of 3 booleans", |_, e| match e {
            Value::Boolean(b) => Some(Ok(*b)),
            _ => None,
        })
    }

    pub(crate) fn str_opt(&self, key: &str) -> Result<Option<&'a str>, SceneError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s.as_str())),
            Some(v) => Err(self.wrong_type(key, "a string", v)),
        }
    }

    /// An integer in `min..=max`.
    pub(crate) fn int_opt(&self, key: &str, min: i64, max: u64) -> Result<Option<u64>, SceneError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(Value::Integer(i)) => match u64::try_from(*i) {
                Ok(u) if *i >= min && u <= max => Ok(Some(u)),
                _ if max == u64::MAX => {
                    Err(self.err(key, format!("must be an integer >= {min}, found {i}")))
                }
                _ => Err(self.err(key, format!("must be in {min}..={max}, found {i}"))),
            },
            Some(v) => Err(self.wrong_type(key, "an integer", v)),
        }
    }

    // ---- value constraints -------------------------------------------------------

    pub(crate) fn positive(&self, key: &str, x: f64) -> Result<f64, SceneError> {
        if x > 0.0 {
            Ok(x)
        } else {
            Err(self.err(key, format!("must be > 0, found {x}")))
        }
    }

    pub(crate) fn non_negative(&self, key: &str, x: f64) -> Result<f64, SceneError> {
        if x >= 0.0 {
            Ok(x)
        } else {
            Err(self.err(key, format!("must be >= 0, found {x}")))
        }
    }
}

/// Largest magnitude of a scene number. The kernel computes in `f32` (at most 3.4e38,
/// smallest normal 1.2e-38), and a step multiplies two scene quantities together (a
/// stiffness and an overlap, a density and a radius cubed): a number beyond 1e30 or a
/// non-zero one below 1e-30 overflows or vanishes there, and the kernel then names
/// whatever derived parameter broke (`run.dt`, a wall's corners) instead of the key. No
/// quantity of an avalanche in SI units comes near either bound.
pub const MAX_MAGNITUDE: f64 = 1e30;

/// Whether `x` is 0 or within [1/[`MAX_MAGNITUDE`], [`MAX_MAGNITUDE`]] in size.
fn within_magnitude(x: f64) -> bool {
    x == 0.0 || (1.0 / MAX_MAGNITUDE..=MAX_MAGNITUDE).contains(&x.abs())
}

fn beyond_magnitude(x: f64) -> String {
    format!(
        "{x:?} is beyond the range the simulation computes in (0, or 1e-30 to 1e30 in size, \
         the kernel's f32 arithmetic): give it in SI units"
    )
}

/// A TOML number (integer or float) as f64 (integers beyond 2^53 round).
#[allow(clippy::cast_precision_loss)]
pub(crate) fn number(v: &Value) -> Option<f64> {
    match v {
        Value::Integer(i) => Some(*i as f64),
        Value::Float(f) => Some(*f),
        _ => None,
    }
}

/// "a string ("abc")" etc., for wrong-type messages.
pub(crate) fn describe(v: &Value) -> String {
    match v {
        Value::String(s) => format!("a string (\"{s}\")"),
        Value::Integer(i) => format!("an integer ({i})"),
        Value::Float(f) => format!("a float ({f})"),
        Value::Boolean(b) => format!("a boolean ({b})"),
        Value::Datetime(d) => format!("a datetime ({d})"),
        Value::Array(a) => format!("an array of {} elements", a.len()),
        Value::Table(_) => "a table".to_owned(),
    }
}

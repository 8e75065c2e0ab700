//! Keyword options: the names a function accepts (anything else is a `TypeError` naming it and
//! listing the names), and each value converted with an error naming its option.

use crate::errors::Failure;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The keyword options given to a function, checked against the names it accepts.
pub struct Options<'py> {
    given: Vec<(String, Bound<'py, PyAny>)>,
}

impl<'py> Options<'py> {
    /// `opts` (the call's `**opts`), refusing a name not in `known`.
    pub fn new(
        function: &str,
        opts: Option<&Bound<'py, PyDict>>,
        known: &[&str],
    ) -> PyResult<Self> {
        let mut given = Vec::new();
        for (key, value) in opts.into_iter().flat_map(|d| d.iter()) {
            let name: String = key.extract()?;
            if !known.contains(&name.as_str()) {
                return Err(PyTypeError::new_err(format!(
                    "{function}() got an unexpected keyword argument {name:?} (its options are {})",
                    known.join(", ")
                )));
            }
            given.push((name, value));
        }
        Ok(Options { given })
    }

    /// These options and `name` set to `value` (a parameter of the function's own).
    pub fn with(mut self, name: &str, value: Option<&Bound<'py, PyAny>>) -> Self {
        if let Some(v) = value {
            self.given.push((name.to_string(), v.clone()));
        }
        self
    }

    /// Each option given a value other than `None`.
    pub fn given(&self) -> impl Iterator<Item = (&str, &Bound<'py, PyAny>)> {
        self.given
            .iter()
            .filter(|(_, v)| !v.is_none())
            .map(|(n, v)| (n.as_str(), v))
    }

    /// The value given for `name`, if any (`None` counts as not given).
    pub fn get(&self, name: &str) -> Option<&Bound<'py, PyAny>> {
        self.given().find(|(n, _)| *n == name).map(|(_, v)| v)
    }
}

/// An integer >= 0: a negative one is an invalid value, anything else not an integer a `TypeError`.
pub fn unsigned(name: &str, value: &Bound<'_, PyAny>) -> PyResult<u64> {
    if let Ok(v) = value.extract::<u64>() {
        return Ok(v);
    }
    match value.extract::<i64>() {
        Ok(v) => Err(Failure::invalid(format!(
            "{name}: {v} is negative, expected an integer >= 0"
        ))
        .into_py(value.py())),
        Err(e) => Err(PyTypeError::new_err(format!(
            "{name}: expected an integer >= 0 ({e})"
        ))),
    }
}

/// A count (an integer >= 0 that fits in memory).
pub fn count(name: &str, value: &Bound<'_, PyAny>) -> PyResult<usize> {
    let v = unsigned(name, value)?;
    usize::try_from(v)
        .map_err(|_| Failure::invalid(format!("{name}: {v} is too large")).into_py(value.py()))
}

/// A real number.
pub fn real(name: &str, value: &Bound<'_, PyAny>) -> PyResult<f64> {
    value
        .extract::<f64>()
        .map_err(|e| PyTypeError::new_err(format!("{name}: expected a number ({e})")))
}

/// One of `choices`' names (`name` gives each value's).
pub fn choice<T: Copy>(
    option: &str,
    value: &Bound<'_, PyAny>,
    choices: &[T],
    name: impl Fn(T) -> &'static str,
) -> PyResult<T> {
    let given: String = value
        .extract()
        .map_err(|e| PyTypeError::new_err(format!("{option}: expected a name ({e})")))?;
    pick(option, &given, choices, name).map_err(|f| f.into_py(value.py()))
}

/// The value of `choices` named `given`.
pub fn pick<T: Copy>(
    option: &str,
    given: &str,
    choices: &[T],
    name: impl Fn(T) -> &'static str,
) -> Result<T, Failure> {
    choices
        .iter()
        .copied()
        .find(|&c| name(c) == given)
        .ok_or_else(|| {
            let names: Vec<&str> = choices.iter().map(|&c| name(c)).collect();
            Failure::invalid(format!(
                "{option}: {given:?} is not one of {}",
                names.join(", ")
            ))
        })
}

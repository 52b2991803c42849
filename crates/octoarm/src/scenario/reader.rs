//! A small reader over a parsed TOML table that checks every key it is asked for,
//! collects every problem (field path, value, what is allowed) and reports the keys
//! nobody asked for as unknown.

use std::collections::BTreeSet;
use toml::{Table, Value};

/// One problem with one field of a scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldError {
    /// TOML path of the field, e.g. `arm.length` or `activations.tm[3]`.
    pub field: String,
    /// The value found, as written in TOML (or `(missing)`).
    pub value: String,
    /// What is allowed there.
    pub allowed: String,
}

impl std::fmt::Display for FieldError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "field `{}` = {}: allowed {}", self.field, self.value, self.allowed)
    }
}

/// Collected problems.
#[derive(Default, Debug)]
pub struct Problems(pub Vec<FieldError>);

impl Problems {
    /// Records a problem.
    pub fn push(
        &mut self,
        field: impl Into<String>,
        value: impl Into<String>,
        allowed: impl Into<String>,
    ) {
        self.0.push(FieldError {
            field: field.into(),
            value: value.into(),
            allowed: allowed.into(),
        });
    }
}

/// Shows a TOML value compactly (arrays longer than 8 are elided).
pub fn show(v: &Value) -> String {
    match v {
        Value::String(s) => format!("{s:?}"),
        Value::Array(a) if a.len() > 8 => format!("[an array of {} values]", a.len()),
        other => other.to_string(),
    }
}

/// Reads the keys of one table (a section of the scenario, or the root).
pub struct Section<'a> {
    path: String,
    table: Option<&'a Table>,
    used: BTreeSet<String>,
}

impl<'a> Section<'a> {
    /// The root table.
    pub fn root(table: &'a Table) -> Self {
        Self { path: String::new(), table: Some(table), used: BTreeSet::new() }
    }

    /// Sub-table `name` (absent is allowed: every key then takes its default).
    pub fn section(&mut self, name: &str, problems: &mut Problems) -> Section<'a> {
        self.used.insert(name.to_string());
        let path = self.child(name);
        let table = match self.table.and_then(|t| t.get(name)) {
            None => None,
            Some(Value::Table(t)) => Some(t),
            Some(v) => {
                problems.push(&path, show(v), "a table ([section])");
                None
            }
        };
        Section { path, table, used: BTreeSet::new() }
    }

    /// Whether the section exists in the file.
    pub fn present(&self) -> bool {
        self.table.is_some()
    }

    /// Whether key `name` is present in the file.
    pub fn raw_present(&self, name: &str) -> bool {
        self.table.is_some_and(|t| t.contains_key(name))
    }

    fn child(&self, name: &str) -> String {
        if self.path.is_empty() { name.to_string() } else { format!("{}.{}", self.path, name) }
    }

    /// The TOML path of key `name` in this section.
    pub fn field(&self, name: &str) -> String {
        self.child(name)
    }

    /// The raw value of `name`, marking it used.
    pub fn raw(&mut self, name: &str) -> Option<&'a Value> {
        self.used.insert(name.to_string());
        self.table.and_then(|t| t.get(name))
    }

    /// A finite number (integers accepted) satisfying `check`, described by `allowed`;
    /// `default` when absent.
    pub fn number(
        &mut self,
        name: &str,
        default: f64,
        allowed: &str,
        check: impl Fn(f64) -> bool,
        problems: &mut Problems,
    ) -> f64 {
        match self.raw(name) {
            None => default,
            Some(v) => match as_number(v) {
                Some(x) if x.is_finite() && check(x) => x,
                _ => {
                    problems.push(self.field(name), show(v), allowed);
                    default
                }
            },
        }
    }

    /// An integer in `[min, max]`; `default` when absent.
    pub fn integer(
        &mut self,
        name: &str,
        default: i64,
        min: i64,
        max: i64,
        problems: &mut Problems,
    ) -> i64 {
        match self.raw(name) {
            None => default,
            Some(Value::Integer(i)) if (min..=max).contains(i) => *i,
            Some(v) => {
                problems.push(self.field(name), show(v), format!("an integer from {min} to {max}"));
                default
            }
        }
    }

    /// A boolean; `default` when absent.
    pub fn boolean(&mut self, name: &str, default: bool, problems: &mut Problems) -> bool {
        match self.raw(name) {
            None => default,
            Some(Value::Boolean(b)) => *b,
            Some(v) => {
                problems.push(self.field(name), show(v), "true or false");
                default
            }
        }
    }

    /// One of the strings in `choices`; `default` when absent.
    pub fn choice(
        &mut self,
        name: &str,
        default: &'static str,
        choices: &[&'static str],
        problems: &mut Problems,
    ) -> &'static str {
        match self.raw(name) {
            None => default,
            Some(Value::String(s)) if choices.contains(&s.as_str()) => {
                choices.iter().find(|c| **c == s.as_str()).copied().unwrap_or(default)
            }
            Some(v) => {
                let list: Vec<String> = choices.iter().map(|c| format!("{c:?}")).collect();
                problems.push(self.field(name), show(v), format!("one of {}", list.join(", ")));
                default
            }
        }
    }

    /// Either one number (the same in all `len` entries) or an array of exactly `len`
    /// numbers, each satisfying `check`.
    pub fn number_or_array(
        &mut self,
        name: &str,
        default: f64,
        len: usize,
        allowed: &str,
        check: impl Fn(f64) -> bool,
        problems: &mut Problems,
    ) -> Vec<f64> {
        let field = self.field(name);
        match self.raw(name) {
            None => vec![default; len],
            Some(Value::Array(a)) => {
                if a.len() != len {
                    problems.push(field, show(&Value::Array(a.clone())), format!("one number, or an array of exactly {len} numbers (one per element); {} given", a.len()));
                    return vec![default; len];
                }
                a.iter()
                    .enumerate()
                    .map(|(i, v)| match as_number(v) {
                        Some(x) if x.is_finite() && check(x) => x,
                        _ => {
                            problems.push(format!("{field}[{i}]"), show(v), allowed);
                            default
                        }
                    })
                    .collect()
            }
            Some(v) => match as_number(v) {
                Some(x) if x.is_finite() && check(x) => vec![x; len],
                _ => {
                    problems.push(
                        field,
                        show(v),
                        format!("{allowed}, or an array of {len} such numbers"),
                    );
                    vec![default; len]
                }
            },
        }
    }

    /// An array of points `[[x, y], ...]` with finite coordinates (at least `min_len`).
    pub fn points(
        &mut self,
        name: &str,
        min_len: usize,
        problems: &mut Problems,
    ) -> Option<Vec<[f64; 2]>> {
        let field = self.field(name);
        let allowed = format!("an array of at least {min_len} points [x, y] (m), finite");
        let Some(v) = self.raw(name) else {
            problems.push(field, "(missing)", allowed);
            return None;
        };
        let Value::Array(a) = v else {
            problems.push(field, show(v), allowed);
            return None;
        };
        if a.len() < min_len {
            problems.push(field, show(v), allowed);
            return None;
        }
        let mut out = Vec::with_capacity(a.len());
        let before = problems.0.len();
        for (i, p) in a.iter().enumerate() {
            match point(p) {
                Some(xy) => out.push(xy),
                None => problems.push(
                    format!("{field}[{i}]"),
                    show(p),
                    "a point [x, y] of two finite numbers (m)",
                ),
            }
        }
        (problems.0.len() == before).then_some(out)
    }

    /// One point `[x, y]` with finite coordinates.
    pub fn point(&mut self, name: &str, default: [f64; 2], problems: &mut Problems) -> [f64; 2] {
        match self.raw(name) {
            None => default,
            Some(v) => point(v).unwrap_or_else(|| {
                problems.push(
                    self.field(name),
                    show(v),
                    "a point [x, y] of two finite numbers (m)",
                );
                default
            }),
        }
    }

    /// An array of finite numbers.
    pub fn numbers(&mut self, name: &str, problems: &mut Problems) -> Option<Vec<f64>> {
        let v = self.raw(name)?;
        let field = self.field(name);
        let Value::Array(a) = v else {
            problems.push(field, show(v), "an array of finite numbers");
            return None;
        };
        let xs: Option<Vec<f64>> =
            a.iter().map(|x| as_number(x).filter(|x| x.is_finite())).collect();
        if xs.is_none() {
            problems.push(field, show(v), "an array of finite numbers");
        }
        xs
    }

    /// The array of tables `name` (`[[name]]` in TOML), each a section with the path
    /// `name[i]`; empty when absent.
    pub fn tables(&mut self, name: &str, problems: &mut Problems) -> Vec<Section<'a>> {
        let path = self.child(name);
        match self.raw(name) {
            None => Vec::new(),
            Some(Value::Array(a)) => a
                .iter()
                .enumerate()
                .filter_map(|(i, v)| match v {
                    Value::Table(t) => Some(Section {
                        path: format!("{path}[{i}]"),
                        table: Some(t),
                        used: BTreeSet::new(),
                    }),
                    other => {
                        problems.push(format!("{path}[{i}]"), show(other), "a table ([[…]])");
                        None
                    }
                })
                .collect(),
            Some(v) => {
                problems.push(path, show(v), "an array of tables ([[…]])");
                Vec::new()
            }
        }
    }

    /// Reports every key present but never asked for.
    pub fn finish(self, problems: &mut Problems) {
        if let Some(t) = self.table {
            let mut known: Vec<&str> = self.used.iter().map(|s| s.as_str()).collect();
            known.sort();
            for (k, v) in t {
                if !self.used.contains(k) {
                    problems.push(
                        self.child(k),
                        show(v),
                        format!("no such key here; known keys: {}", known.join(", ")),
                    );
                }
            }
        }
    }
}

fn as_number(v: &Value) -> Option<f64> {
    match v {
        Value::Float(x) => Some(*x),
        Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

fn point(v: &Value) -> Option<[f64; 2]> {
    match v {
        Value::Array(a) if a.len() == 2 => {
            let x = as_number(&a[0])?;
            let y = as_number(&a[1])?;
            (x.is_finite() && y.is_finite()).then_some([x, y])
        }
        _ => None,
    }
}

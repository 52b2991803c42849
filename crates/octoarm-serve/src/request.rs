//! The `POST /api/plan` body (docs/viewer.md): read field by field, so that every refusal
//! names the field, the value and what is allowed.

use crate::Limits;
use serde_json::{Map, Value};

/// A refused request: the HTTP status, the field at fault and why.
#[derive(Clone, Debug, PartialEq)]
pub struct Refusal {
    /// HTTP status (4xx).
    pub status: u16,
    /// The field at fault (`"body"` for the body as a whole, `"route"` for the URL).
    pub field: String,
    /// What was wrong and what is allowed.
    pub message: String,
}

impl Refusal {
    /// A 400 for `field`.
    pub fn bad(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self { status: 400, field: field.into(), message: message.into() }
    }

    /// The JSON body of the error response: `{"error": …, "field": …}`.
    pub fn body(&self) -> String {
        serde_json::json!({ "error": format!("{}: {}", self.field, self.message), "field": self.field })
            .to_string()
    }
}

/// What the arm is asked to do.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Aim {
    /// Reach `target_m` `[x, y]`, m.
    Reach {
        /// The target, m.
        target_m: [f64; 2],
    },
    /// Grasp the disc at `center_m` (m) of radius `radius_m` (m).
    Grasp {
        /// Centre, m.
        center_m: [f64; 2],
        /// Radius, m.
        radius_m: f64,
    },
}

/// A plan request, checked.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanRequest {
    /// The page's id: a new plan of the same client cancels its streaming job and starts
    /// from the state the arm was left in.
    pub client: String,
    /// The target or object.
    pub aim: Aim,
    /// Elements `N` of the arm (a change starts from rest).
    pub elements: usize,
    /// Mass-proportional damping rate, 1/s.
    pub damping_rate_per_s: f64,
    /// Simulated time to stream, s.
    pub duration_s: f64,
    /// Playback rate: simulated seconds per wall-clock second.
    pub speed: f64,
    /// Start from the straight arm at rest.
    pub reset: bool,
}

/// Defaults of the fields a request may leave out.
#[derive(Clone, Copy, Debug)]
pub struct Defaults {
    /// `"reach"` or `"grasp"`.
    pub task: &'static str,
    /// `N`.
    pub elements: usize,
    /// Damping rate, 1/s.
    pub damping_rate_per_s: f64,
    /// Simulated time per plan, s.
    pub duration_s: f64,
}

const FIELDS: [&str; 9] = [
    "client",
    "task",
    "target_m",
    "object",
    "elements",
    "damping_rate_per_s",
    "duration_s",
    "speed",
    "reset",
];

fn number(map: &Map<String, Value>, field: &str) -> Result<Option<f64>, Refusal> {
    match map.get(field) {
        None | Some(Value::Null) => Ok(None),
        Some(Value::Number(n)) => match n.as_f64() {
            Some(v) if v.is_finite() => Ok(Some(v)),
            _ => Err(Refusal::bad(field, format!("{n} is not a finite number"))),
        },
        Some(other) => Err(Refusal::bad(field, format!("{other} is not a number"))),
    }
}

fn within(field: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<f64, Refusal> {
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(Refusal::bad(field, format!("{v} is outside the allowed [{lo}, {hi}] {unit}")))
    }
}

fn point(value: &Value, field: &str, limit: f64) -> Result<[f64; 2], Refusal> {
    let items = value
        .as_array()
        .filter(|a| a.len() == 2)
        .ok_or_else(|| Refusal::bad(field, format!("{value} is not a point [x, y] in m")))?;
    let mut p = [0.0; 2];
    for (k, item) in items.iter().enumerate() {
        let name = format!("{field}[{k}]");
        let v = item
            .as_f64()
            .filter(|v| v.is_finite())
            .ok_or_else(|| Refusal::bad(&name, format!("{item} is not a finite number")))?;
        p[k] = within(&name, v, -limit, limit, "m")?;
    }
    Ok(p)
}

/// Reads the body of `POST /api/plan` (already within the size limit).
pub fn parse_plan(
    body: &[u8],
    defaults: &Defaults,
    limits: &Limits,
) -> Result<PlanRequest, Refusal> {
    let value: Value = serde_json::from_slice(body)
        .map_err(|e| Refusal::bad("body", format!("malformed JSON: {e}")))?;
    let map = value
        .as_object()
        .ok_or_else(|| Refusal::bad("body", format!("{value} is not a JSON object")))?;
    if let Some(unknown) = map.keys().find(|k| !FIELDS.contains(&k.as_str())) {
        return Err(Refusal::bad(
            unknown.as_str(),
            format!("unknown field; the fields are {}", FIELDS.join(", ")),
        ));
    }
    let client = match map.get("client") {
        Some(Value::String(s))
            if (1..=64).contains(&s.len())
                && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') =>
        {
            s.clone()
        }
        Some(other) => {
            return Err(Refusal::bad(
                "client",
                format!("{other} is not 1 to 64 letters, digits, - or _"),
            ));
        }
        None => {
            return Err(Refusal::bad(
                "client",
                "missing (the page's id, 1 to 64 letters, digits, - or _)",
            ));
        }
    };
    let task = match map.get("task") {
        None | Some(Value::Null) => defaults.task,
        Some(Value::String(s)) if s == "reach" => "reach",
        Some(Value::String(s)) if s == "grasp" => "grasp",
        Some(other) => {
            return Err(Refusal::bad("task", format!("{other} is not \"reach\" or \"grasp\"")));
        }
    };
    let reach_m = limits.max_target_distance_m;
    let aim = match task {
        "reach" => match map.get("target_m") {
            Some(v) if !v.is_null() => Aim::Reach { target_m: point(v, "target_m", reach_m)? },
            _ => {
                return Err(Refusal::bad(
                    "target_m",
                    "missing: a reach needs a target [x, y] in m",
                ));
            }
        },
        _ => {
            let object = map.get("object").and_then(Value::as_object).ok_or_else(|| {
                Refusal::bad(
                    "object",
                    "missing: a grasp needs {\"center_m\": [x, y], \"radius_m\": r}",
                )
            })?;
            let center =
                object.get("center_m").ok_or_else(|| Refusal::bad("object.center_m", "missing"))?;
            let center_m = point(center, "object.center_m", reach_m)?;
            let radius_m = number(object, "radius_m")
                .map_err(|r| Refusal::bad("object.radius_m", r.message))?
                .ok_or_else(|| Refusal::bad("object.radius_m", "missing"))?;
            let radius_m =
                within("object.radius_m", radius_m, 1e-3, limits.max_object_radius_m, "m")?;
            Aim::Grasp { center_m, radius_m }
        }
    };
    let elements = match map.get("elements") {
        None | Some(Value::Null) => defaults.elements,
        Some(Value::Number(n)) => match n.as_u64() {
            Some(e) if (limits.elements[0] as u64..=limits.elements[1] as u64).contains(&e) => {
                e as usize
            }
            _ => {
                return Err(Refusal::bad(
                    "elements",
                    format!(
                        "{n} is not an integer in [{}, {}]",
                        limits.elements[0], limits.elements[1]
                    ),
                ));
            }
        },
        Some(other) => return Err(Refusal::bad("elements", format!("{other} is not an integer"))),
    };
    let damping = number(map, "damping_rate_per_s")?.unwrap_or(defaults.damping_rate_per_s);
    let damping_rate_per_s =
        within("damping_rate_per_s", damping, 0.0, limits.max_damping_rate_per_s, "1/s")?;
    let duration = number(map, "duration_s")?.unwrap_or(defaults.duration_s);
    let duration_s = within("duration_s", duration, 0.04, limits.max_duration_s, "s")?;
    let speed =
        within("speed", number(map, "speed")?.unwrap_or(1.0), 0.1, 4.0, "(simulated s per s)")?;
    let reset = match map.get("reset") {
        None | Some(Value::Null) => false,
        Some(Value::Bool(b)) => *b,
        Some(other) => return Err(Refusal::bad("reset", format!("{other} is not true or false"))),
    };
    Ok(PlanRequest { client, aim, elements, damping_rate_per_s, duration_s, speed, reset })
}

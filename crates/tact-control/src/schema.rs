//! One schema for a controller's parameters, shared by the CLI, Python and scenario files.
//!
//! A controller's parameters are one serde tree, [`ParamSet`]: the shared ones ([`ControllerParams`])
//! and mode (b)'s ([`PrioritizedParams`]) side by side in one table (no field name is in both), each
//! nested as its struct is (`monitor.risk.sigma_gaze`, `qp.resolution`, `protective.retreat_speed`).
//! Every front end gives a partial tree, overlaid on the robot's defaults ([`ParamSet::overlay`]) and
//! then checked once ([`ParamSet::validate`]):
//! - a scenario file's `[controller]` table (tact-sim), as written;
//! - Python's keywords (`tact.Superposition(robot, skill, virtual_mass=2.0, monitor={...})`), the
//!   flat names of [`ALIASES`] mapped to their paths;
//! - the CLI's `--params FILE.toml|FILE.json` and `--param PATH=VALUE`.
//!
//! An error names the field's dotted path and what was expected ([`ParamError`]); the front end adds
//! where it came from (the file and line, the flag, the keyword). The serialised tree
//! ([`ParamSet::to_value`]) is the overlay that gives the same parameters back.
use serde_json::{Map, Value};
use tact_risk::SettingsError;

use crate::params::ControllerParams;
use crate::prioritized::PrioritizedParams;

/// A controller's whole parameter set: the shared parameters and mode (b)'s (which the other modes
/// do not read).
#[derive(Debug, Clone, PartialEq)]
pub struct ParamSet {
    pub shared: ControllerParams,
    pub prioritized: PrioritizedParams,
}

/// A parameter refused: its dotted path (`monitor.risk.sigma_gaze`, `barrier_gains[0]`) and what was
/// expected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{path}: {message}")]
pub struct ParamError {
    pub path: String,
    pub message: String,
}

impl ParamError {
    fn new(path: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            path: path.into(),
            message: message.into(),
        }
    }
}

/// The flat names of nested fields (Python's keywords and the CLI's short paths), with their paths.
/// A name here is read as its path wherever a path is read.
pub const ALIASES: [(&str, &str); 13] = [
    ("never_seen", "monitor.tracker.never_seen"),
    ("tracking_timeout", "monitor.tracker.timeout"),
    ("prediction", "monitor.tracker.prediction"),
    ("sigma_distance", "monitor.risk.sigma_distance"),
    ("sigma_gaze", "monitor.risk.sigma_gaze"),
    ("max_repulsion", "monitor.risk.max_force"),
    ("max_phase_rate", "monitor.risk.max_phase_rate"),
    ("contact_distance", "monitor.risk.contact_distance"),
    ("max_phase_time", "monitor.clock.max_phase_time"),
    ("resolution", "qp.resolution"),
    ("solver", "qp.level_solver"),
    ("solver_time_limit", "qp.solver.time_limit"),
    ("safety_activation", "qp.safety_activation"),
];

/// The path of `name`: its alias's, or itself.
pub fn resolve_alias(name: &str) -> &str {
    ALIASES
        .iter()
        .find(|(alias, _)| *alias == name)
        .map_or(name, |(_, path)| path)
}

/// One field as a command line sets it, `PATH=VALUE` (`monitor.risk.sigma_gaze=0.8`, `max_repulsion=20`,
/// `never_seen=no-user`, `barrier_gains=[90, 18]`): the value in TOML, or a string where it is not
/// TOML. The tree it makes ([`nested`]), checked over the WAM's parameters (the fields and ranges are
/// every robot's).
pub fn assignment(s: &str) -> Result<Map<String, Value>, ParamError> {
    let (path, text) = s.split_once('=').ok_or_else(|| {
        ParamError::new(
            s,
            "expected PATH=VALUE (e.g. monitor.risk.sigma_gaze=0.8 or max_repulsion=20)",
        )
    })?;
    let (path, text) = (path.trim(), text.trim());
    let value = match toml::from_str::<toml::Table>(&format!("v = {text}")) {
        Ok(mut t) => {
            serde_json::to_value(t.remove("v")).map_err(|e| ParamError::new(path, e.to_string()))?
        }
        Err(_) => Value::String(text.to_string()),
    };
    let mut table = Map::new();
    table.insert(path.to_string(), value);
    check(&table)?;
    Ok(nested(&table))
}

/// Whether the schema takes `table` (laid over the WAM's parameters: the fields and ranges are every
/// robot's; a tool link is checked when a controller is built).
pub fn check(table: &Map<String, Value>) -> Result<(), ParamError> {
    let wam = ControllerParams::for_robot(&tact_robot::RobotDescription::wam());
    ParamSet::new(wam)
        .overlay(&Value::Object(table.clone()))
        .map(|_| ())
}

/// `table` with every key a field of the top level: a flat name ([`ALIASES`]) or a dotted path
/// (`monitor.risk.sigma_gaze`) becomes the nested tables it names, so that tables from several front
/// ends merge ([`merge_tables`]) field by field.
pub fn nested(table: &Map<String, Value>) -> Map<String, Value> {
    let mut out = Map::new();
    for (key, value) in table {
        let mut node = value.clone();
        for part in resolve_alias(key).rsplit('.') {
            let mut m = Map::new();
            m.insert(part.to_string(), node);
            node = Value::Object(m);
        }
        if let Value::Object(m) = node {
            merge_tables(&mut out, &m);
        }
    }
    out
}

/// `over` laid over `base` (both [`nested`]): a table key by key, any other value replacing.
pub fn merge_tables(base: &mut Map<String, Value>, over: &Map<String, Value>) {
    for (k, v) in over {
        match (base.get_mut(k), v) {
            (Some(Value::Object(b)), Value::Object(o)) => merge_tables(b, o),
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

/// The head predictor's path: `true` there is the predictor at its defaults, `false` none.
const PREDICTION: &str = "monitor.tracker.prediction";

impl ParamSet {
    /// `shared` with mode (b)'s defaults.
    pub fn new(shared: ControllerParams) -> Self {
        Self {
            shared,
            prioritized: PrioritizedParams::default(),
        }
    }

    /// Whether the field at `path` (dotted, or an alias) is mode (b)'s.
    pub fn is_mode_b(path: &str) -> bool {
        let top = resolve_alias(path).split(['.', '[']).next().unwrap_or("");
        object(&PrioritizedParams::default()).contains_key(top)
    }

    /// The serde form of the shared parameters alone (mode (a)'s and the baselines' whole set).
    pub fn shared_value(&self) -> Value {
        Value::Object(object(&self.shared))
    }

    /// The serde form: one table of the shared fields and mode (b)'s.
    pub fn to_value(&self) -> Value {
        let mut top = object(&self.shared);
        top.extend(object(&self.prioritized));
        Value::Object(top)
    }

    /// These parameters with the partial tree `overrides` (a table whose keys are fields or
    /// [`ALIASES`]) laid over them, checked ([`ParamSet::validate`]). A table replaces only the keys
    /// it holds; any other value (a number, a list, a variant) replaces the field's value.
    pub fn overlay(&self, overrides: &Value) -> Result<Self, ParamError> {
        let Value::Object(over) = overrides else {
            return Err(ParamError::new(
                "",
                format!("expected a table of parameters, got {overrides}"),
            ));
        };
        let mut tree = self.to_value();
        for (key, value) in over {
            let path = resolve_alias(key);
            set_path(&mut tree, path, value)?;
        }
        let set = Self::from_value(tree)?;
        set.validate()?;
        Ok(set)
    }

    /// These parameters with the one field at `path` (dotted, or an alias) set to `value`, checked.
    pub fn with(&self, path: &str, value: Value) -> Result<Self, ParamError> {
        let mut over = Map::new();
        over.insert(path.to_string(), value);
        self.overlay(&Value::Object(over))
    }

    /// From a whole tree (every field present, as [`ParamSet::to_value`] gives it).
    fn from_value(tree: Value) -> Result<Self, ParamError> {
        let Value::Object(mut top) = tree else {
            return Err(ParamError::new("", "expected a table"));
        };
        let prioritized_keys: Vec<String> = object(&PrioritizedParams::default())
            .keys()
            .cloned()
            .collect();
        let mut prioritized = Map::new();
        for k in prioritized_keys {
            if let Some(v) = top.remove(&k) {
                prioritized.insert(k, v);
            }
        }
        Ok(Self {
            shared: typed(Value::Object(top))?,
            prioritized: typed(Value::Object(prioritized))?,
        })
    }

    /// Checks every value against its range; the error names the first one out of it.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.shared.validate()?;
        self.prioritized.validate()
    }
}

/// `v`'s serde form as a table (the parameter structs serialise to tables).
fn object<T: serde::Serialize>(v: &T) -> Map<String, Value> {
    match serde_json::to_value(v) {
        Ok(Value::Object(m)) => m,
        _ => Map::new(),
    }
}

/// A struct from its tree, the error naming the path of the field refused.
fn typed<T: serde::de::DeserializeOwned>(tree: Value) -> Result<T, ParamError> {
    serde_path_to_error::deserialize(tree).map_err(|e| {
        let path = e.path().to_string();
        let path = if path == "." { String::new() } else { path };
        let message = e.into_inner().to_string();
        // A non-finite number comes as tact-qp's string form ("inf", "-inf", "nan"; JSON has no such
        // number): where a number is expected, it is a number out of its range.
        let message = ["inf", "-inf", "nan"]
            .into_iter()
            .find(|v| message.starts_with(&format!("invalid type: string \"{v}\", expected f64")))
            .map_or(message.clone(), |v| {
                format!("{v} is outside its range: expected a finite number")
            });
        ParamError::new(path, message)
    })
}

/// Lays `value` over the field at `path` of `tree`: a table over a table key by key, anything else
/// replacing it. A key the tree does not have is refused, naming the keys it has.
fn set_path(tree: &mut Value, path: &str, value: &Value) -> Result<(), ParamError> {
    let mut node = tree;
    let mut walked = String::new();
    for part in path.split('.') {
        // An optional table left out (`prediction = None`): its fields are its struct's defaults, and
        // the struct refuses a key it does not have.
        if node.is_null() {
            let mut table = Map::new();
            table.insert(part.to_string(), Value::Null);
            *node = Value::Object(table);
        }
        let Value::Object(table) = node else {
            return Err(ParamError::new(
                walked,
                format!("holds a value, not a table with `{part}`"),
            ));
        };
        if !table.contains_key(part) {
            let known: Vec<&str> = table.keys().map(String::as_str).collect();
            let at = if walked.is_empty() {
                String::new()
            } else {
                format!(" of `{walked}`")
            };
            return Err(ParamError::new(
                join(&walked, part),
                format!("unknown field; the fields{at} are: {}", known.join(", ")),
            ));
        }
        walked = join(&walked, part);
        node = table.get_mut(part).expect("checked above");
    }
    merge(node, value, &walked)
}

fn join(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

fn merge(base: &mut Value, over: &Value, path: &str) -> Result<(), ParamError> {
    let over = match (path, over) {
        (PREDICTION, Value::Bool(true)) => &Value::Object(Map::new()),
        (PREDICTION, Value::Bool(false)) => &Value::Null,
        _ => over,
    };
    let (Value::Object(b), Value::Object(o)) = (&mut *base, over) else {
        *base = over.clone();
        return Ok(());
    };
    // A table of one key none of whose keys it holds is a variant written as a table (`{ damper = {..} }`
    // over `{ hard = .. }`): the new variant replaces it (an unknown key is then refused by the struct).
    if b.len() == 1 && !o.is_empty() && o.keys().all(|k| !b.contains_key(k)) {
        *base = over.clone();
        return Ok(());
    }
    for (k, v) in o {
        let here = join(path, k);
        match b.get_mut(k) {
            Some(bv) => merge(bv, v, &here)?,
            None => {
                let known: Vec<&str> = b.keys().map(String::as_str).collect();
                return Err(ParamError::new(
                    here,
                    format!(
                        "unknown field; the fields of `{path}` are: {}",
                        known.join(", ")
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// What a field's value must be.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Range {
    /// Finite and > 0.
    Positive,
    /// Finite and ≥ 0.
    NonNegative,
    /// Finite.
    Finite,
    /// A whole number of at most this many.
    AtMost(usize),
}

impl Range {
    fn holds(self, v: f64) -> bool {
        match self {
            Range::Positive => v.is_finite() && v > 0.0,
            Range::NonNegative => v.is_finite() && v >= 0.0,
            Range::Finite => v.is_finite(),
            Range::AtMost(k) => v.is_finite() && v >= 0.0 && v <= k as f64 && v.fract() == 0.0,
        }
    }

    fn expected(self) -> String {
        match self {
            Range::Positive => "a finite number > 0".into(),
            Range::NonNegative => "a finite number >= 0".into(),
            Range::Finite => "finite numbers".into(),
            Range::AtMost(k) => format!("a whole number from 0 to {k}"),
        }
    }
}

/// A value out of its range: the field's path, the value and the range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutOfRange {
    pub path: &'static str,
    pub value: f64,
    pub range: Range,
}

impl From<OutOfRange> for ParamError {
    fn from(e: OutOfRange) -> Self {
        ParamError::new(
            e.path,
            format!(
                "{} is outside its range: expected {}",
                e.value,
                e.range.expected()
            ),
        )
    }
}

fn first_out(checks: &[(&'static str, f64, Range)]) -> Option<OutOfRange> {
    checks
        .iter()
        .find(|(_, v, r)| !r.holds(*v))
        .map(|&(path, value, range)| OutOfRange { path, value, range })
}

fn settings_error(prefix: &str, e: SettingsError) -> ParamError {
    let (name, value, range) = match e {
        SettingsError::NotPositive { name, value } => (name, value, Range::Positive),
        SettingsError::Negative { name, value } => (name, value, Range::NonNegative),
    };
    ParamError::new(
        join(prefix, name),
        format!(
            "{value} is outside its range: expected {}",
            range.expected()
        ),
    )
}

impl ControllerParams {
    /// The first of this struct's own numbers out of its range (the controllers' constructors refuse
    /// the same; the risk monitor's settings are checked by [`ControllerParams::validate`]).
    pub fn out_of_range(&self) -> Option<OutOfRange> {
        let tool_point = if self.tool_point.iter().all(|v| v.is_finite()) {
            0.0
        } else {
            f64::NAN
        };
        first_out(&[
            ("virtual_mass", self.virtual_mass, Range::Positive),
            ("control_period", self.control_period, Range::Positive),
            (
                "orientation_stiffness",
                self.orientation_stiffness,
                Range::NonNegative,
            ),
            (
                "orientation_damping",
                self.orientation_damping,
                Range::NonNegative,
            ),
            ("joint_damping", self.joint_damping, Range::NonNegative),
            (
                "collision_margin",
                self.collision_margin,
                Range::NonNegative,
            ),
            ("tool_point", tool_point, Range::Finite),
            ("damping", self.damping.unwrap_or(0.0), Range::NonNegative),
            (
                "torque_rate_limit",
                self.torque_rate_limit.unwrap_or(1.0),
                Range::Positive,
            ),
        ])
    }

    /// Checks every value, the risk monitor's included; the error names the field's path and range.
    pub fn validate(&self) -> Result<(), ParamError> {
        if let Some(e) = self.out_of_range() {
            return Err(e.into());
        }
        let m = &self.monitor;
        m.risk
            .validate()
            .map_err(|e| settings_error("monitor.risk", e))?;
        if let Some(p) = &m.tracker.prediction {
            p.validate()
                .map_err(|e| settings_error("monitor.tracker.prediction", e))?;
        }
        m.tracker
            .validate()
            .map_err(|e| settings_error("monitor.tracker", e))?;
        m.clock
            .validate()
            .map_err(|e| settings_error("monitor.clock", e))?;
        m.lost_tracking
            .validate()
            .map_err(|e| settings_error("monitor", e))?;
        m.policy
            .validate()
            .map_err(|e| settings_error("monitor.policy", e))
    }
}

impl PrioritizedParams {
    /// The first of this struct's own numbers (not its QP settings') out of its range (mode (b)'s
    /// constructor refuses the same).
    pub fn out_of_range(&self) -> Option<OutOfRange> {
        if let Some(p) = self
            .object_points_in_tool
            .iter()
            .flatten()
            .find(|v| !v.is_finite())
        {
            return Some(OutOfRange {
                path: "object_points_in_tool",
                value: *p,
                range: Range::Finite,
            });
        }
        first_out(&[
            (
                "object_points_in_tool",
                self.object_points_in_tool.len() as f64,
                Range::AtMost(crate::prioritized::MAX_OBJECT_POINTS),
            ),
            (
                "barrier_links",
                self.barrier_links as f64,
                Range::AtMost(crate::prioritized::MAX_BARRIER_LINKS),
            ),
            (
                "barrier_distance",
                self.barrier_distance,
                Range::NonNegative,
            ),
            ("barrier_gains[0]", self.barrier_gains.0, Range::NonNegative),
            ("barrier_gains[1]", self.barrier_gains.1, Range::NonNegative),
            (
                "orientation_gains[0]",
                self.orientation_gains.0,
                Range::NonNegative,
            ),
            (
                "orientation_gains[1]",
                self.orientation_gains.1,
                Range::NonNegative,
            ),
            ("posture_gains[0]", self.posture_gains.0, Range::NonNegative),
            ("posture_gains[1]", self.posture_gains.1, Range::NonNegative),
            (
                "orientation_weight",
                self.orientation_weight,
                Range::Positive,
            ),
        ])
        .or_else(|| {
            self.protective.invalid().map(|(path, value)| OutOfRange {
                path,
                value,
                range: Range::NonNegative,
            })
        })
    }

    /// Checks every value, the QP settings' and the protective reaction's included.
    pub fn validate(&self) -> Result<(), ParamError> {
        if let Some(e) = self.out_of_range() {
            return Err(e.into());
        }
        self.qp.validate().map_err(|e| match e {
            tact_qp::BuildError::BadSetting(name) => ParamError::new(
                format!("qp.{name}"),
                format!(
                    "out of its range: expected {}",
                    tact_qp::setting_range(name)
                ),
            ),
            other => ParamError::new("qp", other.to_string()),
        })
    }
}

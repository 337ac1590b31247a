//! The scenarios a study or a single run names: tact-sim's presets, the two push directions as presets
//! of their own, a preset's values overridden one by one (what `tact simulate`'s scenario flags do), and
//! scenario files (`PATH.toml`, tact-sim's [`tact_sim::scenario::file`]).
use std::path::Path;

use serde::{Deserialize, Serialize};
use tact_sim::scenario::{
    Gaze, PushDirection, SCENARIO_NAMES, Scenario, ScenarioFile, ScenarioSpec,
};

use crate::error::{Result, StudyError};
use crate::paired::Disturbance;

/// A scenario under the name a study was given (e.g. `push-vertical`, or a file's stem): the name
/// labels its runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NamedScenario {
    pub label: String,
    /// The preset; for a file, the preset it equals, else [`Scenario::None`] (its description is the
    /// file's: [`Self::spec`]).
    pub scenario: Scenario,
    /// The scenario file it was read from, with its text.
    #[serde(skip)]
    pub file: Option<ScenarioFile>,
}

impl NamedScenario {
    /// The preset `name` ([`preset`]) under its own name.
    pub fn preset(name: &str) -> Result<Self> {
        let scenario = preset(name).ok_or_else(|| unknown(name))?;
        Ok(Self {
            label: name.to_string(),
            scenario,
            file: None,
        })
    }

    /// The scenario file at `path`, labelled by its stem.
    pub fn file(path: &Path) -> Result<Self> {
        let file = ScenarioFile::read(path)?;
        Ok(Self {
            label: file.stem(),
            scenario: Scenario::from_spec(&file.spec).unwrap_or(Scenario::None),
            file: Some(file),
        })
    }

    /// `name_or_path` as `--scenario` takes it: a preset ([`resolve`] with `overrides`), or a scenario
    /// file (`PATH.toml`; the overrides do not apply to it).
    pub fn resolve(name_or_path: &str, overrides: &ScenarioOverrides) -> Result<Self> {
        if !is_file_name(name_or_path) {
            return Ok(Self {
                label: name_or_path.to_string(),
                scenario: resolve(name_or_path, overrides)?,
                file: None,
            });
        }
        if let Some(flag) = overrides.given().first() {
            return Err(StudyError::Spec(format!(
                "{flag} applies to the presets only; write the value in {name_or_path}"
            )));
        }
        Self::file(Path::new(name_or_path))
    }

    /// The scenario's description: the file's, or the preset's.
    pub fn spec(&self) -> ScenarioSpec {
        match &self.file {
            Some(f) => f.spec.clone(),
            None => self.scenario.spec(),
        }
    }

    /// The file's text, for a scenario read from a file.
    pub fn text(&self) -> Option<&str> {
        self.file.as_ref().map(|f| f.text.as_str())
    }

    /// What a run of it is disturbed by.
    pub fn disturbance(&self) -> Disturbance {
        Disturbance::from(self.spec())
    }

    /// Whether it disturbs a run at all (its run is then the undisturbed reference).
    pub fn is_undisturbed(&self) -> bool {
        self.disturbance().is_none()
    }

    /// A push preset's force replaced by `force` \[N\] (a study's `--push-force`); other scenarios,
    /// files among them, keep theirs.
    pub fn set_push_force(&mut self, force: f64) {
        if let (None, Scenario::Push { force: f, .. }) = (&self.file, &mut self.scenario) {
            *f = force;
        }
    }

    /// Checks its values' ranges (a file's were checked as it was read).
    pub fn validate(&self) -> Result<()> {
        match &self.file {
            Some(_) => Ok(()),
            None => validate(&self.label, &self.scenario),
        }
    }
}

/// `--scenario`'s value: a preset's name or a scenario file's path (read, and its errors told, when it
/// is resolved).
pub fn parse_scenario_arg(s: &str) -> std::result::Result<String, String> {
    if is_file_name(s) || names().contains(&s) {
        Ok(s.to_string())
    } else {
        Err(format!(
            "`{s}` is neither a preset ({}) nor a scenario file PATH.toml",
            names().join(", ")
        ))
    }
}

/// The `--help` of a scenario argument, with the presets listed.
pub fn help() -> String {
    format!(
        "The scenario: a preset ({}), whose values the scenario flags override, or a scenario file \
         PATH.toml (docs/simulation.md \"Scenario files\"; `scenarios/` holds the presets' own)",
        names().join(", ")
    )
}

/// Whether `--scenario` names a file rather than a preset.
pub fn is_file_name(name_or_path: &str) -> bool {
    name_or_path.ends_with(".toml") || name_or_path.contains(std::path::MAIN_SEPARATOR)
}

/// The scenario names a study accepts: the library's presets, and `push-parallel` and `push-vertical`
/// (the `push` preset in each direction, for studies that compare them).
pub fn names() -> Vec<&'static str> {
    let mut names = SCENARIO_NAMES.to_vec();
    names.extend(["push-parallel", "push-vertical"]);
    names
}

/// A scenario preset by one of [`names`].
pub fn preset(name: &str) -> Option<Scenario> {
    let push = |direction| match Scenario::preset("push") {
        Some(Scenario::Push { force, .. }) => Some(Scenario::Push { force, direction }),
        _ => None,
    };
    match name {
        "push-parallel" => push(PushDirection::Parallel),
        "push-vertical" => push(PushDirection::Vertical),
        other => Scenario::preset(other),
    }
}

fn unknown(name: &str) -> StudyError {
    StudyError::UnknownScenario {
        name: name.to_string(),
        valid: names().join(", "),
    }
}

/// A preset's values overridden one by one; `None` keeps the preset's. With the `clap` feature these
/// are `tact simulate`'s scenario flags; their serde form (the same names) is Python's keywords.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
pub struct ScenarioOverrides {
    /// intrude: phase fraction of the movement at which the head stands beside the path, in [0, 1].
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "F", allow_negative_numbers = true)
    )]
    pub head_at: Option<f64>,
    /// intrude, walk-through: horizontal distance of the head from the path in m, in [0, 3].
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "M", allow_negative_numbers = true)
    )]
    pub head_offset: Option<f64>,
    /// intrude, walk-through: where the user looks.
    #[cfg_attr(feature = "clap", arg(long, value_parser = cli::gaze()))]
    pub gaze: Option<Gaze>,
    /// walk-through: the walking speed in m/s, in (0, 3] (default 0.9; ISO 13855 takes 1.6 for walking).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "M_PER_S", allow_negative_numbers = true)
    )]
    pub head_speed: Option<f64>,
    /// push: the force at the tool in N, in [0, 200].
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "N", allow_negative_numbers = true)
    )]
    pub push_force: Option<f64>,
    /// push: its direction.
    #[cfg_attr(feature = "clap", arg(long, value_name = "DIR", value_parser = cli::push_direction()))]
    pub push_dir: Option<PushDirection>,
    /// tracking-dropout: when the motion capture loses the head, as a fraction of the movement, in [0, 1].
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "F", allow_negative_numbers = true)
    )]
    pub dropout_start: Option<f64>,
    /// tracking-dropout: for how long, as a fraction of the movement, in [0, 1].
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "F", allow_negative_numbers = true)
    )]
    pub dropout_duration: Option<f64>,
}

/// The overrides' names, as flags.
pub const FLAGS: [&str; 8] = [
    "--head-at",
    "--head-offset",
    "--gaze",
    "--head-speed",
    "--push-force",
    "--push-dir",
    "--dropout-start",
    "--dropout-duration",
];

impl ScenarioOverrides {
    /// The names of the overrides that are set.
    pub fn given(&self) -> Vec<&'static str> {
        let set = [
            self.head_at.is_some(),
            self.head_offset.is_some(),
            self.gaze.is_some(),
            self.head_speed.is_some(),
            self.push_force.is_some(),
            self.push_dir.is_some(),
            self.dropout_start.is_some(),
            self.dropout_duration.is_some(),
        ];
        FLAGS
            .iter()
            .zip(set)
            .filter(|(_, s)| *s)
            .map(|(f, _)| *f)
            .collect()
    }
}

/// The overrides that apply to a scenario.
fn applicable(s: &Scenario) -> &'static [&'static str] {
    match s {
        Scenario::None => &[],
        Scenario::Intrude { .. } => &FLAGS[0..3],
        Scenario::WalkThrough { .. } => &FLAGS[1..4],
        Scenario::Push { .. } => &FLAGS[4..6],
        Scenario::TrackingDropout { .. } => &FLAGS[6..8],
    }
}

/// The preset `name` with `overrides` applied; refuses overrides that do not apply to it and values out
/// of range.
pub fn resolve(name: &str, overrides: &ScenarioOverrides) -> Result<Scenario> {
    let mut s = preset(name).ok_or_else(|| unknown(name))?;
    let allowed = applicable(&s);
    if let Some(flag) = overrides.given().into_iter().find(|f| !allowed.contains(f)) {
        return Err(StudyError::Spec(if allowed.is_empty() {
            format!("{flag} does not apply to scenario `{name}`, which takes no scenario flags")
        } else {
            format!(
                "{flag} does not apply to scenario `{name}`; its flags are {}",
                allowed.join(", ")
            )
        }));
    }
    let o = overrides;
    match &mut s {
        Scenario::None => {}
        Scenario::Intrude {
            head_at,
            head_offset,
            gaze,
        } => {
            *head_at = o.head_at.unwrap_or(*head_at);
            *head_offset = o.head_offset.unwrap_or(*head_offset);
            *gaze = o.gaze.unwrap_or(*gaze);
        }
        Scenario::WalkThrough {
            head_offset,
            gaze,
            head_speed,
        } => {
            *head_offset = o.head_offset.unwrap_or(*head_offset);
            *gaze = o.gaze.unwrap_or(*gaze);
            *head_speed = o.head_speed.unwrap_or(*head_speed);
        }
        Scenario::Push { force, direction } => {
            *force = o.push_force.unwrap_or(*force);
            *direction = o.push_dir.unwrap_or(*direction);
        }
        Scenario::TrackingDropout { start, duration } => {
            *start = o.dropout_start.unwrap_or(*start);
            *duration = o.dropout_duration.unwrap_or(*duration);
        }
    }
    validate(name, &s)?;
    Ok(s)
}

/// [`Scenario::validate`], the message naming the scenario.
pub fn validate(name: &str, s: &Scenario) -> Result<()> {
    s.validate()
        .map_err(|e| StudyError::Spec(format!("scenario `{name}`: {e}")))
}

/// A description's values as JSON (what a report of a file's scenario shows).
pub fn spec_parameters(s: &ScenarioSpec) -> serde_json::Value {
    serde_json::to_value(s).unwrap_or(serde_json::Value::Null)
}

/// The scenario's parameters as JSON, without its name.
pub fn parameters(s: &Scenario) -> serde_json::Value {
    let mut v = serde_json::to_value(s).unwrap_or(serde_json::Value::Null);
    if let Some(map) = v.as_object_mut() {
        map.remove("name");
    }
    v
}

/// The names of a gaze and a push direction, as the command line and the tables spell them.
pub fn gaze_name(g: Gaze) -> &'static str {
    match g {
        Gaze::Toward => "toward",
        Gaze::Away => "away",
    }
}

/// See [`gaze_name`].
pub fn push_direction_name(d: PushDirection) -> &'static str {
    match d {
        PushDirection::Parallel => "parallel",
        PushDirection::Vertical => "vertical",
    }
}

#[cfg(feature = "clap")]
mod cli {
    use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
    use tact_sim::scenario::{Gaze, PushDirection};

    pub fn gaze() -> impl TypedValueParser<Value = Gaze> {
        PossibleValuesParser::new([
            PossibleValue::new("toward").help("At the robot's path (attentive)"),
            PossibleValue::new("away").help("Away from it (inattentive)"),
        ])
        .map(|s| {
            if s == "toward" {
                Gaze::Toward
            } else {
                Gaze::Away
            }
        })
    }

    pub fn push_direction() -> impl TypedValueParser<Value = PushDirection> {
        PossibleValuesParser::new([
            PossibleValue::new("parallel").help("In the table plane (world y)"),
            PossibleValue::new("vertical").help("Vertical, upward"),
        ])
        .map(|s| {
            if s == "parallel" {
                PushDirection::Parallel
            } else {
                PushDirection::Vertical
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_apply_to_their_scenario_only() {
        let o = ScenarioOverrides {
            head_at: Some(0.6),
            gaze: Some(Gaze::Toward),
            ..Default::default()
        };
        assert_eq!(
            resolve("intrude", &o).unwrap(),
            Scenario::Intrude {
                head_at: 0.6,
                head_offset: tact_sim::scenario::DEFAULT_OFFSET,
                gaze: Gaze::Toward
            }
        );
        let err = resolve("push", &o).unwrap_err().to_string();
        assert!(err.contains("--head-at does not apply to scenario `push`; its flags are --push-force, --push-dir"), "{err}");
        let err = resolve("none", &o).unwrap_err().to_string();
        assert!(err.contains("takes no scenario flags"), "{err}");
        let far = ScenarioOverrides {
            head_offset: Some(4.0),
            ..Default::default()
        };
        let err = resolve("walk-through", &far).unwrap_err().to_string();
        assert!(err.contains("head-offset = 4 m is outside [0, 3]"), "{err}");
        assert!(
            resolve("nowhere", &far)
                .unwrap_err()
                .to_string()
                .contains("valid scenarios: none, intrude")
        );
    }

    #[test]
    fn push_presets_differ_in_direction_only() {
        match (preset("push-parallel"), preset("push-vertical")) {
            (
                Some(Scenario::Push {
                    force: a,
                    direction: PushDirection::Parallel,
                }),
                Some(Scenario::Push {
                    force: b,
                    direction: PushDirection::Vertical,
                }),
            ) => assert_eq!(a, b),
            other => panic!("{other:?}"),
        }
    }
}

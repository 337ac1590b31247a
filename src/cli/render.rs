//! `tact render`: a run folder of `tact simulate` as a video (MP4, GIF), a still (PNG) or a folder of
//! stills, rendered offscreen by MuJoCo's renderer (docs/rendering.md).
use std::collections::HashSet;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use tact::render::{CameraSpec, Clip, RenderSettings, Role, RunLog, render_run};

/// A marker, for `--hide`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MarkerArg {
    /// The head the controller believes in (held, predicted or stale).
    Believed,
    /// d_min around the closest point while the barrier is on.
    Barrier,
    /// The undisturbed path.
    Reference,
    /// The path taken so far.
    Path,
    /// The repulsion f_O at x_O.
    Repulsion,
    /// The push at the tool.
    Push,
    /// The learned stiffness at the tool as an ellipsoid.
    Stiffness,
    /// The heads-up line.
    Hud,
}

impl MarkerArg {
    fn role(self) -> Role {
        match self {
            Self::Believed => Role::BelievedHead,
            Self::Barrier => Role::Barrier,
            Self::Reference => Role::UndisturbedPath,
            Self::Path => Role::PathTaken,
            Self::Repulsion => Role::Repulsion,
            Self::Push => Role::Push,
            Self::Stiffness => Role::Stiffness,
            Self::Hud => Role::Hud,
        }
    }
}

/// The camera: a preset, then any of its values changed.
#[derive(Args, Clone, Debug, Default)]
pub struct CameraFlags {
    /// The view: `task` (the task's fixed camera on the interaction), `front`, `side` or `top`.
    #[arg(long, value_name = "task|front|side|top", default_value = "task")]
    pub camera: String,
    /// The point the camera looks at, `X,Y,Z` in m (world frame, z up).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_point, allow_negative_numbers = true)]
    pub lookat: Option<[f64; 3]>,
    /// The camera's distance from --lookat in m.
    #[arg(long, value_name = "M")]
    pub distance: Option<f64>,
    /// The camera's azimuth in degrees (about z, from +x).
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pub azimuth: Option<f64>,
    /// The camera's elevation in degrees (negative: from above).
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pub elevation: Option<f64>,
}

impl CameraFlags {
    pub fn spec(&self, task: tact::skill::Task) -> anyhow::Result<CameraSpec> {
        let mut c = CameraSpec::preset(&self.camera, task)?;
        if let Some(p) = self.lookat {
            c.lookat = p;
        }
        if let Some(d) = self.distance {
            if !(d.is_finite() && d > 0.0) {
                bail!("--distance {d}: expected a distance in m > 0");
            }
            c.distance = d;
        }
        if let Some(a) = self.azimuth {
            c.azimuth = a;
        }
        if let Some(e) = self.elevation {
            c.elevation = e;
        }
        Ok(c)
    }
}

fn parse_point(s: &str) -> Result<[f64; 3], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("`{s}` is not a point X,Y,Z in m"))?;
    match v[..] {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok([x, y, z]),
        _ => Err(format!("`{s}` is not a point X,Y,Z in m (three numbers)")),
    }
}

/// `--size`: WIDTHxHEIGHT, both even.
pub fn parse_size(s: &str) -> Result<(usize, usize), String> {
    let bad = || format!("`{s}` is not a size WIDTHxHEIGHT in pixels, both even and in [16, 4096]");
    let (w, h) = s.split_once('x').ok_or_else(bad)?;
    let (w, h): (usize, usize) = (w.parse().map_err(|_| bad())?, h.parse().map_err(|_| bad())?);
    if (16..=4096).contains(&w) && (16..=4096).contains(&h) && w % 2 == 0 && h % 2 == 0 {
        Ok((w, h))
    } else {
        Err(bad())
    }
}

/// How a run is drawn: the size, the camera, the markers left out.
#[derive(Args, Clone, Debug)]
pub struct ViewFlags {
    /// The image's size in pixels.
    #[arg(long, value_name = "WxH", default_value = "640x480", value_parser = parse_size)]
    pub size: (usize, usize),
    #[command(flatten)]
    pub camera: CameraFlags,
    /// Markers to leave out (comma-separated).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub hide: Vec<MarkerArg>,
}

impl ViewFlags {
    pub fn settings(&self, run: &RunLog) -> anyhow::Result<RenderSettings> {
        let mut s = RenderSettings::for_run(run);
        (s.width, s.height) = self.size;
        s.camera = self.camera.spec(run.info.task)?;
        s.hidden = self.hide.iter().map(|m| m.role()).collect::<HashSet<_>>();
        Ok(s)
    }
}

#[derive(Args)]
pub struct RenderArgs {
    /// A run folder written by `tact simulate` (metrics.json, log.csv, reference.csv).
    #[arg(value_name = "RUN_DIR")]
    pub run: PathBuf,
    /// What to write: a video FILE.mp4 or FILE.gif, a still FILE.png (at --at, else the closest
    /// approach), or a folder DIR/ of stills (start, closest approach, strongest push, end).
    #[arg(long, value_name = "FILE.mp4|FILE.gif|FILE.png|DIR/")]
    pub out: PathBuf,
    /// Frames per second of a video.
    #[arg(long, default_value_t = 30.0)]
    pub fps: f64,
    /// A video's start, in s of the run.
    #[arg(long, value_name = "S")]
    pub from: Option<f64>,
    /// A video's end, in s of the run.
    #[arg(long, value_name = "S")]
    pub to: Option<f64>,
    /// A still's time: `start`, `closest` (the closest approach, the default), `push` (the strongest
    /// push), `end`, or seconds of the run (a folder of stills gets that time besides its own).
    #[arg(long, value_name = "S|start|closest|push|end", value_parser = tact::render::At::parse)]
    pub at: Option<tact::render::At>,
    #[command(flatten)]
    pub view: ViewFlags,
}

/// Renders the run folder `dir` to `out`, with a progress bar on a terminal; prints what it wrote.
pub fn render_dir(dir: &Path, out: &Path, view: &ViewFlags, clip: &Clip) -> anyhow::Result<()> {
    let run = RunLog::read(dir)?;
    let settings = view.settings(&run)?;
    let bar = if std::io::stderr().is_terminal() {
        ProgressBar::new(0)
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("render {bar:40} {pos}/{len} frames {elapsed}")
            .expect("the template is valid"),
    );
    let rendered = render_run(&run, out, settings, clip, &mut |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    })
    .with_context(|| format!("rendering {}", dir.display()))?;
    bar.finish_and_clear();
    for f in &rendered.files {
        println!("  -> {}", f.display());
    }
    println!(
        "  {} frames of {}x{} in {:.2} s wall",
        rendered.frames, view.size.0, view.size.1, rendered.wall_s
    );
    Ok(())
}

/// `tact render`.
pub fn run(args: &RenderArgs) -> anyhow::Result<()> {
    let clip = Clip {
        fps: args.fps,
        from: args.from,
        to: args.to,
        at: args.at,
    };
    render_dir(&args.run, &args.out, &args.view, &clip)
}

/// The view of `tact render` without flags.
pub fn default_view() -> ViewFlags {
    ViewFlags {
        size: (640, 480),
        camera: CameraFlags {
            camera: "task".into(),
            ..CameraFlags::default()
        },
        hide: Vec::new(),
    }
}

/// `--render-extremes` of `tact study` and `tact campaign`.
#[derive(Args, Clone, Debug, Default)]
pub struct ExtremesFlags {
    /// Render the runs that matter into DIR/renders/ and link them from the report: the closest approach
    /// of each strategy, every run that came inside the protective distance, every run that did not
    /// complete (at most --render-max runs). Each is simulated again with its log; off by default.
    #[arg(long)]
    pub render_extremes: bool,
    /// The most runs --render-extremes renders.
    #[arg(long, value_name = "N", default_value_t = 12)]
    pub render_max: usize,
}

/// A run to render and why.
struct Pick<'a> {
    record: &'a tact::study::RunRecord,
    why: Vec<String>,
}

/// The runs that matter in `records`: the closest approach per strategy, then every run inside the
/// protective distance, then every run that did not complete, each once with all its reasons.
fn pick_extremes(records: &[tact::study::RunRecord]) -> Vec<Pick<'_>> {
    let mut picks: Vec<Pick<'_>> = Vec::new();
    let mut controllers: Vec<&str> = records.iter().map(|r| r.controller.as_str()).collect();
    controllers.sort_unstable();
    controllers.dedup();
    let mut out: Vec<(usize, String)> = Vec::new();
    for c in &controllers {
        if let Some((i, r)) = records
            .iter()
            .enumerate()
            .filter(|(_, r)| r.controller == *c && r.min_head_distance_m.is_finite())
            .min_by(|a, b| a.1.min_head_distance_m.total_cmp(&b.1.min_head_distance_m))
        {
            out.push((
                i,
                format!("closest approach of {c} ({:.3} m)", r.min_head_distance_m),
            ));
        }
    }
    for (i, r) in records.iter().enumerate() {
        if r.cycles_inside_protective_distance > 0 {
            out.push((
                i,
                format!(
                    "inside the protective distance for {} cycles",
                    r.cycles_inside_protective_distance
                ),
            ));
        }
        if !r.completed {
            out.push((i, "did not complete".to_string()));
        }
    }
    for (i, why) in out {
        match picks
            .iter_mut()
            .find(|p| std::ptr::eq(p.record, &records[i]))
        {
            Some(p) => p.why.push(why),
            None => picks.push(Pick {
                record: &records[i],
                why: vec![why],
            }),
        }
    }
    picks
}

/// `--render-extremes`: simulates each run of [`pick_extremes`] again with its log into
/// `out/renders/<run>/` (metrics.json, log.csv, reference.csv), renders a still at its closest approach
/// and a clip around it, and appends a section linking them to the report `report` (a file in `out`).
pub fn render_extremes(
    study: &tact::study::Study,
    records: &[tact::study::RunRecord],
    flags: &ExtremesFlags,
    out: &Path,
    report: &Path,
    made_by: &str,
) -> anyhow::Result<()> {
    use std::fmt::Write as _;
    use tact::sim::mocap::MocapSettings;
    use tact::sim::run::RunSettings;
    use tact::study::report::{RunDescription, RunReport, write_log};

    if !flags.render_extremes {
        return Ok(());
    }
    let mut picks = pick_extremes(records);
    let left_out = picks.len().saturating_sub(flags.render_max);
    picks.truncate(flags.render_max);
    let spec = study.spec();
    let mut md = String::from("\n## Rendered runs\n\n");
    let _ = writeln!(
        md,
        "`{made_by} --render-extremes` simulated these runs again with their logs and rendered them \
         (docs/rendering.md): a still at the closest approach and a clip around it, in `renders/<run>/` \
         beside the run's metrics.json and log.csv (`tact render renders/<run> --out FILE` renders more).\n"
    );
    md.push_str("| run | why | min d [m] | completed | still | clip |\n| --- | --- | --- | --- | --- | --- |\n");
    let started = Instant::now();
    for (k, pick) in picks.iter().enumerate() {
        let r = pick.record;
        let job = study
            .jobs()
            .iter()
            .find(|j| j.index == r.job)
            .with_context(|| format!("no job {} in the study", r.job))?;
        let setup = tact::study::study::task_setup(
            &spec.robot,
            job.task,
            job.seed,
            spec.demonstrations,
            None,
            spec.rate,
        )?;
        let scene = setup.build_scene()?;
        let settings = RunSettings {
            mocap: MocapSettings {
                latency: spec.latency,
                ..MocapSettings::default()
            },
            seed: job.seed,
            ..RunSettings::default()
        };
        let mut controller = job.controller.build(&setup)?;
        let pair = tact::study::run_paired(
            &scene,
            &setup,
            controller.as_mut(),
            &job.disturbance(),
            &settings,
        )?;
        let run = pair.run();
        let again = run.run.metrics.min_head_distance_m;
        if (again - r.min_head_distance_m).abs() > 1e-9 * r.min_head_distance_m.abs().max(1.0) {
            eprintln!(
                "warning: {} ran again to min d {again} m, the study's run to {} m",
                job.describe(),
                r.min_head_distance_m
            );
        }
        let name: String = format!(
            "{:04}-{}-{}-{}-seed{}",
            r.job, r.task, r.controller, r.scenario, r.seed
        )
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect();
        let dir = out.join("renders").join(&name);
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        let barrier = job
            .controller
            .builtin_kind()
            .is_some_and(|(_, o)| o.barrier);
        let controller_name = job.controller.label();
        let report_json = RunReport::new(
            &RunDescription {
                robot: spec.robot.urdf.file(),
                dofs: setup.robot.dof_count(),
                task: job.task.name(),
                controller: controller_name,
                barrier,
                scenario_label: &job.scenario.label,
                scenario: job.scenario.scenario,
                file: job.scenario.file.as_ref(),
                seed: job.seed,
                model: None,
                latency_s: spec.latency,
                rate_hz: spec.rate,
                nominal_duration_s: setup.duration(),
            },
            run,
        );
        report_json.write(&dir.join("metrics.json"))?;
        write_log(&dir.join("log.csv"), &run.run)?;
        tact::render::write_reference(
            &dir.join("reference.csv"),
            pair.reference.result(),
            1.0 / spec.rate,
        )?;
        let log = RunLog::read(&dir)?;
        let closest = log.closest_approach_time();
        let still = dir.join("closest.png");
        render_run(
            &log,
            &still,
            RenderSettings::for_run(&log),
            &Clip::default(),
            &mut |_, _| {},
        )
        .with_context(|| format!("rendering {}", dir.display()))?;
        let clip = dir.join("clip.gif");
        let mut small = RenderSettings::for_run(&log);
        (small.width, small.height) = (400, 300);
        let around = Clip {
            fps: 10.0,
            from: Some(closest - 1.5),
            to: Some(closest + 1.5),
            at: None,
        };
        render_run(&log, &clip, small, &around, &mut |_, _| {})
            .with_context(|| format!("rendering {}", dir.display()))?;
        let _ = writeln!(
            md,
            "| {} | {} | {:.3} | {} | [closest.png](renders/{name}/closest.png) | [clip.gif](renders/{name}/clip.gif) |",
            tact::study::record::describe_key(&(
                r.task.clone(),
                r.controller.clone(),
                r.scenario.clone(),
                r.seed,
                r.variation
            )),
            pick.why.join("; "),
            r.min_head_distance_m,
            if r.completed { "yes" } else { "no" },
        );
        println!("  rendered {} of {}: {}", k + 1, picks.len(), dir.display());
    }
    if picks.is_empty() {
        md.push_str("| (none: no run came near, entered the protective distance or failed to complete) | | | | | |\n");
    }
    if left_out > 0 {
        let _ = writeln!(
            md,
            "\n{left_out} more runs matter by these rules; `--render-max` renders more."
        );
    }
    let mut text =
        std::fs::read_to_string(report).with_context(|| format!("reading {}", report.display()))?;
    text.push_str(&md);
    std::fs::write(report, text).with_context(|| format!("writing {}", report.display()))?;
    println!(
        "  rendered {} runs in {:.1} s -> {}",
        picks.len(),
        started.elapsed().as_secs_f64(),
        report.display()
    );
    Ok(())
}

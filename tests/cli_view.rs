//! `tact simulate --view` in MuJoCo's interactive viewer, under a virtual display (Xvfb, from
//! `scripts/ensure-render --view`, which the Makefile's `test` target runs): the window opens, the run
//! plays in real time at 30 fps and the window closes at the end (`--view-close`). Without a display the
//! error is tests/cli_render.rs's `view_says_there_is_no_display_before_simulating`.
use std::process::Command;

mod common;
use common::text;

#[test]
fn view_plays_the_run_in_mujocos_viewer_under_xvfb() {
    let dir = common::out_dir("cli_view", "tray");
    let o = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1280x800x24"])
        .arg(env!("CARGO_BIN_EXE_tact"))
        .args([
            "simulate",
            "--task",
            "tray",
            "--controller",
            "superposition",
            "--scenario",
            "early-inattentive",
            "--view",
            "--view-close",
            "--out",
            dir.to_str().unwrap(),
        ])
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .expect("xvfb-run (scripts/ensure-render --view installs it)");
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap();
    let shown: usize = t
        .lines()
        .find_map(|l| l.strip_prefix("tact simulate: "))
        .and_then(|l| l.strip_suffix(" frames shown in MuJoCo's viewer"))
        .unwrap_or_else(|| panic!("no count of frames shown: {t}"))
        .parse()
        .unwrap();
    // Every frame of the whole run at the clip's default 30 fps: the window stayed open throughout.
    let log = tact::render::RunLog::read(&dir).unwrap();
    let expected = tact::render::Clip::default()
        .frame_times(&log)
        .unwrap()
        .len();
    assert!(expected > 100, "{expected}");
    assert_eq!(shown, expected, "{m}");
}

/// What a person sees: the window, grabbed from the virtual display (ffmpeg's x11grab) once the
/// playback holds the run's last cycle, shows the robot's scene from the task's camera, with the head
/// where the last logged head position projects.
#[test]
fn view_shows_the_head_where_it_projects() {
    const W: usize = 1280;
    const H: usize = 720;
    let dir = common::out_dir("cli_view", "grab");
    std::fs::create_dir_all(&dir).unwrap();
    let info = dir.join("display.txt");
    // The window fills the screen (mujoco-rs opens 1280 × 720 at the origin, and there is no window
    // manager to move it). The run is held on its last cycle until the test ends it.
    let script = format!(
        "\"$0\" simulate --task tray --controller superposition --scenario early-inattentive \
         --view --out '{out}' >'{out}/stdout.txt' 2>&1 & echo \"$! $DISPLAY $XAUTHORITY\" >'{info}.tmp'; \
         mv '{info}.tmp' '{info}'; wait",
        out = dir.display(),
        info = info.display()
    );
    let mut session = Command::new("xvfb-run")
        .args([
            "-a",
            "-s",
            &format!("-screen 0 {W}x{H}x24"),
            "sh",
            "-c",
            &script,
        ])
        .arg(env!("CARGO_BIN_EXE_tact"))
        .env_remove("WAYLAND_DISPLAY")
        .spawn()
        .expect("xvfb-run (scripts/ensure-render --view installs it)");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(120);
    let wait = || std::thread::sleep(std::time::Duration::from_millis(500));
    let fields = loop {
        if let Ok(s) = std::fs::read_to_string(&info) {
            break s.split_whitespace().map(String::from).collect::<Vec<_>>();
        }
        assert!(
            std::time::Instant::now() < deadline,
            "the session never started"
        );
        wait();
    };
    let [pid, display, xauthority] = &fields[..] else {
        panic!("display.txt: {fields:?}")
    };
    let grab = || {
        let o = Command::new("ffmpeg")
            .args(["-loglevel", "error", "-f", "x11grab", "-video_size"])
            .arg(format!("{W}x{H}"))
            .args([
                "-i",
                display,
                "-frames:v",
                "1",
                "-f",
                "rawvideo",
                "-pix_fmt",
                "rgb24",
                "-",
            ])
            .env("XAUTHORITY", xauthority)
            .output()
            .expect("ffmpeg (scripts/ensure-render installs it)");
        assert!(o.status.success(), "{}", text(&o));
        assert_eq!(o.stdout.len(), W * H * 3);
        o.stdout
    };
    // The window shows the scene once its first frame is drawn (before that it is black, then blank: no
    // contrast). Playing, every frame differs (the heads-up line carries t); held on the last cycle,
    // grabs 0.5 s apart are equal. Held is accepted only once the playback's length (the run's
    // simulated time, played in real time) has passed since the scene first showed.
    let contrast = |f: &[u8]| {
        let mean = f.iter().map(|&v| v as f64).sum::<f64>() / f.len() as f64;
        (f.iter().map(|&v| (v as f64 - mean).powi(2)).sum::<f64>() / f.len() as f64).sqrt()
    };
    let mut last = grab();
    let mut shown_since: Option<std::time::Instant> = None;
    let frame = loop {
        wait();
        let now = grab();
        if contrast(&now) > 20.0 {
            let since = *shown_since.get_or_insert_with(std::time::Instant::now);
            let played = tact::render::RunLog::read(&dir)
                .ok()
                .and_then(|log| Some(log.samples.last()?.t - log.samples.first()?.t));
            if now == last && played.is_some_and(|p| since.elapsed().as_secs_f64() >= p) {
                break now;
            }
        }
        assert!(
            std::time::Instant::now() < deadline,
            "the view never held its last cycle"
        );
        last = now;
    };
    let _ = Command::new("kill").arg(pid).status();
    let _ = session.wait();

    let log = tact::render::RunLog::read(&dir).unwrap();
    let last = log.samples.len() - 1;
    let mut sample = log.samples[last].clone();
    // The same cycle offscreen (tact render's renderer, at the window's size and the task's camera),
    // with the head, and with the head taken far away.
    let mut settings = tact::render::RenderSettings::for_run(&log);
    (settings.width, settings.height) = (W, H);
    let camera = settings.camera;
    let mut offscreen = tact::render::FrameRenderer::new(&log, settings).unwrap();
    let fovy = offscreen.fovy();
    let with_head = offscreen
        .render_sample(&log, last, &sample)
        .unwrap()
        .to_vec();
    let head = sample.head;
    sample.head = [-40.0, 0.0, -40.0];
    let without_head = offscreen
        .render_sample(&log, last, &sample)
        .unwrap()
        .to_vec();

    let [cx, cy] = camera
        .project(head, W, H, fovy)
        .expect("the head is in front of the camera");
    let (pos, _, _, _) = camera.frame();
    let depth = (0..3)
        .map(|i| (head[i] - pos[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    let radius_px = 0.5 * H as f64 / (0.5 * fovy.to_radians()).tan() * 0.1 / depth;
    assert!(
        (radius_px..W as f64 - radius_px).contains(&cx)
            && (radius_px..H as f64 - radius_px).contains(&cy),
        "the head projects to ({cx:.0}, {cy:.0}), radius {radius_px:.0} px: not inside the window"
    );
    // Mean absolute difference per channel over the pixels `keep` selects.
    let mean_diff = |a: &[u8], b: &[u8], keep: &dyn Fn(f64, f64) -> bool| {
        let (mut sum, mut n) = (0.0, 0usize);
        for (i, (pa, pb)) in a.chunks(3).zip(b.chunks(3)).enumerate() {
            let (x, y) = ((i % W) as f64 + 0.5, (i / W) as f64 + 0.5);
            if keep(x, y) {
                sum += pa
                    .iter()
                    .zip(pb)
                    .map(|(u, v)| (*u as f64 - *v as f64).abs())
                    .sum::<f64>();
                n += 3;
            }
        }
        sum / n as f64
    };
    let in_head = |x: f64, y: f64| (x - cx).hypot(y - cy) < 0.6 * radius_px;
    let seen = mean_diff(&frame, &with_head, &in_head);
    let head_shows = mean_diff(&with_head, &without_head, &in_head);
    println!(
        "head at ({cx:.0}, {cy:.0}), radius {radius_px:.0} px: window vs offscreen {seen:.1}, \
         offscreen with vs without the head {head_shows:.1} (mean |difference| per channel)"
    );
    // The head changes its disc by far more than the window differs from the offscreen image there.
    assert!(
        head_shows > 20.0,
        "the head hardly shows offscreen: {head_shows:.1}"
    );
    assert!(
        seen < 0.25 * head_shows,
        "the window's head disc differs from the offscreen head by {seen:.1} (the head itself by {head_shows:.1})"
    );
    // The whole scene, outside MuJoCo's help overlay (top left) and the heads-up lines, as offscreen.
    let scene = |x: f64, y: f64| y > 60.0 && !(x < 400.0 && y < 430.0);
    let whole = mean_diff(&frame, &with_head, &scene);
    let blank = vec![0u8; frame.len()];
    let contrast = mean_diff(&with_head, &blank, &scene);
    println!("scene: window vs offscreen {whole:.1}, offscreen vs black {contrast:.1}");
    assert!(
        whole < 0.1 * contrast,
        "the window differs from the offscreen image by {whole:.1} per channel (the image from black by {contrast:.1})"
    );
}

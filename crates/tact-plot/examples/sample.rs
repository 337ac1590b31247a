//! Writes a sample chart to the folder given (default: the current one): `sample.svg`, `sample.png`.
use tact_plot::{Bar, GroupedBars, Panel};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| ".".into()));
    let b = |m: f64| {
        Some(Bar {
            mean: m,
            min: 0.8 * m,
            max: 1.1 * m,
        })
    };
    let chart = GroupedBars {
        title: "max deviation from the undisturbed path".into(),
        y_label: "max deviation [m]".into(),
        x_label: "scenario".into(),
        series: vec![
            "superposition".into(),
            "qp-strict".into(),
            "qp-strict+barrier".into(),
        ],
        panels: vec![
            Panel {
                title: "tray".into(),
                groups: [
                    "none",
                    "early-attentive",
                    "early-inattentive",
                    "late-attentive",
                    "late-inattentive",
                    "walk-through",
                    "tracking-dropout",
                ]
                .map(String::from)
                .to_vec(),
                values: (0..7)
                    .map(|g| vec![b(0.01 * g as f64), b(0.008 * g as f64), None])
                    .collect(),
            },
            Panel {
                title: "ironing".into(),
                groups: [
                    "none",
                    "early-inattentive",
                    "push-parallel",
                    "push-vertical",
                ]
                .map(String::from)
                .to_vec(),
                values: (0..4)
                    .map(|g| vec![b(0.01 * g as f64), b(0.02), b(0.005)])
                    .collect(),
            },
        ],
    };
    chart.write_svg(&dir.join("sample.svg"))?;
    chart.write_png(&dir.join("sample.png"))?;
    Ok(())
}

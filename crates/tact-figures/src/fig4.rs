//! Fig. 4: the tray. From left to right the demonstrations, the covariance Σ̂(t) = Σ h_i Σ_i extracted
//! from the residuals of the regression, the stiffness K̂(t) = Σ h_i K_i^P computed from it, and the
//! stochastic reproductions on the simulated WAM (mode (a), attractors drawn from N(μ_i, Σ_i), claim 1's
//! draws). Two views: from above (y across, x forward) and from the front (y across, z up). Claim 2: the
//! stiffness is low in transport and high near the end.
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use tact_skill::Task;

use crate::Result;
use crate::draw::{self, Figure};
use crate::measure::{self, SpreadNumbers, TrayStiffness};
use crate::sim::Lab;
use crate::task::{EllipseScale, PAPER_MODE, TaskRuns, View};

/// File stem.
pub const NAME: &str = "fig4-tray";

/// The tray's data, shared with Fig. 3.
pub struct TrayData {
    pub runs: TaskRuns,
    pub spread: SpreadNumbers,
    pub stiffness: TrayStiffness,
}

impl TrayData {
    /// Runs the tray on the WAM and measures claims 1 and 2 as `tests/claims.rs` does.
    pub fn compute(lab: &Lab) -> Result<Self> {
        let runs = TaskRuns::compute(lab, Task::Tray, NAME)?;
        let steps = (runs.duration / 0.001) as usize;
        let demo_paths: Vec<_> = runs
            .demos
            .iter()
            .map(|d| measure::resample(d, steps))
            .collect();
        let paths: Vec<_> = runs
            .stochastic
            .iter()
            .map(|r| r.tool_path.clone())
            .collect();
        let spread = SpreadNumbers {
            controller: PAPER_MODE.name().to_string(),
            reference: runs.reference_numbers(),
            reproductions: paths.len(),
            demos_mid_m: measure::spread(&demo_paths, steps, 0.35, 0.6),
            demos_end_m: measure::spread(&demo_paths, steps, 0.9, 1.0),
            reproductions_mid_m: measure::spread(&paths, steps, 0.35, 0.6),
            reproductions_end_m: measure::spread(&paths, steps, 0.9, 1.0),
        };
        let d = runs.duration;
        let stiffness = TrayStiffness {
            softest_mid: measure::softest(&runs.skill, 0.45 * d).0,
            softest_end: measure::softest(&runs.skill, 0.95 * d).0,
        };
        Ok(Self {
            runs,
            spread,
            stiffness,
        })
    }
}

/// Writes `fig4-tray.svg` and `.png`.
pub fn write(dir: &Path, data: &TrayData) -> Result<Vec<PathBuf>> {
    draw::write_figure(data, dir, NAME)
}

const PANEL: (u32, u32) = (470, 300);
const VIEWS: [View; 2] = [
    View {
        name: "from above",
        h: 1,
        v: 0,
    },
    View {
        name: "from the front",
        h: 1,
        v: 2,
    },
];
const SCALE: EllipseScale = EllipseScale {
    count: 10,
    // 5 cm of semi-axis at the WAM's κ_max.
    stiffness: 0.05 / tact_control::sizing::WAM.stiffness_max,
};

impl Figure for TrayData {
    fn size(&self) -> (u32, u32) {
        (4 * PANEL.0, 2 * PANEL.1 + 58)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> draw::DrawResult {
        let s = &self.stiffness;
        let subtitle = format!(
            "7 synthetic demonstrations, 6 states; the WAM in MuJoCo at 1 kHz, mode (a). Softest stiffness {:.0} s⁻² at 45 % of the movement, {:.0} s⁻² at 95 % (claim 2)",
            s.softest_mid, s.softest_end
        );
        let body = draw::title(
            root,
            "Fig. 4: tray, from the robot's left to a table at its right",
            Some(&subtitle),
        )?;
        let panels = body.split_evenly((2, 4));
        let r = &self.runs;
        for (row, view) in VIEWS.iter().enumerate() {
            let range = r.view_range(*view, PANEL, &[], SCALE);
            let p = |k: usize| &panels[row * 4 + k];
            r.demos_panel(
                p(0),
                &format!("demonstrations, {}", view.name),
                *view,
                range.clone(),
            )?;
            r.sigma_panel(
                p(1),
                &format!("covariance Σ(t), {}", view.name),
                *view,
                range.clone(),
                SCALE,
            )?;
            r.stiffness_panel(
                p(2),
                &format!("stiffness K(t), {}", view.name),
                *view,
                range.clone(),
                SCALE,
            )?;
            r.reproductions_panel(
                p(3),
                &format!("stochastic reproductions, {}", view.name),
                *view,
                range,
            )?;
        }
        Ok(())
    }
}

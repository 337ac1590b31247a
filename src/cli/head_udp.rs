//! `--head-udp PORT`: the head from a motion-capture bridge's UDP datagrams (docs/head-source.md)
//! instead of the scenario's, for `tact simulate` (and a robot's run).
use std::net::{IpAddr, SocketAddr};
use std::time::Instant;

use anyhow::Context;
use clap::Args;
use tact::control::Controller;
use tact::risk::source::{DatagramError, UdpCounters};
use tact::risk::{UdpHeadSource, UdpSettings};
use tact::sim::run::{HeadInput, RunSettings, TaskSetup, run_in_scene_with};
use tact::sim::scene::Scene;
use tact::study::{Disturbance, Paired, Reference, Timed};

/// The network head source's flags.
#[derive(Args, Debug, Clone, Default)]
pub struct HeadUdpFlags {
    /// Take the head from UDP datagrams on PORT (the 72-byte layout of docs/head-source.md) instead of
    /// the scenario's head, in real time; the scenario's pushes still apply.
    #[arg(long, value_name = "PORT")]
    pub head_udp: Option<u16>,
    /// With --head-udp: listen on this address instead of 127.0.0.1 (then name the senders with
    /// --head-udp-sender).
    #[arg(long, value_name = "IP", requires = "head_udp")]
    pub head_udp_bind: Option<IpAddr>,
    /// With --head-udp: a sender let in, IP (any port) or IP:PORT; repeatable. Default 127.0.0.1.
    #[arg(long, value_name = "IP[:PORT]", requires = "head_udp", value_parser = parse_sender)]
    pub head_udp_sender: Vec<SocketAddr>,
}

fn parse_sender(text: &str) -> Result<SocketAddr, String> {
    text.parse::<SocketAddr>()
        .or_else(|_| text.parse::<IpAddr>().map(|ip| SocketAddr::new(ip, 0)))
        .map_err(|_| format!("`{text}` is neither an IP address nor IP:PORT"))
}

impl HeadUdpFlags {
    /// The source's settings, if --head-udp was given.
    pub fn settings(&self) -> Option<UdpSettings> {
        let port = self.head_udp?;
        let mut settings = UdpSettings::loopback(port);
        if let Some(ip) = self.head_udp_bind {
            settings.bind = SocketAddr::new(ip, port);
        }
        if !self.head_udp_sender.is_empty() {
            settings.senders = self.head_udp_sender.clone();
        }
        Some(settings)
    }
}

/// The counters as one line.
pub fn describe(c: &UdpCounters) -> String {
    let refused: Vec<String> = c
        .refused
        .iter()
        .zip(DatagramError::CLASSES)
        .filter(|(n, _)| **n > 0)
        .map(|(n, class)| format!("{n} {class}"))
        .collect();
    format!(
        "{} datagrams: {} valid ({} handed on, {} not newer), {} from senders not let in, refused: {}",
        c.received,
        c.valid,
        c.published,
        c.not_newer,
        c.foreign,
        if refused.is_empty() {
            "none".to_string()
        } else {
            refused.join(", ")
        }
    )
}

/// The undisturbed reference (as `run_paired` runs it), then the run with the head from the network,
/// paced to the wall clock, the disturbance's pushes applied.
pub fn run_paired_live(
    scene: &Scene,
    setup: &TaskSetup,
    controller: &mut dyn Controller,
    disturbance: &Disturbance,
    settings: &RunSettings,
    udp: UdpSettings,
) -> anyhow::Result<(Paired, UdpCounters)> {
    let reference = Reference::run(scene, setup, controller, settings)?;
    let plan = reference.plan(setup, disturbance);
    let senders = udp.senders.clone();
    let mut source = UdpHeadSource::start(udp)?;
    let local = source.local_addr();
    eprintln!(
        "tact simulate: the head from UDP datagrams on {local} (senders let in: {}), in real time",
        senders
            .iter()
            .map(|s| if s.port() == 0 {
                s.ip().to_string()
            } else {
                s.to_string()
            })
            .collect::<Vec<_>>()
            .join(", ")
    );
    source.set_epoch_now();
    let started = Instant::now();
    let run = run_in_scene_with(
        scene,
        setup,
        controller,
        &plan,
        reference.0.run.as_reference(),
        settings,
        HeadInput::Live(&mut source),
    )
    .context("the run with the head from the network")?;
    let wall_s = started.elapsed().as_secs_f64();
    let counters = source.counters();
    Ok((
        Paired {
            reference,
            disturbed: Some(Timed { run, wall_s }),
        },
        counters,
    ))
}

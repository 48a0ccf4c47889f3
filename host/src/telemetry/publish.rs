//! Live streams on iceoryx2 shared memory: the publishers of a run (or a replay) and the
//! subscribers of `sionne listen` and the tests.
//!
//! Services (`P` is the prefix, default `sionne`):
//!
//! | service | payload | type name |
//! |---|---|---|
//! | `P/pylon/pressure` | [`PressureMsg`] | `sionne::PressureSample` |
//! | `P/pylon/velocity` | [`VelocityMsg`] | `sionne::VelocitySample` |
//! | `P/pylon/face_load` | [`FaceLoadSample`] | `sionne::FaceLoadSample` |
//! | `P/run/status` | [`StatusMsg`] | `sionne::RunStatus` |
//! | `P/particles` | `[ParticleMsg]` + [`ParticleHeader`] | `sionne::ParticleRecord` |
//!
//! Every service uses safe overflow (a full subscriber queue drops its oldest sample; the
//! publisher never blocks or fails on a slow, absent or dead subscriber) and a history of
//! one sample for late subscribers. Publishers and subscribers open the services with the
//! same settings (the `Settings` here), so either side may come first. Creating a node removes the
//! resources of dead nodes (a crashed run or listener), and the configuration is built
//! here rather than read from a file, with iceoryx2's log level set to errors only (set
//! `IOX2_LOG_LEVEL` to override), so that no process warns about a missing config file.

use super::payload::{ParticleHeader, ParticleMsg, PressureMsg, StatusMsg, VelocityMsg};
use super::FaceLoadSample;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use iceoryx2::service::port_factory::PortFactory as _;
use sionne_kernel::{ParticleRecord, PressureSample, RunStatus, VelocitySample};
use std::fmt::Debug;
use std::time::Duration;

type Ipc = ipc::Service;

/// Queue and history sizes of one service.
#[derive(Clone, Copy, Debug)]
struct Settings {
    /// Samples a subscriber can queue before the oldest is dropped.
    buffer: usize,
    /// Samples a late subscriber receives on connecting.
    history: usize,
}

/// Samples (pressure, velocity, status) are small: a deep queue lets a subscriber that
/// polls ten times a second keep every sample of a fast run.
const SMALL: Settings = Settings {
    buffer: 1024,
    history: 1,
};
/// Particle frames can be megabytes: a short queue.
const FRAMES: Settings = Settings {
    buffer: 2,
    history: 1,
};
const MAX_SUBSCRIBERS: usize = 8;
const MAX_PUBLISHERS: usize = 2;
const MAX_NODES: usize = 16;

/// The five service names for a prefix.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ServiceNames {
    /// `P/pylon/pressure`.
    pub pressure: String,
    /// `P/pylon/velocity`.
    pub velocity: String,
    /// `P/pylon/face_load`.
    pub face_load: String,
    /// `P/run/status`.
    pub status: String,
    /// `P/particles`.
    pub particles: String,
}

impl ServiceNames {
    /// The names under `prefix`.
    pub fn new(prefix: &str) -> ServiceNames {
        ServiceNames {
            pressure: format!("{prefix}/pylon/pressure"),
            velocity: format!("{prefix}/pylon/velocity"),
            face_load: format!("{prefix}/pylon/face_load"),
            status: format!("{prefix}/run/status"),
            particles: format!("{prefix}/particles"),
        }
    }
}

/// iceoryx2's configuration for sionne (the defaults, shipped in code) and a quiet log.
fn config() -> Config {
    set_log_level_from_env_or(LogLevel::Error);
    let mut c = Config::default();
    c.global.node.cleanup_dead_nodes_on_creation = true;
    c
}

/// A node for this process; its creation removes the stale resources of dead nodes.
fn node() -> Result<Node<Ipc>, String> {
    let node = NodeBuilder::new()
        .config(&config())
        // sionne handles Ctrl-C itself (the recorder must finish its file).
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Ipc>()
        .map_err(|e| format!("iceoryx2: cannot create a node: {e:?}"))?;
    let _ = node.try_cleanup_dead_nodes();
    Ok(node)
}

fn service_name(name: &str) -> Result<ServiceName, String> {
    ServiceName::new(name).map_err(|e| format!("iceoryx2 service {name:?}: invalid name ({e:?})"))
}

fn open<T: Debug + ZeroCopySend>(
    node: &Node<Ipc>,
    name: &str,
    s: Settings,
) -> Result<PortFactory<Ipc, T, ()>, String> {
    node.service_builder(&service_name(name)?)
        .publish_subscribe::<T>()
        .enable_safe_overflow(true)
        .subscriber_max_buffer_size(s.buffer)
        .history_size(s.history)
        .max_subscribers(MAX_SUBSCRIBERS)
        .max_publishers(MAX_PUBLISHERS)
        .max_nodes(MAX_NODES)
        .open_or_create()
        .map_err(|e| format!("iceoryx2 service {name}: {e:?}"))
}

fn open_frames(
    node: &Node<Ipc>,
    name: &str,
) -> Result<PortFactory<Ipc, [ParticleMsg], ParticleHeader>, String> {
    node.service_builder(&service_name(name)?)
        .publish_subscribe::<[ParticleMsg]>()
        .user_header::<ParticleHeader>()
        .enable_safe_overflow(true)
        .subscriber_max_buffer_size(FRAMES.buffer)
        .history_size(FRAMES.history)
        .max_subscribers(MAX_SUBSCRIBERS)
        .max_publishers(MAX_PUBLISHERS)
        .max_nodes(MAX_NODES)
        .open_or_create()
        .map_err(|e| format!("iceoryx2 service {name}: {e:?}"))
}

/// The publishers of one run or replay.
pub struct Publishers {
    names: ServiceNames,
    // The services, for their subscriber counts.
    pressure_service: PortFactory<Ipc, PressureMsg, ()>,
    velocity_service: PortFactory<Ipc, VelocityMsg, ()>,
    face_load_service: PortFactory<Ipc, FaceLoadSample, ()>,
    status_service: PortFactory<Ipc, StatusMsg, ()>,
    pressure: Publisher<Ipc, PressureMsg, ()>,
    velocity: Publisher<Ipc, VelocityMsg, ()>,
    face_load: Publisher<Ipc, FaceLoadSample, ()>,
    status: Publisher<Ipc, StatusMsg, ()>,
    frames: PortFactory<Ipc, [ParticleMsg], ParticleHeader>,
    /// Created at the first frame, sized for it (frames can grow: power-of-two reallocation).
    particles: Option<Publisher<Ipc, [ParticleMsg], ParticleHeader>>,
    // Dropped last: the ports above belong to it.
    _node: Node<Ipc>,
}

fn publisher<T: Debug + ZeroCopySend>(
    f: &PortFactory<Ipc, T, ()>,
    name: &str,
) -> Result<Publisher<Ipc, T, ()>, String> {
    f.publisher_builder()
        .create()
        .map_err(|e| format!("iceoryx2 service {name}: cannot create a publisher: {e:?}"))
}

fn sent<E: Debug>(name: &str, r: Result<usize, E>) -> Result<(), String> {
    r.map(|_| ())
        .map_err(|e| format!("iceoryx2 service {name}: send failed: {e:?}"))
}

impl Publishers {
    /// Open (or create) the services under `prefix` and a publisher on each.
    pub fn open(prefix: &str) -> Result<Publishers, String> {
        let names = ServiceNames::new(prefix);
        let node = node()?;
        let pressure_service = open(&node, &names.pressure, SMALL)?;
        let velocity_service = open(&node, &names.velocity, SMALL)?;
        let face_load_service = open(&node, &names.face_load, SMALL)?;
        let status_service = open(&node, &names.status, SMALL)?;
        let pressure = publisher(&pressure_service, &names.pressure)?;
        let velocity = publisher(&velocity_service, &names.velocity)?;
        let face_load = publisher(&face_load_service, &names.face_load)?;
        let status = publisher(&status_service, &names.status)?;
        let frames = open_frames(&node, &names.particles)?;
        Ok(Publishers {
            names,
            pressure_service,
            velocity_service,
            face_load_service,
            status_service,
            pressure,
            velocity,
            face_load,
            status,
            frames,
            particles: None,
            _node: node,
        })
    }

    /// Subscribers connected now: the most on any one service (the sample services and the
    /// particle frames).
    pub fn subscribers(&self) -> usize {
        [
            self.pressure_service
                .dynamic_config()
                .number_of_subscribers(),
            self.velocity_service
                .dynamic_config()
                .number_of_subscribers(),
            self.face_load_service
                .dynamic_config()
                .number_of_subscribers(),
            self.status_service.dynamic_config().number_of_subscribers(),
            self.frames.dynamic_config().number_of_subscribers(),
        ]
        .into_iter()
        .max()
        .unwrap_or(0)
    }

    /// Publish a pressure sample.
    pub fn pressure(&mut self, s: &PressureSample) -> Result<(), String> {
        sent(
            &self.names.pressure,
            self.pressure.send_copy(PressureMsg::from(s)),
        )
    }

    /// Publish a velocity sample.
    pub fn velocity(&mut self, s: &VelocitySample) -> Result<(), String> {
        sent(
            &self.names.velocity,
            self.velocity.send_copy(VelocityMsg::from(s)),
        )
    }

    /// Publish a face-load sample.
    pub fn face_load(&mut self, s: &FaceLoadSample) -> Result<(), String> {
        sent(&self.names.face_load, self.face_load.send_copy(*s))
    }

    /// Publish a run status.
    pub fn status(&mut self, s: &RunStatus) -> Result<(), String> {
        sent(
            &self.names.status,
            self.status.send_copy(StatusMsg::from(s)),
        )
    }

    /// Publish a particle frame (written straight into shared memory).
    pub fn particles(
        &mut self,
        time_s: f64,
        step: u64,
        p: &[ParticleRecord],
    ) -> Result<(), String> {
        let name = &self.names.particles;
        if self.particles.is_none() {
            let pb = self
                .frames
                .publisher_builder()
                .initial_max_slice_len(p.len().max(1))
                .allocation_strategy(AllocationStrategy::PowerOfTwo)
                .create()
                .map_err(|e| {
                    format!("iceoryx2 service {name}: cannot create a publisher: {e:?}")
                })?;
            self.particles = Some(pb);
        }
        let Some(publisher) = self.particles.as_ref() else {
            return Ok(());
        };
        let mut sample = publisher
            .loan_slice_uninit(p.len())
            .map_err(|e| format!("iceoryx2 service {name}: cannot loan a frame: {e:?}"))?;
        *sample.user_header_mut() = ParticleHeader { time_s, step };
        let sample = sample.write_from_fn(|i| ParticleMsg::from(&p[i]));
        sent(name, sample.send())
    }
}

/// One received sample of any stream.
#[derive(Clone, Debug, PartialEq)]
pub enum Received {
    /// From `P/pylon/pressure`.
    Pressure(PressureSample),
    /// From `P/pylon/velocity`.
    Velocity(VelocitySample),
    /// From `P/pylon/face_load` (boxed: the sample is 800 bytes, the others at most 280).
    FaceLoad(Box<FaceLoadSample>),
    /// From `P/run/status`.
    Status(RunStatus),
    /// From `P/particles`: time (s), step and the particles.
    Particles(f64, u64, Vec<ParticleRecord>),
}

/// Subscribers on every stream of a prefix (listener, tests, latency measurement).
pub struct Subscribers {
    pressure: Subscriber<Ipc, PressureMsg, ()>,
    velocity: Subscriber<Ipc, VelocityMsg, ()>,
    face_load: Subscriber<Ipc, FaceLoadSample, ()>,
    status: Subscriber<Ipc, StatusMsg, ()>,
    particles: Option<Subscriber<Ipc, [ParticleMsg], ParticleHeader>>,
    node: Node<Ipc>,
}

fn subscriber<T: Debug + ZeroCopySend>(
    f: &PortFactory<Ipc, T, ()>,
    name: &str,
) -> Result<Subscriber<Ipc, T, ()>, String> {
    f.subscriber_builder()
        .buffer_size(SMALL.buffer)
        .create()
        .map_err(|e| format!("iceoryx2 service {name}: cannot create a subscriber: {e:?}"))
}

fn received<E: Debug>(name: &str, e: E) -> String {
    format!("iceoryx2 service {name}: receive failed: {e:?}")
}

impl Subscribers {
    /// Open (or create, so that a publisher may come later) the services under `prefix`;
    /// `particles`: subscribe to particle frames too.
    pub fn open(prefix: &str, particles: bool) -> Result<Subscribers, String> {
        let names = ServiceNames::new(prefix);
        let node = node()?;
        let pressure = subscriber(&open(&node, &names.pressure, SMALL)?, &names.pressure)?;
        let velocity = subscriber(&open(&node, &names.velocity, SMALL)?, &names.velocity)?;
        let face_load = subscriber(&open(&node, &names.face_load, SMALL)?, &names.face_load)?;
        let status = subscriber(&open(&node, &names.status, SMALL)?, &names.status)?;
        let particles = if particles {
            let f = open_frames(&node, &names.particles)?;
            Some(
                f.subscriber_builder()
                    .buffer_size(FRAMES.buffer)
                    .create()
                    .map_err(|e| {
                        format!(
                            "iceoryx2 service {}: cannot create a subscriber: {e:?}",
                            names.particles
                        )
                    })?,
            )
        } else {
            None
        };
        Ok(Subscribers {
            pressure,
            velocity,
            face_load,
            status,
            particles,
            node,
        })
    }

    /// Everything queued now, stream by stream (pressure, velocity, face load, status,
    /// particles; each stream in publishing order).
    pub fn drain(&self) -> Result<Vec<Received>, String> {
        let mut out = Vec::new();
        while let Some(s) = self
            .pressure
            .receive()
            .map_err(|e| received("pressure", e))?
        {
            out.push(Received::Pressure(PressureSample::from(s.payload())));
        }
        while let Some(s) = self
            .velocity
            .receive()
            .map_err(|e| received("velocity", e))?
        {
            out.push(Received::Velocity(VelocitySample::from(s.payload())));
        }
        while let Some(s) = self
            .face_load
            .receive()
            .map_err(|e| received("face load", e))?
        {
            out.push(Received::FaceLoad(Box::new(*s.payload())));
        }
        while let Some(s) = self.status.receive().map_err(|e| received("status", e))? {
            out.push(Received::Status(RunStatus::from(s.payload())));
        }
        if let Some(sub) = &self.particles {
            while let Some(s) = sub.receive().map_err(|e| received("particles", e))? {
                let h = *s.user_header();
                let p = s.payload().iter().map(ParticleRecord::from).collect();
                out.push(Received::Particles(h.time_s, h.step, p));
            }
        }
        Ok(out)
    }

    /// The next pressure sample, if one is queued (latency measurement).
    pub fn try_pressure(&self) -> Result<Option<PressureSample>, String> {
        Ok(self
            .pressure
            .receive()
            .map_err(|e| received("pressure", e))?
            .map(|s| PressureSample::from(s.payload())))
    }

    /// Sleep for `d` (a node-aware sleep).
    pub fn sleep(&self, d: Duration) {
        let _ = self.node.wait(d);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_follow_the_prefix() {
        let n = ServiceNames::new("x/y");
        assert_eq!(n.pressure, "x/y/pylon/pressure");
        assert_eq!(n.velocity, "x/y/pylon/velocity");
        assert_eq!(n.face_load, "x/y/pylon/face_load");
        assert_eq!(n.status, "x/y/run/status");
        assert_eq!(n.particles, "x/y/particles");
    }
}

#[cfg(test)]
mod live_tests {
    use super::*;

    fn frame() -> Vec<ParticleRecord> {
        vec![
            ParticleRecord {
                position_m: [0.0; 3],
                radius_m: 1.0,
                velocity_mps: [0.0; 3],
                id: 0,
            };
            441
        ]
    }

    #[test]
    fn samples_sent_before_the_publisher_left_are_kept_once_connected() {
        let prefix = format!("sionne-unit-{}", std::process::id());
        let subs = Subscribers::open(&prefix, true).expect("subscribe");
        let mut live = Publishers::open(&prefix).expect("publish");
        for k in 0..5u64 {
            let s = PressureSample {
                step: k,
                ..PressureSample::ZERO
            };
            live.pressure(&s).expect("send");
        }
        live.particles(0.0, 0, &frame()).expect("frame");
        let got = subs.drain().expect("drain");
        assert_eq!(got.len(), 6, "{got:?}");
        // Connected now (the subscriber maps a publisher's memory when it polls): what is
        // sent next survives the publisher. Hence `Telemetry::finish` lingers.
        live.particles(0.0, 1, &frame()).expect("frame");
        live.status(&RunStatus::ZERO).expect("status");
        drop(live);
        let got = subs.drain().expect("drain");
        assert_eq!(got.len(), 2, "{got:?}");
        assert!(matches!(&got[1], Received::Particles(_, 1, p) if p.len() == 441));
    }
}

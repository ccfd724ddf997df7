//! The generic part of every stage node: load the stage's config section (paper defaults where
//! the file is silent), create the r2r node (rcl applies `--ros-args` remaps, `__ns` and
//! `__node`), expose every config key as a ROS parameter with command-line overrides applied,
//! publish the node's [`crate::diagnostics`] on `/diagnostics`, and stop cleanly on
//! SIGINT/SIGTERM. A stage node is then only its topics and its loop.
use crate::diagnostics::{self, Monitor};
use crate::lifecycle::{Lifecycle, State as LifecycleState};
use crate::local;
use crate::params::services::{ParamServices, Parameters};
use crate::params::{self, ParamError};
use arlight_core::config::{ConfigError, ConfigFile};
use r2r::diagnostic_msgs::msg::DiagnosticArray;
use r2r::ParameterValue;
use serde::{de::DeserializeOwned, Serialize};
use std::cell::RefCell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The longest a hosted node's spin waits for DDS, since messages handed over in memory
/// do not end the wait.
const HOSTED_SPIN: Duration = Duration::from_millis(2);

/// How old an answer of [`StageNode::has_publisher`] may be: discovery itself takes longer.
const GRAPH_MAX_AGE: Duration = Duration::from_millis(100);

/// How long a node finalized by a lifecycle `shutdown` keeps serving before it exits: the answer
/// to that request is on its way, and a process that exits at once takes samples DDS has not
/// delivered (or must resend) with it, so the manager would wait for an answer that never comes.
const FINALIZED_LINGER: Duration = Duration::from_millis(500);

/// How long a hosted node waits for the others to create their publishers.
const ADVERTISE_PATIENCE: Duration = Duration::from_secs(30);

/// Why a node could not start.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error("node `{node}`: {0}", node = .1)]
    Param(ParamError, String),
    #[error("node `{node}`: parameters: {reason}")]
    Invalid { node: String, reason: String },
    #[error("cannot start ROS 2 ({0}): run through ./arlight or source tools/env.sh")]
    Ros(#[from] r2r::Error),
}

/// A stage's `validate`, its error as text.
type Validator<C> = Box<dyn Fn(&C) -> Result<(), String>>;

/// Makes a node's stage from its configuration ([`StageNode::accept_live_changes`]).
type Builder<C, S> = Box<dyn Fn(&C) -> Result<S, String>>;

/// A started node with its effective configuration; `S` is the stage it rebuilds when a
/// parameter changes at run time (none for a node whose parameters are read-only).
pub struct StageNode<C, S = ()> {
    pub node: r2r::Node,
    pub config: C,
    shutdown: Arc<AtomicBool>,
    /// The parameter services (list, get, describe, set …), so `ros2 param` and rclpy clients
    /// see and set the node's parameters; answered after every spin.
    services: ParamServices,
    /// The stage's `validate`, for values set at run time.
    validate: Validator<C>,
    /// The `use_sim_time` given at start, served read-only.
    use_sim_time: bool,
    /// Builds the stage from a configuration set at run time; `None` while the parameters are
    /// read-only.
    build: Option<Builder<C, S>>,
    /// The stage built for the last run-time change, not yet taken by the node.
    rebuilt: Option<S>,
    /// What the node counts for its statuses, published by [`StageNode::spin`].
    pub diag: Monitor,
    diag_pub: r2r::Publisher<DiagnosticArray>,
    diag_sent: Instant,
    /// The managed-node state and services, for a node started with `lifecycle`.
    lifecycle: Option<Lifecycle>,
    /// [`StageNode::has_publisher`]'s recent answers: graph name → (when, publisher seen).
    publishers_seen: RefCell<HashMap<String, (Instant, bool)>>,
}

/// How a stage node is started: its own process (`arlight node`, everything from the command
/// line) or one of several nodes hosted by a container process, which names each node and
/// hands it its parameters (rcl's `-p` would reach every node of the process).
#[derive(Debug, Clone, Default)]
pub struct NodeOptions {
    /// Parameter file (config/*.yaml); the node reads its stage's section.
    pub config_file: Option<PathBuf>,
    /// The node name; the stage's name when `None` (rcl's `__node` remap still applies).
    pub name: Option<String>,
    /// The namespace; the root when `None` (rcl's `__ns` remap still applies).
    pub namespace: Option<String>,
    /// Parameter values given to this node only, applied after the command line's.
    pub overrides: Vec<(String, ParameterValue)>,
    /// A managed node ([`crate::lifecycle`]): starts unconfigured, processes while active.
    pub lifecycle: bool,
    /// A managed node configures and activates itself at start (launch_ros's `autostart`).
    pub autostart: bool,
}

impl NodeOptions {
    /// A node of its own process reading `config_file`.
    pub fn from_file(config_file: Option<&Path>) -> Self {
        Self {
            config_file: config_file.map(Path::to_owned),
            ..Self::default()
        }
    }
}

/// Starts stage `section`'s node (named `section` unless `options` names it) with that section
/// of the options' config file (or the defaults). `validate` rejects values that parse but
/// cannot work, after command-line and the options' overrides are applied.
pub fn start<C, E>(
    section: &str,
    options: &NodeOptions,
    validate: impl Fn(&C) -> Result<(), E> + 'static,
) -> Result<StageNode<C>, NodeError>
where
    C: Serialize + DeserializeOwned + Default,
    E: std::fmt::Display,
{
    let base: C = match &options.config_file {
        Some(path) => ConfigFile::load(path)?.section(section)?,
        None => C::default(),
    };
    let name = options.name.as_deref().unwrap_or(section);
    let ctx = r2r::Context::create()?;
    let mut node = r2r::Node::create(ctx, name, options.namespace.as_deref().unwrap_or(""))?;
    let invalid = |reason: String| NodeError::Invalid {
        node: name.into(),
        reason,
    };
    let docs = params::docs::section(section).map_err(invalid)?;
    let (config, use_sim_time) = params::declare(&node, &base, &docs, &options.overrides)
        .map_err(|e| NodeError::Param(e, name.into()))?;
    validate(&config).map_err(|e| invalid(e.to_string()))?;
    let services = ParamServices::new(&mut node, docs)?;
    let mut declared = params::flatten(&config);
    declared.push((
        params::USE_SIM_TIME.to_owned(),
        ParameterValue::Bool(use_sim_time),
    ));
    services.announce(&declared);
    // Absolute, as diagnostic_updater publishes it: one topic for the whole graph, whatever the
    // namespace; the status names carry the node name (after `__node` remapping).
    let diag_pub =
        node.create_publisher::<DiagnosticArray>("/diagnostics", crate::qos::reliable())?;
    let diag = Monitor::new(&node.name()?);
    let lifecycle = if options.lifecycle {
        let mut l = Lifecycle::new(&mut node)?;
        if options.autostart {
            l.autostart();
        }
        Some(l)
    } else {
        None
    };
    Ok(StageNode {
        node,
        config,
        shutdown: shutdown_flag(),
        services,
        validate: Box::new(move |c| validate(c).map_err(|e| e.to_string())),
        use_sim_time,
        build: None,
        rebuilt: None,
        diag,
        diag_pub,
        diag_sent: Instant::now(),
        lifecycle,
        publishers_seen: RefCell::default(),
    })
}

/// Asks every node of this process to stop, as SIGINT does (a container whose hosted node
/// failed stops the others).
pub fn request_shutdown() {
    shutdown_flag().store(true, Ordering::SeqCst);
}

/// One process-wide flag set by SIGINT/SIGTERM (a launcher stops its nodes with SIGINT).
pub(crate) fn shutdown_flag() -> Arc<AtomicBool> {
    static FLAG: std::sync::OnceLock<Arc<AtomicBool>> = std::sync::OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let f = flag.clone();
        if let Err(e) = ctrlc::set_handler(move || f.store(true, Ordering::SeqCst)) {
            tracing::warn!("cannot install the SIGINT handler ({e}); stop the node with SIGKILL");
        }
        flag
    })
    .clone()
}

impl<C, S> StageNode<C, S> {
    /// True once the process was asked to stop, or a managed node was shut down.
    pub fn shutting_down(&self) -> bool {
        self.shutdown.load(Ordering::SeqCst)
            || self
                .lifecycle
                .as_ref()
                .is_some_and(|l| l.state() == LifecycleState::Finalized)
    }

    /// True while the node processes frames: always, or while a managed node is active.
    pub fn active(&self) -> bool {
        self.lifecycle
            .as_ref()
            .is_none_or(|l| l.state() == LifecycleState::Active)
    }

    /// The stage rebuilt for a change made at run time, once.
    pub fn take_rebuilt(&mut self) -> Option<S> {
        self.rebuilt.take()
    }
}

impl<C> StageNode<C> {
    /// The node rebuilds its stage when parameters change at run time (`ros2 param set`) and
    /// takes each new one with [`StageNode::take_rebuilt`]; without this every parameter is
    /// read-only (described so, and a set request is refused saying it takes a restart). `build`
    /// makes the stage now and for each accepted change, before the set request is answered: a
    /// configuration it cannot build from (a mesh that does not load, no GPU for `wgpu`) is
    /// refused with its error as the reason, so the values served are always the stage's.
    pub fn accept_live_changes<S, E: std::fmt::Display>(
        self,
        build: impl Fn(&C) -> Result<S, E> + 'static,
    ) -> Result<(StageNode<C, S>, S), NodeError> {
        let build: Builder<C, S> = Box::new(move |c| build(c).map_err(|e| e.to_string()));
        let stage = build(&self.config).map_err(|reason| NodeError::Invalid {
            node: self.node.name().unwrap_or_default(),
            reason,
        })?;
        let mut services = self.services;
        services.set_writable();
        let node = StageNode {
            node: self.node,
            config: self.config,
            shutdown: self.shutdown,
            services,
            validate: self.validate,
            use_sim_time: self.use_sim_time,
            build: Some(build),
            rebuilt: None,
            diag: self.diag,
            diag_pub: self.diag_pub,
            diag_sent: self.diag_sent,
            lifecycle: self.lifecycle,
            publishers_seen: self.publishers_seen,
        };
        Ok((node, stage))
    }
}

impl<C: Serialize + DeserializeOwned, S> StageNode<C, S> {
    /// Serves a little longer ([`FINALIZED_LINGER`]) when a lifecycle `shutdown` ended the node,
    /// so its answer reaches the manager (and `get_state` says `finalized`) before the process
    /// exits; returns at once otherwise.
    pub fn linger_if_finalized(&mut self) {
        let finalized =
            (self.lifecycle.as_ref()).is_some_and(|l| l.state() == LifecycleState::Finalized);
        if !finalized {
            return;
        }
        let until = Instant::now() + FINALIZED_LINGER;
        while Instant::now() < until {
            self.spin(Duration::from_millis(20));
        }
    }

    /// Processes ROS events for up to `timeout` (returns early when one arrives), including
    /// parameter service requests and the changes they make, and publishes the diagnostics when
    /// a [`diagnostics::PERIOD`] has passed.
    pub fn spin(&mut self, timeout: Duration) {
        // A message handed over in memory does not wake rcl's wait: a hosted node looks often.
        let timeout = if local::hosted() {
            timeout.min(HOSTED_SPIN)
        } else {
            timeout
        };
        self.node.spin_once(timeout);
        self.publish_diagnostics();
        let mut live = LiveParameters {
            config: &mut self.config,
            validate: &self.validate,
            build: self.build.as_ref(),
            rebuilt: &mut self.rebuilt,
            use_sim_time: self.use_sim_time,
        };
        self.services.serve(&mut live);
        let made = self.lifecycle.as_mut().map(Lifecycle::serve);
        // `cleanup` starts the stage over, as a fresh configure would find it.
        if made
            .iter()
            .flatten()
            .any(|t| *t == (LifecycleState::Inactive, LifecycleState::Unconfigured))
        {
            if let Some(build) = &self.build {
                match build(&self.config) {
                    Ok(stage) => self.rebuilt = Some(stage),
                    Err(e) => tracing::warn!("cleanup: the stage could not be rebuilt ({e})"),
                }
            }
        }
    }

    fn publish_diagnostics(&mut self) {
        let now = Instant::now();
        if now.duration_since(self.diag_sent) < diagnostics::PERIOD {
            return;
        }
        self.diag_sent = now;
        let msg = DiagnosticArray {
            header: crate::convert::header(arlight_core::Stamp::now(), ""),
            status: self.diag.report(now),
        };
        if let Err(e) = self.diag_pub.publish(&msg) {
            tracing::warn!("cannot publish /diagnostics ({e}); the node goes on without them");
        }
    }

    /// The node's fully qualified name, for logs.
    pub fn name(&self) -> String {
        self.node
            .fully_qualified_name()
            .unwrap_or_else(|_| "?".into())
    }
}

/// A node's parameters as the services see them: the stage config in force (and
/// `use_sim_time`), changed only to a config the stage's `validate` accepts and its stage can
/// be built from.
struct LiveParameters<'a, C, S> {
    config: &'a mut C,
    validate: &'a Validator<C>,
    build: Option<&'a Builder<C, S>>,
    rebuilt: &'a mut Option<S>,
    use_sim_time: bool,
}

impl<C: Serialize + DeserializeOwned, S> Parameters for LiveParameters<'_, C, S> {
    fn values(&self) -> Vec<(String, ParameterValue)> {
        let mut values = params::flatten(&*self.config);
        values.push((
            params::USE_SIM_TIME.to_owned(),
            ParameterValue::Bool(self.use_sim_time),
        ));
        values
    }

    fn set(&mut self, changes: &[(String, ParameterValue)]) -> Result<bool, String> {
        let config = params::apply(&*self.config, changes).map_err(|e| e.to_string())?;
        (self.validate)(&config)?;
        if params::flatten(&config) == params::flatten(&*self.config) {
            return Ok(false);
        }
        if let Some(build) = self.build {
            let stage = build(&config)
                .map_err(|e| format!("the stage cannot be built with these values: {e}"))?;
            *self.rebuilt = Some(stage);
        }
        *self.config = config;
        Ok(true)
    }
}

impl<C: Serialize + DeserializeOwned, S> StageNode<C, S> {
    /// The absolute name of a relative topic in this node's namespace (remap rules given to
    /// rcl are not applied here: graph queries with remapped names need the remapped name).
    pub fn resolve(&self, topic: &str) -> String {
        if topic.starts_with('/') {
            return topic.to_owned();
        }
        match self.node.namespace() {
            Ok(ns) if ns != "/" => format!("{ns}/{topic}"),
            _ => format!("/{topic}"),
        }
    }

    /// The name `topic` has on the graph: in this node's namespace, after the process's remap
    /// rules ([`local::remap`]).
    pub fn graph_name(&self, topic: &str) -> String {
        let node = self.node.name().unwrap_or_default();
        let ns = self.node.namespace().unwrap_or_default();
        let rules = local::remap::rules(&std::env::args().collect::<Vec<_>>());
        local::remap::resolve(&rules, &node, &ns, topic)
    }

    /// A publisher of `topic` that hands its values in memory to nodes hosted in this process
    /// ([`local::Outlet`]) and publishes on DDS for the rest.
    pub fn outlet<T, M>(
        &mut self,
        topic: &str,
        qos: r2r::QosProfile,
        latched: bool,
    ) -> Result<local::Outlet<T, M>, r2r::Error>
    where
        T: Send + Sync + 'static,
        M: r2r::WrappedTypesupport + 'static,
    {
        let dds = self.node.create_publisher::<M>(topic, qos)?;
        Ok(local::Outlet::new(dds, self.graph_name(topic), latched))
    }

    /// Subscribes to `topic`: in memory from a hosted publisher, else on DDS with `qos`
    /// ([`local::subscribe`]).
    pub fn inlet<M, T>(
        &mut self,
        topic: &str,
        qos: r2r::QosProfile,
    ) -> Result<local::Inlet<M, T>, r2r::Error>
    where
        M: r2r::WrappedTypesupport + Send + 'static,
        T: Send + Sync + 'static,
    {
        let name = self.graph_name(topic);
        local::subscribe(&mut self.node, topic, &name, qos)
    }

    /// The node has created its publishers; in a container, waits for the other hosted nodes
    /// to have too before it subscribes ([`local::advertised`]).
    pub fn advertised(&self) {
        let stop = self.shutdown.clone();
        local::advertised(ADVERTISE_PATIENCE, move || stop.load(Ordering::SeqCst));
    }

    /// Updates whether the node's main input `topic` is live (has a publisher) for its
    /// frequency status.
    pub fn watch_input(&mut self, topic: &str) {
        let live = self.has_publisher(topic);
        self.diag.expect(topic, live);
    }

    /// True while some node publishes `topic`. The answer is kept for [`GRAPH_MAX_AGE`]: the
    /// nodes ask every loop, which a hosted node runs every few milliseconds.
    pub fn has_publisher(&self, topic: &str) -> bool {
        let name = self.resolve(topic);
        let mut seen = self.publishers_seen.borrow_mut();
        match seen.get(&name) {
            Some(&(at, live)) if at.elapsed() < GRAPH_MAX_AGE => live,
            _ => {
                let live = self
                    .node
                    .get_publishers_info_by_topic(&name, false)
                    .is_ok_and(|p| !p.is_empty());
                seen.insert(name, (Instant::now(), live));
                live
            }
        }
    }

    /// Waits until `topic` has a publisher, then returns the QoS that matches all of them
    /// ([`crate::qos::matching`]): reliable from a reliable driver, best effort from a
    /// sensor-data one. `None` when shutdown came first. The node keeps serving meanwhile.
    pub fn wait_for_publisher_qos(&mut self, topic: &str) -> Option<r2r::QosProfile> {
        self.wait_for_any_publisher_qos(&[topic.to_owned()])
    }

    /// [`StageNode::wait_for_publisher_qos`] for the first of `topics` (alternatives, such as
    /// an image topic and its compressed twin) that has a publisher.
    pub fn wait_for_any_publisher_qos(&mut self, topics: &[String]) -> Option<r2r::QosProfile> {
        let names: Vec<String> = topics.iter().map(|t| self.resolve(t)).collect();
        let mut logged = false;
        while !self.shutting_down() {
            for name in &names {
                if let Ok(p) = self.node.get_publishers_info_by_topic(name, false) {
                    if !p.is_empty() {
                        let offered: Vec<&r2r::QosProfile> =
                            p.iter().map(|e| &e.qos_profile).collect();
                        return Some(crate::qos::matching(&offered));
                    }
                }
            }
            if !logged {
                tracing::info!("waiting for a publisher of {}", names.join(" or "));
                self.diag.expect(&topics[0], false);
                logged = true;
            }
            // Keep serving (parameter services) while waiting.
            self.spin(Duration::from_millis(50));
        }
        None
    }
}

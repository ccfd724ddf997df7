//! The managed-node interface of ROS 2 (lifecycle_msgs), so a robot's lifecycle manager
//! (nav2_lifecycle_manager, `ros2 lifecycle set`) can bring the stages up in order: a node
//! started with `--lifecycle` begins *unconfigured* and processes frames only while *active*;
//! `configure` → inactive, `activate` → active, `deactivate` → inactive, `cleanup` → unconfigured
//! (the stage is rebuilt: its state starts over), `shutdown` → finalized (the node's loop ends).
//! Served as rclcpp_lifecycle serves them: `<node>/change_state` (a transition by id, or by label
//! when the id is 0), `get_state`, `get_available_states`, `get_available_transitions`,
//! `get_transition_graph`, and each transition on `<node>/transition_event`. r2r has no
//! lifecycle support; this is that piece. Transitions complete at once (no transition states
//! are ever current).
use crate::params::services::{respond, service, Requests};
use futures::StreamExt;
use r2r::lifecycle_msgs::{msg, srv};
use r2r::QosProfile;
use std::task::{Context, Poll};

/// A primary state (lifecycle_msgs/State ids).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    Unconfigured = 1,
    Inactive = 2,
    Active = 3,
    Finalized = 4,
}

impl State {
    fn label(self) -> &'static str {
        match self {
            State::Unconfigured => "unconfigured",
            State::Inactive => "inactive",
            State::Active => "active",
            State::Finalized => "finalized",
        }
    }

    fn msg(self) -> msg::State {
        msg::State {
            id: self as u8,
            label: self.label().into(),
        }
    }
}

/// (id, label, from, to) of every transition (lifecycle_msgs/Transition ids).
const TRANSITIONS: [(u8, &str, State, State); 7] = [
    (1, "configure", State::Unconfigured, State::Inactive),
    (2, "cleanup", State::Inactive, State::Unconfigured),
    (3, "activate", State::Inactive, State::Active),
    (4, "deactivate", State::Active, State::Inactive),
    (5, "shutdown", State::Unconfigured, State::Finalized),
    (6, "shutdown", State::Inactive, State::Finalized),
    (7, "shutdown", State::Active, State::Finalized),
];

/// The transient states rclcpp lists beside the primary ones.
const TRANSIENT: [(u8, &str); 6] = [
    (10, "configuring"),
    (11, "cleaningup"),
    (12, "shuttingdown"),
    (13, "activating"),
    (14, "deactivating"),
    (15, "errorprocessing"),
];

fn description(t: &(u8, &str, State, State)) -> msg::TransitionDescription {
    msg::TransitionDescription {
        transition: msg::Transition {
            id: t.0,
            label: t.1.into(),
        },
        start_state: t.2.msg(),
        goal_state: t.3.msg(),
    }
}

/// The transition out of `from` named by `id`, or by `label` when `id` is 0.
fn find(from: State, id: u8, label: &str) -> Option<&'static (u8, &'static str, State, State)> {
    TRANSITIONS
        .iter()
        .find(|t| t.2 == from && if id == 0 { t.1 == label } else { t.0 == id })
}

/// A node's lifecycle state and its services.
pub struct Lifecycle {
    state: State,
    change: Requests<srv::ChangeState::Service>,
    get: Requests<srv::GetState::Service>,
    states: Requests<srv::GetAvailableStates::Service>,
    transitions: Requests<srv::GetAvailableTransitions::Service>,
    graph: Requests<srv::GetAvailableTransitions::Service>,
    events: r2r::Publisher<msg::TransitionEvent>,
}

impl Lifecycle {
    /// Creates the services on `node`, which starts unconfigured.
    pub fn new(node: &mut r2r::Node) -> r2r::Result<Self> {
        let name = node.name()?;
        Ok(Self {
            state: State::Unconfigured,
            change: service(node, &name, "change_state")?,
            get: service(node, &name, "get_state")?,
            states: service(node, &name, "get_available_states")?,
            transitions: service(node, &name, "get_available_transitions")?,
            graph: service(node, &name, "get_transition_graph")?,
            events: node.create_publisher(
                &format!("{name}/transition_event"),
                QosProfile::default().reliable().keep_last(10),
            )?,
        })
    }

    pub fn state(&self) -> State {
        self.state
    }

    /// `configure` then `activate`, as launch_ros's `autostart` asks a node just started.
    pub fn autostart(&mut self) {
        for label in ["configure", "activate"] {
            if let Some(t) = find(self.state, 0, label) {
                self.make(t);
            }
        }
    }

    /// Takes transition `t` and publishes its event.
    fn make(&mut self, t: &(u8, &str, State, State)) {
        self.state = t.3;
        let event = msg::TransitionEvent {
            timestamp: now_ns(),
            transition: description(t).transition,
            start_state: t.2.msg(),
            goal_state: t.3.msg(),
        };
        if let Err(e) = self.events.publish(&event) {
            tracing::warn!("cannot publish the transition event ({e})");
        }
        tracing::info!("lifecycle: {} → {}", t.2.label(), t.3.label());
    }

    /// Answers every request that has arrived; returns the transitions made, in order.
    pub fn serve(&mut self) -> Vec<(State, State)> {
        let mut cx = Context::from_waker(futures::task::noop_waker_ref());
        let mut made = Vec::new();
        while let Poll::Ready(Some(req)) = self.change.poll_next_unpin(&mut cx) {
            let t = &req.message.transition;
            let success = match find(self.state, t.id, &t.label) {
                Some(t) => {
                    made.push((t.2, t.3));
                    self.make(t);
                    true
                }
                None => {
                    tracing::warn!(
                        "lifecycle: no transition `{}` (id {}) from {}",
                        t.label,
                        t.id,
                        self.state.label()
                    );
                    false
                }
            };
            respond(req, srv::ChangeState::Response { success });
        }
        while let Poll::Ready(Some(req)) = self.get.poll_next_unpin(&mut cx) {
            let current_state = self.state.msg();
            respond(req, srv::GetState::Response { current_state });
        }
        while let Poll::Ready(Some(req)) = self.states.poll_next_unpin(&mut cx) {
            let primary = [
                State::Unconfigured,
                State::Inactive,
                State::Active,
                State::Finalized,
            ];
            let available_states = primary
                .iter()
                .map(|s| s.msg())
                .chain(TRANSIENT.iter().map(|(id, label)| msg::State {
                    id: *id,
                    label: (*label).into(),
                }))
                .collect();
            respond(req, srv::GetAvailableStates::Response { available_states });
        }
        while let Poll::Ready(Some(req)) = self.transitions.poll_next_unpin(&mut cx) {
            let available_transitions = TRANSITIONS
                .iter()
                .filter(|t| t.2 == self.state)
                .map(description)
                .collect();
            respond(
                req,
                srv::GetAvailableTransitions::Response {
                    available_transitions,
                },
            );
        }
        while let Poll::Ready(Some(req)) = self.graph.poll_next_unpin(&mut cx) {
            let available_transitions = TRANSITIONS.iter().map(description).collect();
            respond(
                req,
                srv::GetAvailableTransitions::Response {
                    available_transitions,
                },
            );
        }
        made
    }
}

fn now_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transitions_by_id_or_label_from_the_current_state_only() {
        assert_eq!(
            find(State::Unconfigured, 1, "").map(|t| t.3),
            Some(State::Inactive)
        );
        assert_eq!(
            find(State::Inactive, 0, "activate").map(|t| t.3),
            Some(State::Active)
        );
        assert_eq!(find(State::Active, 0, "shutdown").map(|t| t.0), Some(7));
        assert!(
            find(State::Unconfigured, 3, "").is_none(),
            "activate before configure"
        );
        assert!(find(State::Finalized, 0, "configure").is_none());
    }
}

//! The node's parameter services, the six of rcl_interfaces that `ros2 param` and rclpy's
//! parameter clients call: list, get, get types, describe, set and set atomically. r2r's own
//! handler describes a parameter by a description alone and accepts any value it is sent; these
//! answer from the stage config with each parameter's descriptor (description and range from
//! docs/parameters.md, [`super::docs`]), and a set request is applied only when the value is in
//! range and the stage's `validate` accepts the result, else refused with the reason in the
//! response, as rclcpp's declared parameters are.
use super::docs::{ParamDoc, Range};
use super::USE_SIM_TIME;
use futures::{Stream, StreamExt};
use r2r::rcl_interfaces::{msg, srv};
use r2r::{ParameterValue, QosProfile, ServiceRequest, WrappedServiceTypeSupport};
use std::pin::Pin;
use std::task::{Context, Poll};

/// What the services answer from: the node's parameters as they stand, and how to change them.
pub trait Parameters {
    /// Every parameter with the value in force, in declaration order.
    fn values(&self) -> Vec<(String, ParameterValue)>;
    /// Applies `changes` together, or refuses them all with the reason; true when a value in
    /// force changed.
    fn set(&mut self, changes: &[(String, ParameterValue)]) -> Result<bool, String>;
}

/// A service's requests, polled by the node's loop.
pub(crate) type Requests<S> = Pin<Box<dyn Stream<Item = ServiceRequest<S>> + Send>>;

/// Service `<name>/<suffix>` of `node`, as rclcpp names a node's own services.
pub(crate) fn service<S: WrappedServiceTypeSupport + 'static>(
    node: &mut r2r::Node,
    name: &str,
    suffix: &str,
) -> r2r::Result<Requests<S>> {
    let stream = node.create_service::<S>(&format!("{name}/{suffix}"), QosProfile::default())?;
    Ok(Box::pin(stream))
}

/// The six services of one node and what they describe its parameters by.
pub struct ParamServices {
    list: Requests<srv::ListParameters::Service>,
    get: Requests<srv::GetParameters::Service>,
    types: Requests<srv::GetParameterTypes::Service>,
    describe: Requests<srv::DescribeParameters::Service>,
    set: Requests<srv::SetParameters::Service>,
    set_atomically: Requests<srv::SetParametersAtomically::Service>,
    docs: Vec<ParamDoc>,
    /// Keys that only take effect at start (every key of a node that does not rebuild its stage).
    read_only: bool,
    node: String,
    /// `/parameter_events`, where rqt_reconfigure and rclcpp's ParameterEventHandler watch
    /// every node's parameters: declared at start, changed by a set request.
    events: r2r::Publisher<msg::ParameterEvent>,
    fully_qualified: String,
}

impl ParamServices {
    /// Creates the services `<node>/list_parameters` … on `node`, describing its parameters by
    /// `docs`; every parameter is read-only until [`ParamServices::set_writable`].
    pub fn new(node: &mut r2r::Node, docs: Vec<ParamDoc>) -> r2r::Result<Self> {
        let name = node.name()?;
        Ok(Self {
            list: service(node, &name, "list_parameters")?,
            get: service(node, &name, "get_parameters")?,
            types: service(node, &name, "get_parameter_types")?,
            describe: service(node, &name, "describe_parameters")?,
            set: service(node, &name, "set_parameters")?,
            set_atomically: service(node, &name, "set_parameters_atomically")?,
            docs,
            read_only: true,
            node: name,
            events: node.create_publisher("/parameter_events", QosProfile::parameter_events())?,
            fully_qualified: node.fully_qualified_name()?,
        })
    }

    /// Publishes the parameters the node declared at start as its first parameter event.
    pub fn announce(&self, values: &[(String, ParameterValue)]) {
        self.publish_event(values, &[]);
    }

    /// A `/parameter_events` message of `new` and `changed` parameters.
    fn publish_event(
        &self,
        new: &[(String, ParameterValue)],
        changed: &[(String, ParameterValue)],
    ) {
        let list = |ps: &[(String, ParameterValue)]| -> Vec<msg::Parameter> {
            ps.iter()
                .map(|(name, value)| msg::Parameter {
                    name: name.clone(),
                    value: to_msg(value),
                })
                .collect()
        };
        let event = msg::ParameterEvent {
            stamp: crate::convert::time_from_stamp(arlight_core::Stamp::now()),
            node: self.fully_qualified.clone(),
            new_parameters: list(new),
            changed_parameters: list(changed),
            deleted_parameters: Vec::new(),
        };
        if let Err(e) = self.events.publish(&event) {
            tracing::warn!("cannot publish /parameter_events ({e})");
        }
    }

    /// The node applies changes while it runs: its stage parameters are no longer read-only.
    pub fn set_writable(&mut self) {
        self.read_only = false;
    }

    /// Answers every request that has arrived, from and to `params`; true when a set request
    /// changed something.
    pub fn serve(&mut self, params: &mut dyn Parameters) -> bool {
        let mut cx = Context::from_waker(futures::task::noop_waker_ref());
        let mut changed = false;
        while let Poll::Ready(Some(req)) = self.list.poll_next_unpin(&mut cx) {
            let result = list(&params.values(), &req.message);
            respond(req, srv::ListParameters::Response { result });
        }
        while let Poll::Ready(Some(req)) = self.get.poll_next_unpin(&mut cx) {
            let values = params.values();
            let values = req
                .message
                .names
                .iter()
                .map(|n| to_msg(lookup(&values, n)))
                .collect();
            respond(req, srv::GetParameters::Response { values });
        }
        while let Poll::Ready(Some(req)) = self.types.poll_next_unpin(&mut cx) {
            let values = params.values();
            let types = req
                .message
                .names
                .iter()
                .map(|n| type_of(lookup(&values, n)))
                .collect();
            respond(req, srv::GetParameterTypes::Response { types });
        }
        while let Poll::Ready(Some(req)) = self.describe.poll_next_unpin(&mut cx) {
            let values = params.values();
            let descriptors = req
                .message
                .names
                .iter()
                .map(|n| self.descriptor(n, lookup(&values, n)))
                .collect();
            respond(req, srv::DescribeParameters::Response { descriptors });
        }
        while let Poll::Ready(Some(req)) = self.set.poll_next_unpin(&mut cx) {
            // Each parameter on its own: one refused leaves the others applied (rclcpp's rule).
            let results = req
                .message
                .parameters
                .iter()
                .map(|p| {
                    let change = [(p.name.clone(), from_msg(&p.value))];
                    let (r, c) = self.set_checked(params, &change);
                    changed |= c;
                    r
                })
                .collect();
            respond(req, srv::SetParameters::Response { results });
        }
        while let Poll::Ready(Some(req)) = self.set_atomically.poll_next_unpin(&mut cx) {
            let change: Vec<(String, ParameterValue)> = req
                .message
                .parameters
                .iter()
                .map(|p| (p.name.clone(), from_msg(&p.value)))
                .collect();
            let (result, c) = self.set_checked(params, &change);
            changed |= c;
            respond(req, srv::SetParametersAtomically::Response { result });
        }
        changed
    }

    /// `changes` applied, or the first reason to refuse them: an unknown or read-only name, a
    /// value outside its range, or the stage's own objection; and whether a value changed.
    fn set_checked(
        &self,
        params: &mut dyn Parameters,
        changes: &[(String, ParameterValue)],
    ) -> (msg::SetParametersResult, bool) {
        let values = params.values();
        let before = values.clone();
        let refusal = changes
            .iter()
            .find_map(|(name, value)| self.refusal(&values, name, value));
        let outcome = match refusal {
            Some(reason) => Err(reason),
            None => params.set(changes),
        };
        let names: Vec<&str> = changes.iter().map(|(n, _)| n.as_str()).collect();
        match outcome {
            Ok(changed) => {
                let values: Vec<&ParameterValue> = changes.iter().map(|(_, v)| v).collect();
                tracing::info!("parameters {names:?} set to {values:?}");
                if changed {
                    let now: Vec<(String, ParameterValue)> = params
                        .values()
                        .into_iter()
                        .filter(|p| !before.contains(p))
                        .collect();
                    self.publish_event(&[], &now);
                }
                let ok = msg::SetParametersResult {
                    successful: true,
                    reason: String::new(),
                };
                (ok, changed)
            }
            Err(reason) => {
                tracing::error!(
                    "parameters {names:?} refused, keeping the values in force: {reason}"
                );
                let refused = msg::SetParametersResult {
                    successful: false,
                    reason,
                };
                (refused, false)
            }
        }
    }

    fn refusal(
        &self,
        values: &[(String, ParameterValue)],
        name: &str,
        value: &ParameterValue,
    ) -> Option<String> {
        if !values.iter().any(|(k, _)| k == name) {
            let known: Vec<&str> = values.iter().map(|(k, _)| k.as_str()).collect();
            return Some(format!(
                "parameter `{name}` is not a parameter of node `{}`: known parameters are {}",
                self.node,
                known.join(", ")
            ));
        }
        if self.is_read_only(name) {
            return Some(format!(
                "parameter `{name}` is read-only: node `{}` reads it at start; restart it with `--ros-args -p {name}:=…`",
                self.node
            ));
        }
        let doc = self.doc(name).filter(|d| d.key == name)?;
        out_of_range(doc, value)
    }

    /// The row of `name`, or of the nearest key above it: a structure set in a parameter file
    /// where the default has none (`intrinsics: {fx: …}`) is described by its own row.
    fn doc(&self, name: &str) -> Option<&ParamDoc> {
        self.docs
            .iter()
            .filter(|d| {
                name == d.key
                    || name
                        .strip_prefix(d.key.as_str())
                        .is_some_and(|rest| rest.starts_with('.'))
            })
            .max_by_key(|d| d.key.len())
    }

    /// Stage keys are read-only in a node that does not rebuild its stage; `use_sim_time`
    /// always is.
    fn is_read_only(&self, name: &str) -> bool {
        self.read_only || name == USE_SIM_TIME
    }

    fn descriptor(&self, name: &str, value: &ParameterValue) -> msg::ParameterDescriptor {
        let doc = self.doc(name);
        let mut d = msg::ParameterDescriptor {
            name: name.to_owned(),
            type_: type_of(value),
            description: match doc {
                Some(d) => d.description.clone(),
                None if name == USE_SIM_TIME => USE_SIM_TIME_DESCRIPTION.to_owned(),
                None => String::new(),
            },
            read_only: self.is_read_only(name),
            ..Default::default()
        };
        let Some(range) = doc.and_then(|d| d.range) else {
            return d;
        };
        match value {
            ParameterValue::Integer(_) | ParameterValue::IntegerArray(_) => {
                d.integer_range = vec![integer_range(range)]
            }
            ParameterValue::Double(_) | ParameterValue::DoubleArray(_) => {
                d.floating_point_range = vec![floating_point_range(range)]
            }
            _ => {}
        }
        if range.has_open_finite_bound() {
            d.additional_constraints = format!("in {range}");
        }
        d
    }
}

/// The description of `use_sim_time`, the one parameter every ROS 2 node has beside its own.
pub const USE_SIM_TIME_DESCRIPTION: &str = "ROS 2's simulated-time switch, read at start; arlight stamps its messages with their inputs' stamps or the system clock, so it changes nothing";

/// Why `value` is outside the range `doc` gives, if it is (each element of an array).
pub fn out_of_range(doc: &ParamDoc, value: &ParameterValue) -> Option<String> {
    let range = doc.range?;
    let numbers: Vec<f64> = match value {
        ParameterValue::Integer(i) => vec![*i as f64],
        ParameterValue::Double(x) => vec![*x],
        ParameterValue::IntegerArray(v) => v.iter().map(|&i| i as f64).collect(),
        ParameterValue::DoubleArray(v) => v.clone(),
        _ => return None,
    };
    numbers.iter().find(|x| !range.contains(**x)).map(|x| {
        format!(
            "parameter `{}` = {x} is outside its range {range} ({})",
            doc.key, doc.description
        )
    })
}

/// ROS's inclusive integer range for `range`: open bounds move in by one, infinite ones to the
/// ends of i64.
fn integer_range(range: Range) -> msg::IntegerRange {
    let bound = |x: f64, open: bool, inward: f64| {
        if x.is_infinite() {
            if x > 0.0 {
                i64::MAX
            } else {
                i64::MIN
            }
        } else if open {
            (x + inward) as i64
        } else {
            x as i64
        }
    };
    msg::IntegerRange {
        from_value: bound(
            range.low.ceil(),
            range.low_open && range.low.fract() == 0.0,
            1.0,
        ),
        to_value: bound(
            range.high.floor(),
            range.high_open && range.high.fract() == 0.0,
            -1.0,
        ),
        step: 1,
    }
}

/// ROS's inclusive floating-point range for `range`: an open finite bound becomes the nearest
/// double inside it (the exact bound is in the descriptor's `additional_constraints`).
fn floating_point_range(range: Range) -> msg::FloatingPointRange {
    let low = if range.low_open && range.low.is_finite() {
        range.low.next_up()
    } else {
        range.low
    };
    let high = if range.high_open && range.high.is_finite() {
        range.high.next_down()
    } else {
        range.high
    };
    msg::FloatingPointRange {
        from_value: low,
        to_value: high,
        step: 0.0,
    }
}

fn lookup<'a>(values: &'a [(String, ParameterValue)], name: &str) -> &'a ParameterValue {
    static NOT_SET: ParameterValue = ParameterValue::NotSet;
    values
        .iter()
        .find(|(k, _)| k == name)
        .map_or(&NOT_SET, |(_, v)| v)
}

/// rclcpp's ListParameters: names under any of the prefixes (all names without any), at most
/// `depth` levels below them (0 = all levels), with the distinct prefixes of those listed.
fn list(
    values: &[(String, ParameterValue)],
    req: &srv::ListParameters::Request,
) -> msg::ListParametersResult {
    let within = |rest: &str| req.depth == 0 || (rest.matches('.').count() as u64) < req.depth;
    let mut result = msg::ListParametersResult::default();
    for (name, _) in values {
        let listed = if req.prefixes.is_empty() {
            within(name)
        } else {
            req.prefixes.iter().any(|p| {
                name == p
                    || name
                        .strip_prefix(p.as_str())
                        .and_then(|r| r.strip_prefix('.'))
                        .is_some_and(within)
            })
        };
        if !listed {
            continue;
        }
        result.names.push(name.clone());
        if let Some((prefix, _)) = name.rsplit_once('.') {
            if !result.prefixes.iter().any(|p| p == prefix) {
                result.prefixes.push(prefix.to_owned());
            }
        }
    }
    result
}

/// Answers `req`; a client that went away is logged.
pub(crate) fn respond<S: WrappedServiceTypeSupport + 'static>(
    req: ServiceRequest<S>,
    response: S::Response,
) {
    if let Err(e) = req.respond(response) {
        tracing::warn!("cannot answer a service request ({e}); the client will time out");
    }
}

/// rcl_interfaces/msg/ParameterType of a value.
fn type_of(v: &ParameterValue) -> u8 {
    match v {
        ParameterValue::NotSet => 0,
        ParameterValue::Bool(_) => 1,
        ParameterValue::Integer(_) => 2,
        ParameterValue::Double(_) => 3,
        ParameterValue::String(_) => 4,
        ParameterValue::ByteArray(_) => 5,
        ParameterValue::BoolArray(_) => 6,
        ParameterValue::IntegerArray(_) => 7,
        ParameterValue::DoubleArray(_) => 8,
        ParameterValue::StringArray(_) => 9,
    }
}

fn to_msg(v: &ParameterValue) -> msg::ParameterValue {
    let mut m = msg::ParameterValue {
        type_: type_of(v),
        ..Default::default()
    };
    match v.clone() {
        ParameterValue::NotSet => {}
        ParameterValue::Bool(b) => m.bool_value = b,
        ParameterValue::Integer(i) => m.integer_value = i,
        ParameterValue::Double(x) => m.double_value = x,
        ParameterValue::String(s) => m.string_value = s,
        ParameterValue::ByteArray(a) => m.byte_array_value = a,
        ParameterValue::BoolArray(a) => m.bool_array_value = a,
        ParameterValue::IntegerArray(a) => m.integer_array_value = a,
        ParameterValue::DoubleArray(a) => m.double_array_value = a,
        ParameterValue::StringArray(a) => m.string_array_value = a,
    }
    m
}

fn from_msg(m: &msg::ParameterValue) -> ParameterValue {
    match m.type_ {
        1 => ParameterValue::Bool(m.bool_value),
        2 => ParameterValue::Integer(m.integer_value),
        3 => ParameterValue::Double(m.double_value),
        4 => ParameterValue::String(m.string_value.clone()),
        5 => ParameterValue::ByteArray(m.byte_array_value.clone()),
        6 => ParameterValue::BoolArray(m.bool_array_value.clone()),
        7 => ParameterValue::IntegerArray(m.integer_array_value.clone()),
        8 => ParameterValue::DoubleArray(m.double_array_value.clone()),
        9 => ParameterValue::StringArray(m.string_array_value.clone()),
        _ => ParameterValue::NotSet,
    }
}

#[cfg(test)]
mod tests;

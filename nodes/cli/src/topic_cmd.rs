//! `arlight topic list|echo`: the two ros2cli verbs users reach for first, over r2r's untyped
//! (introspection) subscriptions, so any topic of any type in the prefix can be printed as JSON.
use anyhow::{bail, Context as _, Result};
use arlight_ros::r2r;
use clap::{Args, Subcommand};
use futures::{FutureExt, StreamExt};
use std::time::{Duration, Instant};

#[derive(Args)]
pub struct TopicArgs {
    #[command(subcommand)]
    verb: Verb,
}

#[derive(Subcommand)]
enum Verb {
    /// Topics visible on the graph, with their types.
    List {
        /// How long to wait for discovery before listing.
        #[arg(long, default_value_t = 2.0)]
        wait: f64,
    },
    /// Print messages of a topic as JSON, one per line.
    Echo {
        topic: String,
        /// Stop after this many messages.
        #[arg(long)]
        count: Option<usize>,
        /// Give up when no message arrived for this many seconds (0 = wait forever).
        #[arg(long, default_value_t = 0.0)]
        timeout: f64,
        /// Omit array fields longer than this (images) from the output; 0 prints everything.
        #[arg(long, default_value_t = 64)]
        max_array: usize,
    },
}

pub fn run(args: TopicArgs) -> Result<()> {
    let ctx = r2r::Context::create()
        .context("cannot initialise ROS 2 (is the environment set? use ./arlight)")?;
    let mut node = r2r::Node::create(ctx, &format!("arlight_topic_{}", std::process::id()), "")?;
    match args.verb {
        Verb::List { wait } => {
            let until = Instant::now() + Duration::from_secs_f64(wait);
            while Instant::now() < until {
                node.spin_once(Duration::from_millis(50));
            }
            let mut topics: Vec<_> = node.get_topic_names_and_types()?.into_iter().collect();
            topics.sort();
            for (name, types) in topics {
                say!("{name} [{}]", types.join(", "));
            }
            Ok(())
        }
        Verb::Echo {
            topic,
            count,
            timeout,
            max_array,
        } => echo(&mut node, &topic, count, timeout, max_array),
    }
}

/// Waits for a publisher of `topic` to learn its type, then prints what arrives.
fn echo(
    node: &mut r2r::Node,
    topic: &str,
    count: Option<usize>,
    timeout: f64,
    max_array: usize,
) -> Result<()> {
    let start = Instant::now();
    let limit = (timeout > 0.0).then(|| Duration::from_secs_f64(timeout));
    let full_name = |n: &str| {
        if n.starts_with('/') {
            n.to_owned()
        } else {
            format!("/{n}")
        }
    };
    let msg_type = loop {
        node.spin_once(Duration::from_millis(50));
        if let Some(types) = node.get_topic_names_and_types()?.get(&full_name(topic)) {
            break types.first().cloned().context("topic has no type")?;
        }
        if limit.is_some_and(|l| start.elapsed() > l) {
            bail!("no publisher of {topic} appeared within {timeout} s: check the name with `arlight topic list`");
        }
    };
    let publishers = node.get_publishers_info_by_topic(&full_name(topic), false)?;
    let offered: Vec<&r2r::QosProfile> = publishers.iter().map(|p| &p.qos_profile).collect();
    let qos = arlight_ros::qos::matching(&offered);
    let mut sub = node
        .subscribe_untyped(topic, &msg_type, qos)
        .with_context(|| {
            format!(
                "cannot subscribe to {topic} of type {msg_type} (is its package in the prefix?)"
            )
        })?;
    let mut printed = 0usize;
    let mut last = Instant::now();
    loop {
        node.spin_once(Duration::from_millis(20));
        while let Some(Some(msg)) = sub.next().now_or_never() {
            let mut value = msg.with_context(|| format!("cannot decode a {msg_type} message"))?;
            elide_arrays(&mut value, max_array);
            match crate::out::stdout(format_args!("{value}\n")) {
                // The reader has gone (`| head -1`): it has what it wanted.
                Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => return Ok(()),
                written => written.context("cannot print to stdout")?,
            }
            printed += 1;
            last = Instant::now();
            if count.is_some_and(|c| printed >= c) {
                return Ok(());
            }
        }
        if limit.is_some_and(|l| last.elapsed() > l) {
            bail!("no message on {topic} for {timeout} s ({printed} printed)");
        }
    }
}

/// Replaces arrays longer than `max` by a short summary so images do not flood the terminal.
fn elide_arrays(v: &mut serde_json::Value, max: usize) {
    match v {
        serde_json::Value::Array(a) if max > 0 && a.len() > max => {
            *v = serde_json::Value::String(format!("<{} elements>", a.len()));
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(|x| elide_arrays(x, max)),
        serde_json::Value::Object(o) => o.values_mut().for_each(|x| elide_arrays(x, max)),
        _ => {}
    }
}

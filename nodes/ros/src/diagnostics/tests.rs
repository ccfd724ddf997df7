use super::*;

fn value<'a>(s: &'a DiagnosticStatus, key: &str) -> &'a str {
    s.values
        .iter()
        .find(|kv| kv.key == key)
        .map(|kv| kv.value.as_str())
        .unwrap_or_else(|| panic!("no {key} in {s:?}"))
}

fn num(s: &DiagnosticStatus, key: &str) -> f64 {
    value(s, key).parse().unwrap()
}

fn ms(n: u64) -> Duration {
    Duration::from_millis(n)
}

/// Frames at `hz` from `from` for `secs`, each output `latency` after its input; returns the
/// time after the last.
fn flow(m: &mut Monitor, t0: Instant, from: f64, secs: f64, hz: f64, latency: Duration) -> Instant {
    let n = (secs * hz).round() as u64;
    let mut t = t0;
    for i in 0..n {
        let at = from + i as f64 / hz;
        t = t0 + Duration::from_secs_f64(at);
        let stamp = Stamp::from_secs_f64(at);
        m.input_at(stamp, t);
        m.input_at(stamp, t + ms(1)); // a second part of the same frame
        m.output_at(stamp, t + latency);
    }
    t + latency
}

#[test]
fn frames_flowing_at_a_steady_rate_are_ok_with_rate_and_latency() {
    let t0 = Instant::now();
    let mut m = Monitor::new("fusion");
    m.expect_at("camera/depth/image", true, t0);
    m.hardware_id("camera_depth_optical_frame");
    let end = flow(&mut m, t0, 0.0, 10.0, 2.0, ms(200));
    let s = &m.report(end)[0];
    assert_eq!(s.name, "fusion: frequency");
    assert_eq!(s.level, Level::Ok as u8, "{s:?}");
    assert_eq!(s.hardware_id, "camera_depth_optical_frame");
    assert!((num(s, "input_rate_hz") - 2.0).abs() < 0.01, "{s:?}");
    assert!((num(s, "output_rate_hz") - 2.0).abs() < 0.01, "{s:?}");
    assert_eq!(
        value(s, "inputs_total"),
        "20",
        "two parts of a frame count once"
    );
    assert_eq!(value(s, "outputs_total"), "20");
    assert!((num(s, "latency_mean_ms") - 200.0).abs() < 0.5, "{s:?}");
    assert!((num(s, "latency_max_ms") - 200.0).abs() < 0.5, "{s:?}");
    assert!(
        s.message
            .starts_with("2.00 Hz in, 2.00 Hz out, latency 200 ms"),
        "{}",
        s.message
    );
}

#[test]
fn a_malformed_input_is_an_error_for_one_window_naming_the_topic() {
    let t0 = Instant::now();
    let mut m = Monitor::new("depth_filter");
    m.expect_at("camera/color/image_raw", true, t0);
    let end = flow(&mut m, t0, 0.0, 4.0, 2.0, ms(50));
    m.malformed_at("camera/depth/image", 2, end);
    let s = &m.report(end)[0];
    assert_eq!(s.level, Level::Error as u8, "{s:?}");
    assert!(
        s.message.contains("2 on camera/depth/image"),
        "{}",
        s.message
    );
    assert_eq!(value(s, "malformed_total"), "2");
    // Frames flow on; once the window has passed, the error is over (the total stays).
    let later = flow(&mut m, t0, 4.0, 6.0, 2.0, ms(50));
    let s = &m.report(later)[0];
    assert_eq!(s.level, Level::Ok as u8, "{s:?}");
    assert_eq!(value(s, "malformed_total"), "2");
}

#[test]
fn no_input_for_the_stall_time_warns_only_while_the_input_is_live() {
    let t0 = Instant::now();
    let mut m = Monitor::new("compositor");
    m.expect_at("filter/gbuffer", false, t0);
    let s = &m.report(t0 + Duration::from_secs(60))[0];
    assert_eq!(s.level, Level::Ok as u8, "no publisher: nothing is late");
    assert_eq!(s.message, "waiting for input from filter/gbuffer");
    // A publisher appears at 60 s; quiet for 4 s is fine, for 6 s not.
    let live = t0 + Duration::from_secs(60);
    m.expect_at("filter/gbuffer", true, live);
    assert_eq!(
        m.report(live + Duration::from_secs(4))[0].level,
        Level::Ok as u8
    );
    let s = &m.report(live + Duration::from_secs(6))[0];
    assert_eq!(s.level, Level::Warn as u8, "{s:?}");
    assert_eq!(s.message, "no input from filter/gbuffer for 6.0 s");
    // Frames came, then stopped: the quiet time counts from the last one.
    let end = flow(&mut m, live, 6.0, 4.0, 2.0, ms(100));
    assert_eq!(m.report(end)[0].level, Level::Ok as u8);
    let s = &m.report(end + Duration::from_secs(7))[0];
    assert_eq!(s.level, Level::Warn as u8, "{s:?}");
    assert!(
        s.message.starts_with("no input from filter/gbuffer for 7."),
        "{}",
        s.message
    );
    // The publisher went away: waiting is not a fault.
    m.expect_at("filter/gbuffer", false, end + Duration::from_secs(7));
    assert_eq!(
        m.report(end + Duration::from_secs(8))[0].level,
        Level::Ok as u8
    );
}

#[test]
fn a_rate_under_half_the_expected_one_warns() {
    let t0 = Instant::now();
    let mut m = Monitor::new("illumination");
    m.expect_at("filter/gbuffer", true, t0);
    let fast = flow(&mut m, t0, 0.0, 20.0, 2.0, ms(100));
    assert_eq!(m.report(fast)[0].level, Level::Ok as u8);
    // From 2 Hz down to one frame every 3 s: never quiet for 5 s, but far under the 30 s rate.
    let slow = flow(&mut m, t0, 20.0, 9.0, 1.0 / 3.0, ms(100));
    let s = &m.report(slow)[0];
    assert_eq!(s.level, Level::Warn as u8, "{s:?}");
    assert!(
        s.message.starts_with("input at 0.40 Hz, under 0.5 of its"),
        "{}",
        s.message
    );
    assert!(num(s, "expected_rate_hz") > 1.0, "{s:?}");
}

#[test]
fn stage_statuses_follow_the_node_name_and_tallies_warn_on_growth() {
    let t0 = Instant::now();
    let mut m = Monitor::new("sensor");
    m.hardware_id("camera_color_optical_frame");
    m.state(
        "tracking",
        Level::Error,
        "lost".into(),
        &[("state", "lost".into())],
    );
    m.state(
        "tracking",
        Level::Ok,
        "tracking".into(),
        &[("state", "tracking".into())],
    );
    m.tally_at(
        "playback",
        "skipped",
        &[("published", 3), ("skipped", 0)],
        t0,
    );
    let r = m.report(t0);
    let names: Vec<&str> = r.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        ["sensor: frequency", "sensor: tracking", "sensor: playback"]
    );
    assert!(r
        .iter()
        .all(|s| s.hardware_id == "camera_color_optical_frame"));
    assert_eq!(
        (r[1].level, value(&r[1], "state")),
        (Level::Ok as u8, "tracking")
    );
    assert_eq!(
        (r[2].level, r[2].message.as_str()),
        (Level::Ok as u8, "published 3, skipped 0")
    );
    m.tally_at(
        "playback",
        "skipped",
        &[("published", 4), ("skipped", 2)],
        t0 + ms(500),
    );
    let s = &m.report(t0 + Duration::from_secs(1))[2];
    assert_eq!(s.level, Level::Warn as u8, "{s:?}");
    assert_eq!(
        s.message,
        "skipped 2 in the last 5 s (the node's log says why); published 4, skipped 2"
    );
    assert_eq!(value(s, "skipped"), "2");
    m.tally_at(
        "playback",
        "skipped",
        &[("published", 9), ("skipped", 2)],
        t0 + ms(6000),
    );
    let s = &m.report(t0 + ms(6000))[2];
    assert_eq!((s.level, value(s, "published")), (Level::Ok as u8, "9"));
}

//! An exposure hint for a camera driver, from arlight's light estimate: subscribes to
//! `illumination/illuminance` (sensor_msgs/Illuminance, irradiance toward the dominant light;
//! published only for frames with a usable estimate) and publishes on `light_hints/exposure`
//! (std_msgs/Float64) the exposure change in EV that keeps the scene as bright as it was at the
//! first estimate: EV = log2(E₀ / E). The lamp dims to half → +1 EV. Run it beside the graph:
//! `cargo run --release -p arlight-example-exposure-hint -- --ros-args -r __ns:=/robot1`.
use futures::{FutureExt, StreamExt};
use r2r::sensor_msgs::msg::Illuminance;
use r2r::std_msgs::msg::Float64;
use std::time::Duration;

fn main() -> Result<(), r2r::Error> {
    let ctx = r2r::Context::create()?;
    let mut node = r2r::Node::create(ctx, "exposure_hint", "")?;
    let qos = r2r::QosProfile::default().reliable();
    let mut light = node.subscribe::<Illuminance>("illumination/illuminance", qos.clone())?;
    let hint = node.create_publisher::<Float64>("light_hints/exposure", qos)?;
    let mut reference: Option<f64> = None;
    loop {
        node.spin_once(Duration::from_millis(50));
        while let Some(Some(m)) = light.next().now_or_never() {
            if !(m.illuminance.is_finite() && m.illuminance > 0.0) {
                continue;
            }
            let e0 = *reference.get_or_insert(m.illuminance);
            hint.publish(&Float64 {
                data: (e0 / m.illuminance).log2(),
            })?;
        }
    }
}

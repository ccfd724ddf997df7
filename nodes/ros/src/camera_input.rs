//! Camera images as robots record them: a node's image input takes the raw topic
//! (`sensor_msgs/Image`) or image_transport's compressed twin beside it — `<topic>/compressed`
//! for colour (JPEG, PNG), `<topic>/compressedDepth` for depth (PNG, RVL) — whichever the graph
//! publishes, raw first, and decodes it as image_transport's subscriber plugins do
//! ([`convert::image_from_compressed`]). A bag from a robot then plays into the stages with
//! remaps only, no republisher.
use crate::convert::stamp_from_time;
use crate::convert::{self, ConvertError};
use crate::runner::StageNode;
use crate::sync::Stamped;
use arlight_core::Stamp;
use futures::{Stream, StreamExt};
use r2r::sensor_msgs::msg::{CompressedImage, Image};
use serde::{de::DeserializeOwned, Serialize};
use std::borrow::Cow;

/// What an image input carries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ImageKind {
    /// Colour: the `compressed` transport.
    Color,
    /// Depth: the `compressedDepth` transport.
    Depth,
}

impl ImageKind {
    /// The transport's topic beside the raw `topic`.
    pub fn compressed_topic(self, topic: &str) -> String {
        match self {
            ImageKind::Color => format!("{topic}/compressed"),
            ImageKind::Depth => format!("{topic}/compressedDepth"),
        }
    }
}

/// An image message, raw or compressed.
pub enum CameraMsg {
    Raw(Image),
    Compressed(CompressedImage),
}

impl CameraMsg {
    /// The raw image (decoded when compressed).
    pub fn image(&self) -> Result<Cow<'_, Image>, ConvertError> {
        match self {
            CameraMsg::Raw(m) => Ok(Cow::Borrowed(m)),
            CameraMsg::Compressed(m) => convert::image_from_compressed(m).map(Cow::Owned),
        }
    }

    /// The header's frame id.
    pub fn frame_id(&self) -> &str {
        match self {
            CameraMsg::Raw(m) => &m.header.frame_id,
            CameraMsg::Compressed(m) => &m.header.frame_id,
        }
    }
}

impl Stamped for CameraMsg {
    fn stamp(&self) -> Stamp {
        match self {
            CameraMsg::Raw(m) => stamp_from_time(&m.header.stamp),
            CameraMsg::Compressed(m) => stamp_from_time(&m.header.stamp),
        }
    }
}

/// An image input's messages.
pub type CameraInlet = Box<dyn Stream<Item = CameraMsg> + Unpin>;

/// Which of `topic` and its compressed twin has a publisher now (raw first), or `None`.
pub fn published<C: Serialize + DeserializeOwned, S>(
    sn: &StageNode<C, S>,
    topic: &str,
    kind: ImageKind,
) -> Option<String> {
    [topic.to_owned(), kind.compressed_topic(topic)]
        .into_iter()
        .find(|t| sn.has_publisher(t))
}

/// [`StageNode::watch_input`] for an image input: live while the raw topic or its compressed
/// twin has a publisher.
pub fn watch<C: Serialize + DeserializeOwned, S>(
    sn: &mut StageNode<C, S>,
    topic: &str,
    kind: ImageKind,
) {
    let live = published(sn, topic, kind).is_some();
    sn.diag.expect(topic, live);
}

/// Subscribes to image input `topic`: the raw topic, or its compressed twin when only that one
/// is published.
pub fn subscribe<C: Serialize + DeserializeOwned, S>(
    sn: &mut StageNode<C, S>,
    topic: &str,
    kind: ImageKind,
    qos: r2r::QosProfile,
) -> Result<CameraInlet, r2r::Error> {
    let compressed = kind.compressed_topic(topic);
    if !sn.has_publisher(topic) && sn.has_publisher(&compressed) {
        tracing::info!("{topic}: taking the compressed images of {compressed}");
        let s = sn.node.subscribe::<CompressedImage>(&compressed, qos)?;
        return Ok(Box::new(s.map(CameraMsg::Compressed)));
    }
    let s = sn.node.subscribe::<Image>(topic, qos)?;
    Ok(Box::new(s.map(CameraMsg::Raw)))
}

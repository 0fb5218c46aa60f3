mod render;
pub(crate) use render::{Event, FrameRequest, Job, ModelInfo, Pipeline, Purpose};

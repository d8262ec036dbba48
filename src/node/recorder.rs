//! The recorder as a [`Sink`]: every topic of the session (requests and cancels as received,
//! batches, statuses, descriptors) plus a Foxglove `SceneUpdate` channel `/NS/polypack/scene`
//! with one entity per batch, into rotating MCAP files.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::{SystemTime, UNIX_EPOCH};

use crate::config::RecordingConfig;
use crate::msgs::foxglove_msgs::SceneUpdate;
use crate::record::scene::{batch_scene, batch_scene_size, time_from_ns};
use crate::record::{RecordError, Recorder, RecorderConfig, TopicId};
use crate::transport::{ros_name, Body, Inbound, Outbound, Sink, Topic, TransportError};

const NAME: &str = "recorder";

/// Frame id of the scene entities (the box: x along the floor, y up).
pub const SCENE_FRAME: &str = "polypack";

/// Nanoseconds since the Unix epoch, now.
pub fn now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
}

struct Open {
    recorder: Recorder,
    topics: HashMap<Topic, TopicId>,
    scene: TopicId,
}

/// Records the session; `close` finishes the file (summary, index, rename from `.part`).
pub struct RecorderSink {
    state: Mutex<Option<Open>>,
}

fn failed(topic: Topic, e: RecordError) -> TransportError {
    TransportError::publish(NAME, topic, e)
}

impl RecorderSink {
    /// Open `config.dir/polypack_<unix seconds>_<pid>_0000.mcap(.part)` with the node's
    /// topics under `namespace` declared.
    pub fn create(config: &RecordingConfig, namespace: &str) -> Result<Self, RecordError> {
        let secs = now_ns() / 1_000_000_000;
        let stem = format!("polypack_{secs}_{}", std::process::id());
        let mut rc = RecorderConfig::new(&config.dir, stem);
        rc.flush_interval = config.flush_interval();
        rc.zstd_level = config.zstd_level;
        rc.zstd_threads = config.zstd_threads;
        rc.max_file_bytes = Some(config.max_file_bytes).filter(|&b| b > 0);
        rc.max_file_duration = Some(config.max_file_seconds)
            .filter(|&s| s > 0)
            .map(std::time::Duration::from_secs);
        let mut recorder = Recorder::create(rc)?;
        let mut topics = HashMap::new();
        for t in Topic::ALL {
            let id = recorder.add_topic(&t.ros_name(namespace), t.ros_type(), schema_text(t))?;
            topics.insert(t, id);
        }
        let scene = recorder.add_topic_for::<SceneUpdate>(&ros_name(namespace, "scene"))?;
        tracing::info!(file = %recorder.current_path().display(), "recording");
        Ok(Self {
            state: Mutex::new(Some(Open {
                recorder,
                topics,
                scene,
            })),
        })
    }

    /// The file being written, if still open.
    pub fn current_path(&self) -> Option<PathBuf> {
        self.lock()
            .as_ref()
            .map(|o| o.recorder.current_path().to_path_buf())
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Option<Open>> {
        self.state
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    fn write(
        &self,
        topic: Topic,
        cdr: &[u8],
        scene: Option<&Outbound<'_>>,
    ) -> Result<(), TransportError> {
        let mut guard = self.lock();
        let Some(open) = guard.as_mut() else {
            return Ok(());
        };
        let t = now_ns();
        open.recorder
            .write_cdr(open.topics[&topic], t, t, cdr)
            .map_err(|e| failed(topic, e))?;
        if let Some(Body::Batch(b)) = scene.map(Outbound::body) {
            let batch = b.to_msg();
            let size = batch_scene_size(batch.particles.len());
            let make = move || batch_scene(&batch, time_from_ns(t), SCENE_FRAME);
            open.recorder
                .write_later(open.scene, t, size, make)
                .map_err(|e| failed(topic, e))?;
        }
        Ok(())
    }
}

fn schema_text(t: Topic) -> &'static str {
    use crate::msgs::polypack_msgs as m;
    use crate::msgs::RosMessage;
    match t {
        Topic::Request => m::PackingRequest::MSG_DEFINITION,
        Topic::Cancel => m::Cancel::MSG_DEFINITION,
        Topic::Particles => m::ParticleBatch::MSG_DEFINITION,
        Topic::Status => m::RunStatus::MSG_DEFINITION,
        Topic::Descriptors => m::Descriptors::MSG_DEFINITION,
    }
}

impl Sink for RecorderSink {
    fn name(&self) -> &'static str {
        NAME
    }

    fn publish(&self, msg: &Outbound<'_>) -> Result<(), TransportError> {
        self.write(msg.topic(), msg.cdr(), Some(msg))
    }

    fn observe(&self, msg: &Inbound) -> Result<(), TransportError> {
        self.write(msg.topic, &msg.cdr, None)
    }

    fn tick(&self) -> Result<(), TransportError> {
        match self.lock().as_mut() {
            Some(open) => open
                .recorder
                .flush_if_due()
                .map_err(|e| TransportError::setup(NAME, format!("flush: {e}"))),
            None => Ok(()),
        }
    }

    fn close(&self) -> Result<(), TransportError> {
        match self.lock().take() {
            Some(open) => {
                let files = open
                    .recorder
                    .finish()
                    .map_err(|e| TransportError::setup(NAME, e))?;
                for f in files {
                    tracing::info!(file = %f.display(), "recorded");
                }
                Ok(())
            }
            None => Ok(()),
        }
    }
}

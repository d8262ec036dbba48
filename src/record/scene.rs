//! Foxglove 3D scene of the growing bed: each [`ParticleBatch`] becomes one `SceneEntity` of
//! flat cylinders (one per disc, axis along z) that stays until the scene is cleared, so a
//! recording opened in Foxglove shows the discs appear batch by batch.

use crate::msgs::builtin_interfaces::{Duration, Time};
use crate::msgs::foxglove_msgs::{
    Color, CylinderPrimitive, KeyValuePair, SceneEntity, SceneUpdate,
};
use crate::msgs::geometry_msgs::{Point, Pose, Quaternion, Vector3};
use crate::msgs::polypack_msgs::ParticleBatch;
use crate::msgs::RosMessage;

/// Height of a disc's cylinder along z, as a fraction of its diameter.
pub const DISC_THICKNESS: f64 = 0.05;

/// Colours cycled by batch sequence number, so consecutive batches are told apart.
const PALETTE: [[f64; 3]; 6] = [
    [0.12, 0.47, 0.71],
    [1.00, 0.50, 0.05],
    [0.17, 0.63, 0.17],
    [0.84, 0.15, 0.16],
    [0.58, 0.40, 0.74],
    [0.55, 0.34, 0.29],
];

/// A ROS time from nanoseconds since the Unix epoch (seconds saturate at `i32::MAX`).
pub fn time_from_ns(ns: u64) -> Time {
    Time {
        sec: i32::try_from(ns / 1_000_000_000).unwrap_or(i32::MAX),
        nanosec: (ns % 1_000_000_000) as u32,
    }
}

/// About the CDR size in bytes of the scene update of a batch of `discs` discs (the
/// cylinders plus a little for the entity's strings).
pub fn batch_scene_size(discs: usize) -> usize {
    discs * CylinderPrimitive::CDR_MIN_SIZE + 256
}

/// The scene update adding `batch` as entity `REQUEST/SEQUENCE` in frame `frame_id`, stamped
/// `stamp`: a cylinder per disc centred at `(x, y, 0)`, `diameter × diameter ×
/// DISC_THICKNESS·diameter`, coloured by the batch's sequence number.
pub fn batch_scene(batch: &ParticleBatch, stamp: Time, frame_id: &str) -> SceneUpdate {
    let [r, g, b] = PALETTE[(batch.sequence % PALETTE.len() as u64) as usize];
    let color = Color { r, g, b, a: 1.0 };
    let cylinders = batch
        .particles
        .iter()
        .map(|p| CylinderPrimitive {
            pose: Pose {
                position: Point {
                    x: p.x,
                    y: p.y,
                    z: 0.0,
                },
                orientation: Quaternion {
                    w: 1.0,
                    ..Default::default()
                },
            },
            size: Vector3 {
                x: p.diameter,
                y: p.diameter,
                z: DISC_THICKNESS * p.diameter,
            },
            bottom_scale: 1.0,
            top_scale: 1.0,
            color: color.clone(),
        })
        .collect();
    let kv = |key: &str, value: String| KeyValuePair {
        key: key.to_string(),
        value,
    };
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![SceneEntity {
            timestamp: stamp,
            frame_id: frame_id.to_string(),
            id: format!("{}/{}", batch.request_id, batch.sequence),
            lifetime: Duration::default(),
            frame_locked: false,
            metadata: vec![
                kv("request_id", batch.request_id.clone()),
                kv("sequence", batch.sequence.to_string()),
                kv("first_id", batch.first_id.to_string()),
            ],
            cylinders,
            ..Default::default()
        }],
    }
}

//! The messages of the streaming node, generated at build time from the ROS 2 `.msg` files in
//! `msgs/` (the single source of truth; see `build.rs`). One module per ROS package
//! ([`polypack_msgs`], [`foxglove_msgs`], [`geometry_msgs`], [`builtin_interfaces`]), one
//! struct per message with its constants as associated consts. Every struct implements
//! [`RosMessage`]: [`RosMessage::encode`] / [`RosMessage::decode`] for the CDR payload ROS 2
//! puts on the wire, and the type names and MCAP schema text.

pub mod cdr;

pub use cdr::{CdrError, RosMessage};

include!(concat!(env!("OUT_DIR"), "/msgs.rs"));

use crate::geometry::{Particle, Support};
use crate::validate::ParamError;

/// The wire value of one support slot.
fn support_to_wire(s: Option<Support>) -> i64 {
    match s {
        None => polypack_msgs::Particle::SUPPORT_NONE,
        Some(Support::Floor) => polypack_msgs::Particle::SUPPORT_FLOOR,
        Some(Support::Disc(id)) => i64::from(id),
    }
}

/// One support slot from its wire value; `name` is the field for the error.
fn support_from_wire(name: &str, v: i64) -> Result<Option<Support>, ParamError> {
    match v {
        polypack_msgs::Particle::SUPPORT_NONE => Ok(None),
        polypack_msgs::Particle::SUPPORT_FLOOR => Ok(Some(Support::Floor)),
        _ => u32::try_from(v)
            .map(|id| Some(Support::Disc(id)))
            .map_err(|_| {
                ParamError::new(
                    name,
                    v,
                    "a disc id in [0, 4294967295], -1 (floor) or -2 (none)",
                )
            }),
    }
}

impl From<&Particle> for polypack_msgs::Particle {
    fn from(p: &Particle) -> Self {
        Self {
            id: p.id,
            x: p.x,
            y: p.y,
            diameter: p.diameter,
            support_a: support_to_wire(p.supports[0]),
            support_b: support_to_wire(p.supports[1]),
        }
    }
}

impl TryFrom<&polypack_msgs::Particle> for Particle {
    type Error = ParamError;

    /// Fails when a support is neither a disc id, the floor nor none.
    fn try_from(m: &polypack_msgs::Particle) -> Result<Self, ParamError> {
        Ok(Self {
            id: m.id,
            x: m.x,
            y: m.y,
            diameter: m.diameter,
            supports: [
                support_from_wire("support_a", m.support_a)?,
                support_from_wire("support_b", m.support_b)?,
            ],
        })
    }
}

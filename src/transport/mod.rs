//! Transports of the streaming node.

#[cfg(feature = "iceoryx2")]
pub mod iceoryx2;
#[cfg(feature = "ros2")]
pub mod ros2;

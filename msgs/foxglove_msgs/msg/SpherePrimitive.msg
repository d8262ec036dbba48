# A primitive representing a sphere or ellipsoid.
geometry_msgs/Pose pose
geometry_msgs/Vector3 size
foxglove_msgs/Color color

# A primitive representing a cube or rectangular prism.
geometry_msgs/Pose pose
geometry_msgs/Vector3 size
foxglove_msgs/Color color

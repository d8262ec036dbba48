# A primitive representing a 3D model file loaded from an external URL or embedded data.
geometry_msgs/Pose pose
geometry_msgs/Vector3 scale
foxglove_msgs/Color color
bool override_color
string url
string media_type
uint8[] data

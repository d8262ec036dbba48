# A pose in free space: position and orientation.
Point position
Quaternion orientation

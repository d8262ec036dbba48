<?xml version="1.0"?>
<package format="3">
  <name>polypack_msgs</name>
  <version>0.1.0</version>
  <description>Messages of the polypack streaming node: packing requests, deposited discs, run status and packing descriptors.</description>
  <maintainer email="polypack@example.org">polypack</maintainer>
  <license>MIT OR Apache-2.0</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>
  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>

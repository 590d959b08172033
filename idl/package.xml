<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mosaic_msgs</name>
  <version>0.1.0</version>
  <description>
    The topics of mosaic-mr (MOSAIC-MR, Sugimoto, Haruno, Doya and Kawato): plant state,
    action, responsibility signals of the three module banks, the intermediate signals of
    one control step, and trial summaries. The same .idl files generate the Cyclone DDS and
    Fast DDS types of the mosaic-mr build, so a ROS 2 node built against this package reads
    the live topics of a run.
  </description>
  <maintainer email="mosaic-mr@example.org">mosaic-mr developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>

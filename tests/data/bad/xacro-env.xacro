<?xml version="1.0"?>
<robot name="$(env HOME)" xmlns:xacro="http://wiki.ros.org/xacro">
  <link name="base_link"/>
</robot>

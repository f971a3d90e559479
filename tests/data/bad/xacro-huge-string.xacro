<?xml version="1.0"?>
<robot name="${'x' * (4 * 10**9)}" xmlns:xacro="http://wiki.ros.org/xacro">
  <link name="base_link"/>
</robot>
